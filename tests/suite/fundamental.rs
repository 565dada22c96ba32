//! Fundamental matrices against the truth of a synthetic two-camera rig: F = K^-T [t]x R K^-1
//! for points seen by both cameras, the 7-point, 8-point, RANSAC (CPU and GPU twins) and
//! LMedS estimates, and the epipolar lines.

use glam::{DMat3, DVec3};
use gpucv::geometry::{
    correspond_epilines, epipolar_error2, essential_5point, find_essential_ransac,
    find_fundamental_lmeds, find_fundamental_ransac, fundamental_7point, fundamental_8point,
    recover_pose, Fundamental, Ransac,
};

struct Rig {
    /// Exact projections in both views.
    p1: Vec<[f64; 2]>,
    p2: Vec<[f64; 2]>,
    f: Fundamental,
    /// The camera, and the second camera's pose: x2 = R x1 + t.
    k: DMat3,
    r: DMat3,
    t: DVec3,
}

fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn rows(m: &DMat3) -> Fundamental {
    std::array::from_fn(|r| m.row(r).to_array())
}

/// `n` points in a box 4 to 12 units ahead, seen by a 1280x960 camera (focal 900 px) and by a
/// second one rotated by a few degrees and moved sideways and forward.
fn rig(n: usize, seed: u64) -> Rig {
    let mut rnd = lcg(seed);
    let k = DMat3::from_cols(
        DVec3::new(900.0, 0.0, 0.0),
        DVec3::new(0.0, 900.0, 0.0),
        DVec3::new(640.0, 480.0, 1.0),
    );
    let r =
        DMat3::from_rotation_y(0.12) * DMat3::from_rotation_x(-0.05) * DMat3::from_rotation_z(0.03);
    let t = DVec3::new(-1.0, 0.15, 0.3);
    let project = |m: DMat3, x: DVec3| {
        let v = m * x;
        [v.x / v.z, v.y / v.z]
    };
    let (mut p1, mut p2) = (Vec::new(), Vec::new());
    while p1.len() < n {
        let x = DVec3::new(8.0 * rnd() - 4.0, 6.0 * rnd() - 3.0, 4.0 + 8.0 * rnd());
        let (a, b) = (project(k, x), project(k, r * x + t));
        let inside = |p: [f64; 2]| (0.0..1280.0).contains(&p[0]) && (0.0..960.0).contains(&p[1]);
        if inside(a) && inside(b) {
            p1.push(a);
            p2.push(b);
        }
    }
    let tx = DMat3::from_cols(
        DVec3::new(0.0, t.z, -t.y),
        DVec3::new(-t.z, 0.0, t.x),
        DVec3::new(t.y, -t.x, 0.0),
    );
    let f = k.inverse().transpose() * tx * r * k.inverse();
    let f = f * (1.0 / f.z_axis.z);
    Rig {
        p1,
        p2,
        f: rows(&f),
        k,
        r,
        t,
    }
}

/// The mean epipolar distance (px) of exact pairs under an estimate.
fn mean_distance(f: &Fundamental, rig: &Rig) -> f64 {
    let n = rig.p1.len() as f64;
    rig.p1
        .iter()
        .zip(&rig.p2)
        .map(|(&a, &b)| epipolar_error2(f, a, b).sqrt())
        .sum::<f64>()
        / n
}

#[test]
fn seven_and_eight_points_recover_the_rigs_f() {
    let rig = rig(60, 7);
    // The truth: every exact pair lies on its epipolar line.
    assert!(mean_distance(&rig.f, &rig) < 1e-9);
    let f8 = fundamental_8point(&rig.p1, &rig.p2).unwrap();
    let d8 = mean_distance(&f8, &rig);
    println!("8-point: {d8:.2e} px");
    assert!(d8 < 1e-6, "8-point: {d8} px");
    for (a, b) in f8.iter().flatten().zip(rig.f.iter().flatten()) {
        assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-3), "{a} against {b}");
    }
    // Seven pairs: one of the one to three solutions is the truth.
    let models = fundamental_7point(&rig.p1[..7], &rig.p2[..7]).unwrap();
    assert!((1..=3).contains(&models.len()));
    let best = models
        .iter()
        .map(|f| mean_distance(f, &rig))
        .fold(f64::INFINITY, f64::min);
    println!("7-point: {} models, the best {best:.2e} px", models.len());
    assert!(best < 1e-5, "7-point: {best} px");
    // Every model satisfies the seven equations and has rank 2.
    for f in &models {
        for (a, b) in rig.p1[..7].iter().zip(&rig.p2[..7]) {
            assert!(epipolar_error2(f, *a, *b) < 1e-12);
        }
        let det = glam::DMat3::from_cols_array_2d(f).determinant();
        assert!(det.abs() < 1e-9, "det {det}");
    }
    // The epipolar lines: p2 on the line of p1, p1 on that of p2, unit normals.
    let l2 = correspond_epilines(&rig.p1, 1, &rig.f).unwrap();
    let l1 = correspond_epilines(&rig.p2, 2, &rig.f).unwrap();
    for i in 0..rig.p1.len() {
        for (l, p) in [(l2[i], rig.p2[i]), (l1[i], rig.p1[i])] {
            assert!((l[0].hypot(l[1]) - 1.0).abs() < 1e-12);
            assert!((l[0] * p[0] + l[1] * p[1] + l[2]).abs() < 1e-6);
        }
    }
}

/// 1,500 pairs with up to 0.5 px of noise and 40 % outliers (moved 10 to 200 px): the CPU and
/// GPU RANSACs and LMedS keep the pairs that are within the threshold of the true epipolar
/// lines (but for pairs at the threshold) and their models put the exact pairs within 0.3 px
/// of their lines.
#[test]
fn ransac_twins_and_lmeds_find_the_rigs_inliers() {
    let g = crate::common::gpu();
    let n = 1500;
    let clean = rig(n, 11);
    let mut rnd = lcg(99);
    let p2: Vec<[f64; 2]> = clean
        .p2
        .iter()
        .enumerate()
        .map(|(i, &q)| {
            let mut d = [q[0] + (rnd() - 0.5), q[1] + (rnd() - 0.5)];
            if i % 5 < 2 {
                let (r, a) = (10.0 + 190.0 * rnd(), std::f64::consts::TAU * rnd());
                d = [d[0] + r * a.cos(), d[1] + r * a.sin()];
            }
            d
        })
        .collect();
    let params = Ransac::fundamental();
    let truth: Vec<bool> = (0..n)
        .map(|i| epipolar_error2(&clean.f, clean.p1[i], p2[i]) <= 9.0)
        .collect();
    let (fc, mc) = find_fundamental_ransac(&clean.p1, &p2, &params).unwrap();
    let (fg, mg) = g.find_fundamental_ransac(&clean.p1, &p2, &params).unwrap();
    let (fl, ml) = find_fundamental_lmeds(&clean.p1, &p2, &params).unwrap();
    for (f, m, what) in [(&fc, &mc, "CPU"), (&fg, &mg, "GPU"), (&fl, &ml, "LMedS")] {
        let d = mean_distance(f, &clean);
        let differ = (0..n).filter(|&i| m[i] != truth[i]).count();
        let kept = m.iter().filter(|&&b| b).count();
        println!("{what}: exact pairs {d:.3} px from their lines; {kept} inliers, {differ} differ from the truth");
        assert!(d < 0.3, "{what}: {d} px");
        // LMedS's bound is the robust spread of the noise, tighter than 3 px.
        let allowed = if what == "LMedS" { n / 50 } else { n / 100 };
        assert!(
            differ <= allowed,
            "{what}: {differ} pairs differ from the truth"
        );
    }
    let differ = (0..n).filter(|&i| mc[i] != mg[i]).count();
    assert!(differ <= n / 200, "the twins differ on {differ} pairs");
    // The same errors as the twin, in words.
    let e = g
        .find_fundamental_ransac(&clean.p1[..7], &p2[..7], &params)
        .unwrap_err();
    assert!(e.to_string().contains("at least 8"), "{e}");
    let e = find_fundamental_ransac(&clean.p1, &p2[..20], &params).unwrap_err();
    assert!(e.to_string().contains("20 in the second"), "{e}");
    let bad = Ransac {
        confidence: 1.0,
        ..params
    };
    assert!(g.find_fundamental_ransac(&clean.p1, &p2, &bad).is_err());
    // Seven pairs with three collinear points determine no pencil.
    let mut line = clean.p1[..7].to_vec();
    line[2] = [
        (line[0][0] + line[1][0]) / 2.0,
        (line[0][1] + line[1][1]) / 2.0,
    ];
    let e = fundamental_7point(&line, &clean.p2[..7]).unwrap_err();
    assert!(e.to_string().contains("degenerate"), "{e}");
}

/// A rectified stereo pair (Middlebury's motorcycle, 370x250, disparities up to about 70 px):
/// the fundamental matrix found from SIFT matches puts its inliers within 0.5 px of their
/// epipolar lines on average, and its lines are the rows of a rectified pair: over the image's
/// inner 6/8, the line of a point meets the row of the point within 1.5 px where its match can
/// lie (0 to 70 px to its left).
#[test]
fn a_rectified_pair_has_horizontal_epipolar_lines() {
    let g = crate::common::gpu();
    let l = crate::common::upload_gray(&crate::common::load("motorcycle_left_370.png"));
    let r = crate::common::upload_gray(&crate::common::load("motorcycle_right_370.png"));
    let params = gpucv::features::Relate {
        ransac: Ransac {
            threshold: 1.0,
            ..Ransac::fundamental()
        },
        ..Default::default()
    };
    let rel = g.relate_views_epipolar(&l, &r, &params).unwrap();
    let inliers: Vec<usize> = (0..rel.matches.len()).filter(|&i| rel.inliers[i]).collect();
    let pt = |k: &gpucv::features::KeyPoint| [f64::from(k.x), f64::from(k.y)];
    let mean = inliers
        .iter()
        .map(|&i| {
            let (a, b) = rel.matches[i];
            epipolar_error2(&rel.f, pt(&rel.keypoints.0[a]), pt(&rel.keypoints.1[b])).sqrt()
        })
        .sum::<f64>()
        / inliers.len() as f64;
    let (w, h) = (f64::from(l.width()), f64::from(l.height()));
    let mut worst = 0.0f64;
    for k in 1..=7 {
        for j in 1..=7 {
            let p = [w * k as f64 / 8.0, h * j as f64 / 8.0];
            let line = correspond_epilines(&[p], 1, &rel.f).unwrap()[0];
            for d in [0.0, 35.0, 70.0] {
                let y = -(line[0] * (p[0] - d) + line[2]) / line[1];
                worst = worst.max((y - p[1]).abs());
            }
        }
    }
    println!(
        "{} matches, {} inliers {mean:.3} px from their lines; rows within {worst:.3} px",
        rel.matches.len(),
        inliers.len()
    );
    assert!(inliers.len() >= 100, "{} inliers", inliers.len());
    assert!(mean < 0.5, "inliers {mean} px from their lines");
    assert!(worst < 1.5, "lines off their rows by {worst} px");
}

/// The 5-point algorithm and RANSAC for E with the rig's camera: one of five exact pairs'
/// models is the truth [t]x R (up to scale), RANSAC over noisy pairs with 40 % outliers keeps
/// the pairs within its Sampson bound of the truth, and the pose comes back: the rotation
/// within 3e-4 rad, the translation's direction within 3e-3 rad (after the refinement on the
/// inliers; 1.5e-3 and 7e-3 without).
#[test]
fn essential_matrices_and_the_pose_come_back() {
    let rig = rig(600, 21);
    let tx = DMat3::from_cols(
        DVec3::new(0.0, rig.t.z, -rig.t.y),
        DVec3::new(-rig.t.z, 0.0, rig.t.x),
        DVec3::new(rig.t.y, -rig.t.x, 0.0),
    );
    let e_true = tx * rig.r;
    let e_true = e_true
        * (1.0
            / e_true
                .to_cols_array()
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt());
    let kinv = rig.k.inverse();
    let norm = |p: [f64; 2]| {
        let v = kinv * DVec3::new(p[0], p[1], 1.0);
        [v.x, v.y]
    };
    let q1: Vec<[f64; 2]> = rig.p1[..5].iter().map(|&p| norm(p)).collect();
    let q2: Vec<[f64; 2]> = rig.p2[..5].iter().map(|&p| norm(p)).collect();
    let models = essential_5point(&q1, &q2).unwrap();
    let off = |e: &[[f64; 3]; 3]| {
        let m = DMat3::from_cols_array_2d(e).transpose();
        let m = m * (1.0 / m.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt());
        let d1 = (m - e_true)
            .to_cols_array()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        let d2 = (m + e_true)
            .to_cols_array()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        d1.min(d2)
    };
    let best = models.iter().map(off).fold(f64::INFINITY, f64::min);
    println!(
        "5-point: {} models, the truth within {best:.2e}",
        models.len()
    );
    assert!(!models.is_empty() && models.len() <= 10);
    assert!(best < 1e-6, "5-point: {best}");
    // Noise of up to 0.5 px, 40 % outliers.
    let mut rnd = lcg(5);
    let p2: Vec<[f64; 2]> = rig
        .p2
        .iter()
        .enumerate()
        .map(|(i, &q)| {
            let mut d = [q[0] + (rnd() - 0.5), q[1] + (rnd() - 0.5)];
            if i % 5 < 2 {
                let (r, a) = (10.0 + 190.0 * rnd(), std::f64::consts::TAU * rnd());
                d = [d[0] + r * a.cos(), d[1] + r * a.sin()];
            }
            d
        })
        .collect();
    let k: [[f64; 3]; 3] = std::array::from_fn(|r| rig.k.row(r).to_array());
    let (e, mask) = find_essential_ransac(&rig.p1, &p2, &k, &Ransac::essential()).unwrap();
    let kept = mask.iter().filter(|&&b| b).count();
    let wrong = (0..600).filter(|&i| mask[i] && i % 5 < 2).count();
    let missed = (0..600).filter(|&i| !mask[i] && i % 5 >= 2).count();
    println!(
        "RANSAC: {kept} inliers, {wrong} outliers kept, {missed} inliers missed, E within {:.2e}",
        off(&e)
    );
    assert!(off(&e) < 2e-3, "E off by {}", off(&e));
    assert!(
        wrong <= 12 && missed <= 12,
        "{wrong} outliers kept, {missed} inliers missed"
    );
    let pose = recover_pose(&e, &rig.p1, &p2, &k, Some(&mask)).unwrap();
    let r = DMat3::from_cols_array_2d(&pose.r).transpose();
    let d = r * rig.r.transpose();
    let angle = ((d.x_axis.x + d.y_axis.y + d.z_axis.z - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos();
    let t = DVec3::from_array(pose.t);
    let t_angle = t.normalize().dot(rig.t.normalize()).clamp(-1.0, 1.0).acos();
    let front = pose.in_front.iter().filter(|&&b| b).count();
    println!("pose: rotation within {angle:.2e} rad, translation within {t_angle:.2e} rad, {front} in front");
    assert!(
        angle < 3e-4 && t_angle < 3e-3,
        "rotation {angle}, translation {t_angle}"
    );
    assert!(front >= kept * 9 / 10, "{front} of {kept} in front");
    // The GPU path in both shapes, the CPU adapters' (the host solves, the GPU scores) and
    // the GPU's (the GPU solves too, in f32), on the same samples: the twin's mask (f32
    // against f64 only matters at the threshold: at most 2 pairs apart) and, refined on the
    // same inliers, the same E (to 1e-9, up to sign).
    for shape in [gpucv::KernelShape::Cpu, gpucv::KernelShape::Workgroup] {
        let g = crate::common::gpu_of_shape(shape);
        let (eg, mg) = g
            .find_essential_ransac(&rig.p1, &p2, &k, &Ransac::essential())
            .unwrap();
        let apart = mask.iter().zip(&mg).filter(|(a, b)| a != b).count();
        let sign = if (0..9)
            .map(|i| e[i / 3][i % 3] * eg[i / 3][i % 3])
            .sum::<f64>()
            < 0.0
        {
            -1.0
        } else {
            1.0
        };
        let diff = (0..9)
            .map(|i| (e[i / 3][i % 3] - sign * eg[i / 3][i % 3]).abs())
            .fold(0.0, f64::max);
        println!("{shape:?} shape: masks {apart} apart, E within {diff:.2e} of the twin's");
        assert!(
            apart <= 2 && diff < 1e-9,
            "{shape:?}: {apart} pairs apart, E {diff} from the twin's"
        );
    }
    let g = crate::common::gpu();
    assert!(g
        .find_essential_ransac(&rig.p1[..4], &p2[..4], &k, &Ransac::essential())
        .unwrap_err()
        .to_string()
        .contains("at least 5"));
    // Bad input in words.
    let e = find_essential_ransac(&rig.p1[..4], &p2[..4], &k, &Ransac::essential()).unwrap_err();
    assert!(e.to_string().contains("at least 5"), "{e}");
    let flat = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
    assert!(find_essential_ransac(&rig.p1, &p2, &flat, &Ransac::essential()).is_err());
}

/// The rig's 500 pairs with Gaussian noise of 1 px in both views and half of the second view's
/// points replaced by points anywhere in it (draw `draw` of eight).
fn noisy_rig(draw: u64) -> (Rig, Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let rig = rig(500, 91 + draw);
    let mut rnd = lcg(5 + draw);
    // Box-Muller: normal deviates of 1 px.
    let mut noisy = |p: [f64; 2]| {
        let (r, a) = (
            (-2.0 * (rnd() + 1e-12).ln()).sqrt(),
            std::f64::consts::TAU * rnd(),
        );
        [p[0] + r * a.cos(), p[1] + r * a.sin()]
    };
    let q1: Vec<[f64; 2]> = rig.p1.iter().map(|&p| noisy(p)).collect();
    let q2: Vec<[f64; 2]> = rig.p2.iter().map(|&p| noisy(p)).collect();
    let mut rnd = lcg(17 + draw);
    let q2 = q2
        .into_iter()
        .map(|p| {
            if rnd() < 0.5 {
                [1280.0 * rnd(), 960.0 * rnd()]
            } else {
                p
            }
        })
        .collect();
    (rig, q1, q2)
}

/// LO-RANSAC (`Ransac::local_optimization`, Python's USAC_DEFAULT) against plain RANSAC for F
/// on noisy pairs: 500 pairs of the rig, Gaussian noise of 1 px in both views, half of the
/// second view's points replaced by points anywhere in it, eight draws, OpenCV's F settings
/// (3 px, 0.99, 1,000 samples). A 7-pair sample's model is a poor fit under this noise, and
/// the most inliers a poor measure; LO's 8-point fits on inliers bring the exact pairs'
/// epipolar distance down (here 0.26 against 0.67 px mean: the test asks for 40 % better
/// than plain), on the GPU path too. MAGSAC++ (`Ransac::magsac`, USAC_MAGSAC) likewise (0.26
/// px; within 10 % of LO asked), its mask the pairs within the threshold, the GPU path
/// (losses summed on the GPU) giving the twin's models.
#[test]
fn lo_ransac_and_magsac_beat_plain_ransac_for_f_on_noisy_pairs() {
    let g = crate::common::gpu();
    let plain = Ransac::fundamental();
    let lo = Ransac {
        local_optimization: true,
        ..Ransac::fundamental()
    };
    let magsac = Ransac {
        magsac: true,
        ..Ransac::fundamental()
    };
    let (mut e_plain, mut e_lo, mut e_gpu, mut e_mag) = (0.0, 0.0, 0.0, 0.0);
    let (mut e_mag_gpu, mut same_mag) = (0.0, 0);
    for draw in 0..8u64 {
        let (rig, q1, q2) = noisy_rig(draw);
        let (fp, _) = find_fundamental_ransac(&q1, &q2, &plain).unwrap();
        let (fl, _) = find_fundamental_ransac(&q1, &q2, &lo).unwrap();
        let (fg, _) = g.find_fundamental_ransac(&q1, &q2, &lo).unwrap();
        let (fm, mm) = find_fundamental_ransac(&q1, &q2, &magsac).unwrap();
        let (gf, _) = g.find_fundamental_ransac(&q1, &q2, &magsac).unwrap();
        same_mag += usize::from(gf == fm);
        e_mag_gpu += mean_distance(&gf, &rig) / 8.0;
        let t2 = magsac.threshold * magsac.threshold;
        for (i, &m) in mm.iter().enumerate() {
            let e2 = epipolar_error2(&fm, q1[i], q2[i]);
            assert_eq!(m, e2 <= t2, "draw {draw}: MAGSAC++'s mask at pair {i}");
        }
        e_plain += mean_distance(&fp, &rig) / 8.0;
        e_lo += mean_distance(&fl, &rig) / 8.0;
        e_gpu += mean_distance(&fg, &rig) / 8.0;
        e_mag += mean_distance(&fm, &rig) / 8.0;
    }
    println!("exact pairs' mean epipolar distance: plain {e_plain:.3} px, LO {e_lo:.3} px, LO on the GPU path {e_gpu:.3} px, MAGSAC++ {e_mag:.3} px, on the GPU path {e_mag_gpu:.3} px ({same_mag} of 8 models the twin's)");
    assert!(
        e_lo <= 0.6 * e_plain,
        "LO {e_lo} px against plain {e_plain}"
    );
    assert!(
        e_gpu <= 0.6 * e_plain,
        "GPU LO {e_gpu} px against plain {e_plain}"
    );
    assert!(
        e_mag <= 0.6 * e_plain && e_mag <= 1.1 * e_lo,
        "MAGSAC++ {e_mag} px against plain {e_plain}, LO {e_lo}"
    );
    assert!(
        e_mag_gpu <= 1.05 * e_mag && same_mag >= 4,
        "MAGSAC++ on the GPU path {e_mag_gpu} px against {e_mag}, {same_mag} the same"
    );
}

/// LO-RANSAC for E on the noisy rig (`noisy_rig`; OpenCV's E settings: 1 px, 0.999, 1,000
/// samples): the exact pairs' mean epipolar distance under K^-T E K^-1 (here 0.31 against
/// 0.61 px: the test asks for 25 % better than plain RANSAC, whose best 5-point model is
/// refined on its inliers already), on the GPU path too (the GPU's shape: the 5-point models
/// solved on the GPU in f32); MAGSAC++ likewise (0.27 px).
#[test]
fn lo_ransac_and_magsac_for_e_on_noisy_pairs() {
    let g = crate::common::gpu_of_shape(gpucv::KernelShape::Workgroup);
    let plain = Ransac::essential();
    let lo = Ransac {
        local_optimization: true,
        ..Ransac::essential()
    };
    let magsac = Ransac {
        magsac: true,
        ..Ransac::essential()
    };
    let (mut e_plain, mut e_lo, mut e_gpu, mut e_mag) = (0.0, 0.0, 0.0, 0.0);
    let (mut e_mag_gpu, mut same_mag) = (0.0, 0);
    for draw in 0..8u64 {
        let (rig, q1, q2) = noisy_rig(draw);
        let k = rows(&rig.k);
        let kinv = rig.k.inverse();
        let distance = |e: &[[f64; 3]; 3]| {
            let f = kinv.transpose() * DMat3::from_cols_array_2d(e).transpose() * kinv;
            mean_distance(&rows(&f), &rig)
        };
        e_plain += distance(&find_essential_ransac(&q1, &q2, &k, &plain).unwrap().0) / 8.0;
        e_lo += distance(&find_essential_ransac(&q1, &q2, &k, &lo).unwrap().0) / 8.0;
        e_gpu += distance(&g.find_essential_ransac(&q1, &q2, &k, &lo).unwrap().0) / 8.0;
        let em = find_essential_ransac(&q1, &q2, &k, &magsac).unwrap();
        let ge = g.find_essential_ransac(&q1, &q2, &k, &magsac).unwrap();
        same_mag += usize::from(ge.0 == em.0);
        e_mag += distance(&em.0) / 8.0;
        e_mag_gpu += distance(&ge.0) / 8.0;
    }
    println!("E: exact pairs' mean epipolar distance: plain {e_plain:.3} px, LO {e_lo:.3} px, LO on the GPU path {e_gpu:.3} px, MAGSAC++ {e_mag:.3} px, on the GPU path {e_mag_gpu:.3} px ({same_mag} of 8 models the twin's)");
    assert!(
        e_lo <= 0.75 * e_plain,
        "LO {e_lo} px against plain {e_plain}"
    );
    assert!(
        e_gpu <= 0.75 * e_plain,
        "GPU LO {e_gpu} px against plain {e_plain}"
    );
    assert!(
        e_mag <= 0.75 * e_plain && e_mag <= 1.1 * e_lo,
        "MAGSAC++ {e_mag} px against plain {e_plain}, LO {e_lo}"
    );
    assert!(
        e_mag_gpu <= 1.05 * e_mag && same_mag >= 4,
        "MAGSAC++ on the GPU path {e_mag_gpu} px against {e_mag}, {same_mag} the same"
    );
}

/// The largest difference of two essential matrices' entries, up to sign (both scaled to unit
/// Frobenius norm).
fn essential_apart(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let unit = |e: &[[f64; 3]; 3]| {
        let m = DMat3::from_cols_array_2d(e).transpose();
        m * (1.0 / m.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt())
    };
    let (a, b) = (unit(a), unit(b));
    let apart = |d: DMat3| {
        d.to_cols_array()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max)
    };
    apart(a - b).min(apart(a + b))
}

/// The GPU's 5-point solver (f32, an invocation a sample) against the host's (f64): on 200
/// samples of the rig's exact pairs, the truth among the GPU's models (within 1e-3), and
/// nearly every host model found by the GPU within 1e-3 (a pair of nearby roots may merge
/// in f32); few GPU models the host lacks (3 %, 1e-2 away); five pairs exactly, else an error.
#[test]
fn five_point_on_the_gpu_finds_the_hosts_models() {
    let g = crate::common::gpu();
    let rig = rig(400, 33);
    let tx = DMat3::from_cols(
        DVec3::new(0.0, rig.t.z, -rig.t.y),
        DVec3::new(-rig.t.z, 0.0, rig.t.x),
        DVec3::new(rig.t.y, -rig.t.x, 0.0),
    );
    let e_true = rows(&(tx * rig.r));
    let kinv = rig.k.inverse();
    let norm = |p: [f64; 2]| {
        let v = kinv * DVec3::new(p[0], p[1], 1.0);
        [v.x, v.y]
    };
    let (mut host_models, mut found, mut truth, mut extra, mut worst_truth) = (0, 0, 0, 0, 0f64);
    let samples = 200;
    for s in 0..samples {
        let idx: Vec<usize> = (0..5).map(|k| (s * 37 + k * 71) % 400).collect();
        let q1: Vec<[f64; 2]> = idx.iter().map(|&i| norm(rig.p1[i])).collect();
        let q2: Vec<[f64; 2]> = idx.iter().map(|&i| norm(rig.p2[i])).collect();
        let host = essential_5point(&q1, &q2).unwrap();
        let gpu = g.essential_5point(&q1, &q2).unwrap();
        assert!(gpu.len() <= 10);
        host_models += host.len();
        found += host
            .iter()
            .filter(|h| gpu.iter().any(|e| essential_apart(e, h) < 1e-3))
            .count();
        extra += gpu
            .iter()
            .filter(|e| host.iter().all(|h| essential_apart(e, h) >= 1e-2))
            .count();
        let t = gpu
            .iter()
            .map(|e| essential_apart(e, &e_true))
            .fold(f64::INFINITY, f64::min);
        worst_truth = worst_truth.max(t);
        truth += usize::from(t < 1e-3);
    }
    println!(
        "GPU 5-point: {found} of the host's {host_models} models (1e-3), {extra} of its own not the host's, the truth in {truth} of {samples} samples (worst {worst_truth:.1e})"
    );
    assert!(
        truth * 100 >= samples * 98,
        "the truth in {truth} of {samples}"
    );
    assert!(found * 100 >= host_models * 95, "{found} of {host_models}");
    // Seen: 16 to 20 of about 950 (rounding noise near a double root that polishes to a
    // model meeting the cubics but no exact solution).
    assert!(
        extra * 100 <= host_models * 3,
        "{extra} models of the GPU's own"
    );
    let e = g
        .essential_5point(&[[0.0; 2]; 4], &[[0.0; 2]; 4])
        .unwrap_err();
    assert!(e.to_string().contains("exactly five"), "{e}");
}
