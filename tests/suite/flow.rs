//! Sparse pyramidal Lucas-Kanade on real images moved by a known motion, and against
//! cv2.calcOpticalFlowPyrLK on a real frame pair.

use crate::common::{gpu, load};
use gpucv::features::GoodFeatures;
use gpucv::flow::LkParams;
use gpucv::GpuImage;

/// Catmull-Rom sample of `img` at (x, y), edges clamped.
fn cubic(img: &[f32], w: usize, h: usize, x: f64, y: f64) -> f32 {
    let k = |t: f64| -> [f64; 4] {
        let t2 = t * t;
        let t3 = t2 * t;
        [
            (-t3 + 2.0 * t2 - t) / 2.0,
            (3.0 * t3 - 5.0 * t2 + 2.0) / 2.0,
            (-3.0 * t3 + 4.0 * t2 + t) / 2.0,
            (t3 - t2) / 2.0,
        ]
    };
    let (fx, fy) = (x.floor(), y.floor());
    let (kx, ky) = (k(x - fx), k(y - fy));
    let mut acc = 0.0;
    for (j, wy) in ky.iter().enumerate() {
        for (i, wx) in kx.iter().enumerate() {
            let xi = (fx as i64 + i as i64 - 1).clamp(0, w as i64 - 1) as usize;
            let yi = (fy as i64 + j as i64 - 1).clamp(0, h as i64 - 1) as usize;
            acc += wx * wy * f64::from(img[yi * w + xi]);
        }
    }
    acc as f32
}

/// A smooth real image (camera, blurred a little so that cubic resampling is faithful) and
/// the same moved by `motion`: next(p) = prev(p - motion(p)).
pub(crate) fn moved(motion: impl Fn(f64, f64) -> (f64, f64)) -> (Vec<f32>, Vec<f32>, usize, usize) {
    let g = gpu();
    let cam = load("camera_256.png");
    let (w, h) = (cam.width, cam.height);
    let img = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &cam.data).unwrap();
    let mut rec = g.recorder();
    let smooth = rec
        .gaussian_blur(&img, 0, 1.5, gpucv::Border::Reflect101)
        .unwrap();
    rec.submit().unwrap();
    let a = smooth.download(g).unwrap();
    let mut b = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            // Invert the motion by fixed-point iteration (exact for translations).
            let (mut sx, mut sy) = (x as f64, y as f64);
            for _ in 0..20 {
                let (u, v) = motion(sx, sy);
                sx = x as f64 - u;
                sy = y as f64 - v;
            }
            b[y * w + x] = cubic(&a, w, h, sx, sy);
        }
    }
    (a, b, w, h)
}

fn track(
    a: &[f32],
    b: &[f32],
    w: usize,
    h: usize,
    params: &LkParams,
) -> (Vec<[f32; 2]>, Vec<gpucv::flow::Tracked>) {
    let g = gpu();
    let ga = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, a).unwrap();
    let gb = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, b).unwrap();
    let corners = g
        .good_features_to_track(
            &ga,
            &GoodFeatures {
                max_corners: 300,
                quality_level: 0.01,
                min_distance: 7.0,
                ..GoodFeatures::default()
            },
        )
        .unwrap();
    // Well inside the frame: the window and the motion stay in view.
    let pts: Vec<[f32; 2]> = corners
        .iter()
        .filter(|c| c.x > 24.0 && c.y > 24.0 && c.x < w as f32 - 24.0 && c.y < h as f32 - 24.0)
        .map(|c| [c.x, c.y])
        .collect();
    let out = g.track_points(&ga, &gb, &pts, params).unwrap();
    (pts, out)
}

/// Share of points tracked within `tol` pixels of the true motion.
fn accuracy(
    pts: &[[f32; 2]],
    out: &[gpucv::flow::Tracked],
    motion: impl Fn(f64, f64) -> (f64, f64),
    tol: f64,
) -> (f64, f64) {
    let mut good = 0;
    let mut errs = Vec::new();
    for (p, t) in pts.iter().zip(out) {
        let (u, v) = motion(f64::from(p[0]), f64::from(p[1]));
        let e = (f64::from(t.x) - f64::from(p[0]) - u).hypot(f64::from(t.y) - f64::from(p[1]) - v);
        if t.found {
            errs.push(e);
        }
        if t.found && e <= tol {
            good += 1;
        }
    }
    errs.sort_by(f64::total_cmp);
    (good as f64 / pts.len() as f64, errs[errs.len() / 2])
}

pub(crate) type Motion = dyn Fn(f64, f64) -> (f64, f64);

#[test]
fn sparse_lk_recovers_subpixel_translations_and_rotations() {
    // (name, motion, tolerance in px, share of points within it, largest median error).
    // Translations: the 0.05 px. The other fields move a 21x21 window's pixels by up
    // to a few tenths of a pixel from its centre's motion, which a translational window cannot
    // follow; their bounds are cv2.calcOpticalFlowPyrLK's own results on the same motions of
    // the same image and corners (OpenCV's cubic resampling, 8-bit; tests/data/lk_motion_refs.py
    // prints them): median errors 0.1009, 0.1023 and 0.1471 px, and 91, 97 and 80 of its 101
    // points (90.1 %, 96.0 %, 79.2 %) within 0.3 px. gpucv must do at least as well.
    let rotation = |deg: f64| {
        move |x: f64, y: f64| {
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let (dx, dy) = (x - 128.0, y - 128.0);
            (c * dx - s * dy - dx, s * dx + c * dy - dy)
        }
    };
    let cases: [(&str, Box<Motion>, f64, f64, f64); 5] = [
        (
            "translation (2.35, -1.6)",
            Box::new(|_, _| (2.35, -1.6)),
            0.05,
            0.95,
            0.02,
        ),
        (
            "translation (7.4, 5.2), pyramid",
            Box::new(|_, _| (7.4, 5.2)),
            0.05,
            0.95,
            0.02,
        ),
        (
            "rotation 1.5 deg about the centre",
            Box::new(rotation(1.5)),
            0.3,
            0.9009,
            0.101,
        ),
        (
            "affine (scale 2 %, shear 1 %, shift (1, -0.5))",
            Box::new(|x, y| {
                let (dx, dy) = (x - 128.0, y - 128.0);
                (0.02 * dx - 0.01 * dy + 1.0, 0.01 * dx + 0.02 * dy - 0.5)
            }),
            0.3,
            0.96,
            0.1023,
        ),
        (
            "smooth non-rigid field",
            Box::new(|x, y| {
                let tau = std::f64::consts::TAU;
                (1.5 * (tau * y / 128.0).sin(), (tau * x / 160.0).cos())
            }),
            0.3,
            0.792,
            0.1471,
        ),
    ];
    for (name, motion, tol, want, max_median) in cases {
        let (a, b, w, h) = moved(&motion);
        let (pts, out) = track(&a, &b, w, h, &LkParams::default());
        assert!(pts.len() >= 50, "{name}: only {} corners", pts.len());
        let (share, median) = accuracy(&pts, &out, &motion, tol);
        assert!(
            share >= want,
            "{name}: {:.1} % within {tol} px (median error {median:.4})",
            100.0 * share
        );
        println!(
            "{name}: {:.1} % within {tol} px, median error {median:.4}",
            100.0 * share
        );
        assert!(
            median <= max_median,
            "{name}: median error {median} > {max_median}"
        );
    }
}

#[test]
fn lost_points_and_bad_input() {
    let g = gpu();
    let (a, b, w, h) = moved(|_, _| (1.0, 0.0));
    let ga = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &a).unwrap();
    let gb = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &b).unwrap();
    // A NaN point and a point in a flat corner of the sky are lost; a textured one is found.
    let out = g
        .track_points(
            &ga,
            &gb,
            &[[f32::NAN, 3.0], [89.0, 104.0]],
            &LkParams::default(),
        )
        .unwrap();
    assert!(!out[0].found);
    assert!(
        out[1].found && (out[1].x - 90.0).abs() < 0.1,
        "{:?}",
        out[1]
    );
    let e = g
        .track_points(
            &ga,
            &gb,
            &[[1.0, 1.0]],
            &LkParams {
                win_size: 20,
                ..LkParams::default()
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("odd"), "{e}");
    let e = g
        .track_points(
            &ga,
            &gb,
            &[[1.0, 1.0]],
            &LkParams {
                max_level: 9,
                ..LkParams::default()
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("pyramid levels"), "{e}");
    let small = GpuImage::<gpucv::Gray>::from_slice(g, 10, 10, &[0.0; 100]).unwrap();
    assert!(g
        .track_points(&ga, &small, &[[1.0, 1.0]], &LkParams::default())
        .is_err());
}

/// Sparse LK against cv2.calcOpticalFlowPyrLK (OpenCV's defaults) on a real frame pair, from
/// the same 500 cv2.goodFeaturesToTrack corners: returns (both tracked, within 0.1 px).
fn agreement_with_opencv(g: &gpucv::Gpu, pair: &str) -> (usize, usize) {
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(crate::common::data("opencv/manifest.json")).unwrap(),
    )
    .unwrap();
    let r = &manifest[format!("lk_{pair}")];
    let pair_list = |v: &serde_json::Value| -> Vec<[f32; 2]> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32])
            .collect()
    };
    let (pts, cv) = (pair_list(&r["points"]), pair_list(&r["tracked"]));
    let status: Vec<bool> = r["status"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_u64().unwrap() == 1)
        .collect();
    let a = load(&format!("{pair}1.png"));
    let b = load(&format!("{pair}2.png"));
    let upload = |img: &gpucv::cpu::CpuImage| {
        GpuImage::<gpucv::Gray>::from_slice(g, img.width as u32, img.height as u32, &img.data)
            .unwrap()
    };
    let (ga, gb) = (upload(&a), upload(&b));
    let ours = g
        .track_points(&ga, &gb, &pts, &LkParams::default())
        .unwrap();
    let both: Vec<usize> = (0..pts.len())
        .filter(|&i| status[i] && ours[i].found)
        .collect();
    let close = both
        .iter()
        .filter(|&&i| (ours[i].x - cv[i][0]).hypot(ours[i].y - cv[i][1]) <= 0.1)
        .count();
    println!(
        "{pair}: {} points, OpenCV tracked {}, gpucv {}, both {}, within 0.1 px of OpenCV {close}",
        pts.len(),
        status.iter().filter(|&&s| s).count(),
        ours.iter().filter(|t| t.found).count(),
        both.len()
    );
    // Both must track nearly all the corners, and agree on which.
    assert!(
        both.len() * 100 >= pts.len() * 95,
        "only {} of {} tracked by both",
        both.len(),
        pts.len()
    );
    (both.len(), close)
}

#[test]
fn sparse_lk_agrees_with_opencv_on_real_frames() {
    // The issue asks for 0.1 px on >= 95 % of the points both track. Measured: RubberWhale
    // 500 of 500, basketball 410 of 410 (OpenCV sums in 14-bit fixed point, gpucv in f32).
    for pair in ["rubberwhale", "basketball"] {
        let (both, close) = agreement_with_opencv(gpu(), pair);
        assert!(
            close * 100 >= both * 95,
            "{pair}: {close} of {both} within 0.1 px of OpenCV"
        );
    }
}

/// The GPU shape of the sparse tracker (a workgroup of 64 per point, the window's sums by
/// tree reductions) agrees with OpenCV as the CPU shape does, and with the CPU shape itself to
/// f32 rounding (the sums are added in another order), launching 64 invocations per point.
#[test]
fn sparse_lk_gpu_shape_agrees_with_opencv_and_the_cpu_shape() {
    let wide = gpucv::Gpu::with_options(gpucv::GpuOptions {
        shape: Some(gpucv::KernelShape::Subgroup),
        ..Default::default()
    })
    .unwrap();
    for pair in ["rubberwhale", "basketball"] {
        let (both, close) = agreement_with_opencv(&wide, pair);
        assert!(
            close * 100 >= both * 95,
            "{pair}: {close} of {both} within 0.1 px of OpenCV"
        );
    }
    let a = crate::common::upload_gray(&load("basketball1.png"));
    let b = crate::common::upload_gray(&load("basketball2.png"));
    let corners = gpu()
        .good_features_to_track(&a, &GoodFeatures::default())
        .unwrap();
    let pts: Vec<[f32; 2]> = corners.iter().map(|c| [c.x, c.y]).collect();
    let narrow = gpu()
        .track_points(&a, &b, &pts, &LkParams::default())
        .unwrap();
    let (wa, wb) = (
        GpuImage::<gpucv::Gray>::from_slice(
            &wide,
            a.width(),
            a.height(),
            &a.download(gpu()).unwrap(),
        )
        .unwrap(),
        GpuImage::<gpucv::Gray>::from_slice(
            &wide,
            b.width(),
            b.height(),
            &b.download(gpu()).unwrap(),
        )
        .unwrap(),
    );
    let shaped = wide
        .track_points(&wa, &wb, &pts, &LkParams::default())
        .unwrap();
    let same = narrow
        .iter()
        .zip(&shaped)
        .filter(|(p, q)| p.found == q.found && (!p.found || (p.x - q.x).hypot(p.y - q.y) <= 1e-3))
        .count();
    println!(
        "basketball: {same} of {} points the same in both shapes",
        pts.len()
    );
    assert!(same * 100 >= pts.len() * 99, "{same} of {}", pts.len());
    let points = GpuImage::<gpucv::Complex>::from_slice(&wide, pts.len() as u32, 1, &pts).unwrap();
    let mut rec = wide.recorder();
    rec.log_dispatches();
    rec.lk_track(&wa, &wb, &points, &LkParams::default())
        .unwrap();
    let report = rec.submit().unwrap();
    let lk: Vec<u64> = report
        .dispatches
        .iter()
        .filter(|d| d.kernel == "flow/lk_sparse_group")
        .map(|d| d.invocations)
        .collect();
    assert!(
        !lk.is_empty() && lk.iter().all(|&n| n == 64 * pts.len() as u64),
        "{lk:?}"
    );
}

#[test]
fn forward_backward_check_drops_points_that_do_not_track_back() {
    let g = gpu();
    let a = crate::common::upload_gray(&load("basketball1.png"));
    let b = crate::common::upload_gray(&load("basketball2.png"));
    let corners = g
        .good_features_to_track(
            &a,
            &GoodFeatures {
                max_corners: 500,
                quality_level: 0.01,
                min_distance: 7.0,
                ..GoodFeatures::default()
            },
        )
        .unwrap();
    let pts: Vec<[f32; 2]> = corners.iter().map(|c| [c.x, c.y]).collect();
    let plain = g.track_points(&a, &b, &pts, &LkParams::default()).unwrap();
    let fb = g
        .track_points(
            &a,
            &b,
            &pts,
            &LkParams {
                forward_backward: Some(0.5),
                ..LkParams::default()
            },
        )
        .unwrap();
    let back_pts: Vec<[f32; 2]> = plain.iter().map(|t| [t.x, t.y]).collect();
    let back = g
        .track_points(&b, &a, &back_pts, &LkParams::default())
        .unwrap();
    let (mut kept, mut dropped) = (0, 0);
    for i in 0..pts.len() {
        // Independent of the check's own code path: the two runs done here by hand.
        let returns = plain[i].found
            && back[i].found
            && (back[i].x - pts[i][0]).hypot(back[i].y - pts[i][1]) <= 0.5;
        assert_eq!(fb[i].found, returns, "point {i}");
        if fb[i].found {
            assert_eq!((fb[i].x, fb[i].y), (plain[i].x, plain[i].y));
            kept += 1;
        } else if plain[i].found {
            dropped += 1;
        }
    }
    println!("forward-backward 0.5 px on basketball: {kept} kept, {dropped} dropped");
    assert!(kept * 10 >= pts.len() * 7 && dropped > 0);
}

#[test]
fn ten_thousand_points_in_one_submission() {
    let g = gpu();
    let (a, b, w, h) = moved(|_, _| (1.25, -0.5));
    let ga = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &a).unwrap();
    let gb = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &b).unwrap();
    let pts: Vec<[f32; 2]> = (0..10_000)
        .map(|i| [28.0 + (i % 100) as f32 * 2.0, 28.0 + (i / 100) as f32 * 2.0])
        .collect();
    let t = std::time::Instant::now();
    let out = g
        .track_points(&ga, &gb, &pts, &LkParams::default())
        .unwrap();
    assert_eq!(out.len(), 10_000);
    // Grid points include flat sky: those are lost; the others move by (1.25, -0.5).
    let found: Vec<usize> = (0..pts.len()).filter(|&i| out[i].found).collect();
    assert!(found.len() > 5_000, "only {} found", found.len());
    let good = found
        .iter()
        .filter(|&&i| (out[i].x - pts[i][0] - 1.25).hypot(out[i].y - pts[i][1] + 0.5) <= 0.1)
        .count();
    assert!(
        good * 100 >= found.len() * 90,
        "{good} of {} within 0.1 px",
        found.len()
    );
    println!(
        "10,000 points: {} found, {good} within 0.1 px, {:?}",
        found.len(),
        t.elapsed()
    );
}

#[test]
fn flo_files_read_and_write_as_opencv_does() {
    let path = crate::common::data("opencv/field_7x5.flo");
    let (w, h, flow) = gpucv::flow::read_flo(&path).unwrap();
    assert_eq!((w, h), (7, 5));
    for y in 0..5 {
        for x in 0..7 {
            let f = flow[y * 7 + x];
            assert_eq!(f, [x as f32 - 3.5 + 0.25 * y as f32, 0.5 * y as f32 - 1.0]);
        }
    }
    // Written back, the bytes are cv2.writeOpticalFlow's.
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/output/field.flo");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    gpucv::flow::write_flo(&out, w, h, &flow).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&path).unwrap());
    // Truncated or foreign files are errors that say why.
    let bad = out.with_extension("bad.flo");
    std::fs::write(&bad, &std::fs::read(&path).unwrap()[..50]).unwrap();
    let e = gpucv::flow::read_flo(&bad).unwrap_err();
    assert!(e.to_string().contains("bytes"), "{e}");
    std::fs::write(&bad, b"P5\n7 5\n255\n....").unwrap();
    let e = gpucv::flow::read_flo(&bad).unwrap_err();
    assert!(e.to_string().contains("magic"), "{e}");
    assert!(gpucv::flow::write_flo(&out, 3, 3, &[[0.0; 2]; 8]).is_err());
}

#[test]
fn the_colour_wheel_codes_direction_and_length() {
    use gpucv::flow::flow_to_color;
    let c = flow_to_color(
        &[
            [0.0, 0.0],
            [1.0, 0.0],
            [-1.0, 0.0],
            [0.0, 1.0],
            [0.5, 0.0],
            [2.0, 0.0],
            [f32::NAN, 0.0],
        ],
        Some(1.0),
    );
    assert_eq!(c[0], [255, 255, 255, 255], "no motion is white");
    // Middlebury's coding: right is red, left is cyan-blue, down is yellow-green.
    assert!(
        c[1][0] == 255 && c[1][1] < 10 && c[1][2] < 60,
        "right: {:?}",
        c[1]
    );
    assert!(c[2][0] < 10 && c[2][2] > 200, "left: {:?}", c[2]);
    assert!(c[3][1] > 200 && c[3][2] < 10, "down: {:?}", c[3]);
    // Half the length: half as saturated; beyond the maximum: dimmed; NaN: black.
    assert!(c[4][1] > 120 && c[4][1] < 135, "half: {:?}", c[4]);
    assert_eq!(c[5][0], 191);
    assert_eq!(c[6], [0, 0, 0, 255]);
}

/// Mean endpoint error of a dense flow against `motion`, over all pixels more than `margin`
/// from the border, and over those with confidence >= `conf`.
pub(crate) fn dense_epe(
    flow: &[[f32; 4]],
    w: usize,
    h: usize,
    motion: &Motion,
    margin: usize,
    conf: f32,
) -> (f64, f64, f64) {
    let (mut all, mut n, mut good, mut ng) = (0.0, 0usize, 0.0, 0usize);
    for y in margin..h - margin {
        for x in margin..w - margin {
            let f = flow[y * w + x];
            let (u, v) = motion(x as f64, y as f64);
            let e = (f64::from(f[0]) - u).hypot(f64::from(f[1]) - v);
            all += e;
            n += 1;
            if f[2] >= conf {
                good += e;
                ng += 1;
            }
        }
    }
    (
        all / n as f64,
        good / ng.max(1) as f64,
        ng as f64 / n as f64,
    )
}

pub(crate) fn dense(
    a: &[f32],
    b: &[f32],
    w: usize,
    h: usize,
    p: &gpucv::flow::DenseParams,
) -> Vec<[f32; 4]> {
    dense_on(gpu(), a, b, w, h, p)
}

fn dense_on(
    g: &gpucv::Gpu,
    a: &[f32],
    b: &[f32],
    w: usize,
    h: usize,
    p: &gpucv::flow::DenseParams,
) -> Vec<[f32; 4]> {
    let ga = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, a).unwrap();
    let gb = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, b).unwrap();
    let mut rec = g.recorder();
    let f = rec.dense_flow(&ga, &gb, p).unwrap();
    rec.submit().unwrap();
    f.download(g).unwrap()
}

/// The small motions of the camera image that dense LK is held to, each with the bound on
/// its mean endpoint error over pixels 16 or more from the border (sky included); DIS is
/// compared with LK on the same (tests/suite/dis.rs).
pub(crate) fn small_motions() -> Vec<(&'static str, Box<Motion>, f64)> {
    vec![
        ("translation (0.3, 0.2)", Box::new(|_, _| (0.3, 0.2)), 0.1),
        (
            "translation (2.35, -1.6)",
            Box::new(|_, _| (2.35, -1.6)),
            0.15,
        ),
        ("translation (7.4, 5.2)", Box::new(|_, _| (7.4, 5.2)), 0.15),
        (
            "rotation 2 deg",
            Box::new(|x, y| {
                let (c, s) = ((2f64).to_radians().cos(), (2f64).to_radians().sin());
                let (dx, dy) = (x - 128.0, y - 128.0);
                (c * dx - s * dy - dx, s * dx + c * dy - dy)
            }),
            0.3,
        ),
        (
            "affine (scale 2 %, shear 1 %, shift (1, -0.5))",
            Box::new(|x, y| {
                let (dx, dy) = (x - 128.0, y - 128.0);
                (0.02 * dx - 0.01 * dy + 1.0, 0.01 * dx + 0.02 * dy - 0.5)
            }),
            0.3,
        ),
        (
            "smooth non-rigid field",
            Box::new(|x, y| {
                let tau = std::f64::consts::TAU;
                (1.5 * (tau * y / 128.0).sin(), (tau * x / 160.0).cos())
            }),
            0.3,
        ),
    ]
}

#[test]
fn dense_lk_follows_known_motions() {
    // cv2.calcOpticalFlowFarneback (0.5, 3, 15, 3, 5, 1.2) on the first four motions of the
    // same image (OpenCV's own cubic resampling, 8-bit): 0.14, 1.00, 3.59 and 1.38 px.
    let cases = small_motions();
    let mut lambda = None;
    for (name, motion, bound) in cases {
        let (a, b, w, h) = moved(&motion);
        let f = dense(&a, &b, w, h, &gpucv::flow::DenseParams::default());
        let (all, confident, share) = dense_epe(&f, w, h, &*motion, 16, 1.0);
        println!(
            "{name}: mean EPE {all:.4} px; {confident:.4} px on the {:.0} % of pixels with confidence >= 1",
            100.0 * share
        );
        assert!(all <= bound, "{name}: mean EPE {all} > {bound}");
        // The confidence is the first frame's window tensor's smaller eigenvalue (the same
        // frame in every case), against an f64 computation of it.
        let (want, tol) = lambda.get_or_insert_with(|| smaller_eigenvalue(&a, w, h, 15));
        for (i, p) in f.iter().enumerate() {
            let d = (f64::from(p[2]) - want[i]).abs();
            assert!(
                d <= *tol,
                "{name}: confidence at ({}, {}) {} vs {} (> {tol})",
                i % w,
                i / w,
                p[2],
                want[i]
            );
        }
        // Textured windows solve well: the confident pixels' mean error is at most the
        // frame's (which the flat sky, held near the coarse flow, raises), on a real share.
        assert!(
            confident <= all && share >= 0.25,
            "{name}: confident {confident} vs all {all} on {share}"
        );
    }
}

/// The smaller eigenvalue of the mean structure tensor over a `win x win` window (reflect-101)
/// of the Scharr gradient / 32 (reflect-101) of `img`, in f64, and a bound on the f32 error of
/// computing it as dense LK does. The window sums run along lines of up to 256 pixels (rows,
/// then columns), each step adding one product and removing one: two roundings of a sum at
/// most win M, M = max (Ix^2 + Iy^2); 2 (256 + win) u win M per line, then divided by win (u
/// M more): (2 (256 + win) + 1) u M per mean, twice (rows, columns). A 2x2 symmetric matrix's
/// eigenvalues move by at most its perturbation's Frobenius norm, 2 e for entries off by e;
/// the closed form (a + c) / 2 - sqrt(((a - c) / 2)^2 + b^2) rounds by at most 16 u M more.
/// The gradient itself: six terms of at most 10 255 / 32, 6 u 255 off, so a product errs by
/// 2 |I'| 6 u 255 + u M with |I'| <= 16 255 / 32.
fn smaller_eigenvalue(img: &[f32], w: usize, h: usize, win: usize) -> (Vec<f64>, f64) {
    let b = gpucv::Border::Reflect101;
    let at = |x: i64, y: i64| -> f64 {
        let xi = b.index(x, w as i64).unwrap() as usize;
        let yi = b.index(y, h as i64).unwrap() as usize;
        f64::from(img[yi * w + xi])
    };
    let mut prod = vec![[0.0f64; 3]; w * h];
    let mut m = 0.0f64;
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let gx = (3.0 * (at(x + 1, y - 1) - at(x - 1, y - 1))
                + 10.0 * (at(x + 1, y) - at(x - 1, y))
                + 3.0 * (at(x + 1, y + 1) - at(x - 1, y + 1)))
                / 32.0;
            let gy = (3.0 * (at(x - 1, y + 1) - at(x - 1, y - 1))
                + 10.0 * (at(x, y + 1) - at(x, y - 1))
                + 3.0 * (at(x + 1, y + 1) - at(x + 1, y - 1)))
                / 32.0;
            prod[y as usize * w + x as usize] = [gx * gx, gx * gy, gy * gy];
            m = m.max(gx * gx + gy * gy);
        }
    }
    let r = (win / 2) as i64;
    let idx = |v: i64, n: usize| b.index(v, n as i64).unwrap() as usize;
    let mut rows = vec![[0.0f64; 3]; w * h];
    for y in 0..h {
        for x in 0..w as i64 {
            let mut s = [0.0; 3];
            for i in -r..=r {
                let p = prod[y * w + idx(x + i, w)];
                (0..3).for_each(|c| s[c] += p[c] / win as f64);
            }
            rows[y * w + x as usize] = s;
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h as i64 {
        for x in 0..w {
            let mut s = [0.0; 3];
            for j in -r..=r {
                let p = rows[idx(y + j, h) * w + x];
                (0..3).for_each(|c| s[c] += p[c] / win as f64);
            }
            let (a, bb, c) = (s[0], s[1], s[2]);
            out[y as usize * w + x] = (a + c) / 2.0 - (((a - c) / 2.0).powi(2) + bb * bb).sqrt();
        }
    }
    let u = f64::from(f32::EPSILON) / 2.0;
    let per_mean = (2.0 * (256.0 + win as f64) + 1.0) * u * m;
    let grad = 2.0 * (16.0 * 255.0 / 32.0) * 6.0 * u * 255.0 + u * m;
    (out, 2.0 * (2.0 * per_mean + grad) + 16.0 * u * m)
}

/// The largest difference of two flows over the pixels both call confident (the smaller
/// eigenvalue of the window's tensor at least 1): in flat windows the damped solve turns f32
/// rounding into visible differences.
fn largest_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .filter(|(p, q)| p[2] >= 1.0 && q[2] >= 1.0)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0f32, f32::max)
}

/// The GPU shape of dense LK's running sums (segments of at most 16 pixels per invocation
/// instead of a line each) follows the same motions as the CPU shape: the same flow to f32
/// rounding where the windows have texture (the sums restart at other places), the same
/// accuracy, and an invocation per pixel on this small frame.
#[test]
fn dense_lk_gpu_shape_agrees_with_the_cpu_shape() {
    let wide = gpucv::Gpu::with_options(gpucv::GpuOptions {
        shape: Some(gpucv::KernelShape::Workgroup),
        ..Default::default()
    })
    .unwrap();
    let motions: [(&str, Box<Motion>); 2] = [
        ("translation (2.35, -1.6)", Box::new(|_, _| (2.35, -1.6))),
        (
            "smooth non-rigid field",
            Box::new(|x, y| {
                let tau = std::f64::consts::TAU;
                (1.5 * (tau * y / 128.0).sin(), (tau * x / 160.0).cos())
            }),
        ),
    ];
    let one_step = gpucv::flow::DenseParams {
        max_level: 0,
        iters: 1,
        ..Default::default()
    };
    let params = gpucv::flow::DenseParams::default();
    for (name, motion) in motions {
        let (a, b, w, h) = moved(&motion);
        let narrow = dense(&a, &b, w, h, &one_step);
        let shaped = dense_on(&wide, &a, &b, w, h, &one_step);
        let worst = largest_difference(&narrow, &shaped);
        println!("{name}: one step, largest difference {worst:.2e} px");
        assert!(
            worst <= 1e-3,
            "{name}: one step, the shapes differ by {worst} px"
        );
        let (a, b, w, h) = moved(&motion);
        let narrow = dense(&a, &b, w, h, &params);
        let shaped = dense_on(&wide, &a, &b, w, h, &params);
        let worst = largest_difference(&narrow, &shaped);
        let (e_narrow, _, _) = dense_epe(&narrow, w, h, &*motion, 16, 1.0);
        let (e_wide, _, _) = dense_epe(&shaped, w, h, &*motion, 16, 1.0);
        println!("{name}: EPE {e_narrow:.4} / {e_wide:.4} px, largest difference {worst:.2e} px");
        assert!(worst <= 1e-3, "{name}: the shapes differ by {worst} px");
        assert!(
            (e_narrow - e_wide).abs() <= 1e-3,
            "{name}: {e_narrow} vs {e_wide}"
        );
    }
    let invocations = |g: &gpucv::Gpu| {
        let img = GpuImage::<gpucv::Gray>::from_slice(g, 320, 240, &vec![1.0; 320 * 240]).unwrap();
        let mut rec = g.recorder();
        rec.log_dispatches();
        rec.dense_flow(&img, &img, &params).unwrap();
        let report = rec.submit().unwrap();
        report
            .dispatches
            .iter()
            .filter(|d| d.kernel == "flow/dense_rows")
            .map(|d| d.invocations)
            .max()
            .unwrap()
    };
    // The finest level's rows: 240 lines (in 64-invocation workgroups); on the GPU shape,
    // segments short enough for 65,536 invocations: here one pixel each.
    assert_eq!(invocations(gpu()), 256);
    assert_eq!(invocations(&wide), 240 * 320);
}

#[test]
fn tracks_follow_a_sequence_and_are_topped_up() {
    let g = gpu();
    let mut tracker = gpucv::flow::Tracker::new(gpucv::flow::TrackerParams {
        max_tracks: 120,
        ..Default::default()
    });
    let step = (1.5, 0.7);
    let frames = 6;
    for k in 0..frames {
        let s = k as f64;
        let (_, b, w, h) = moved(move |_, _| (step.0 * s, step.1 * s));
        let img = GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &b).unwrap();
        tracker.step(g, img).unwrap();
    }
    let active: Vec<&gpucv::flow::Track> = tracker.active().collect();
    // The camera image offers about a hundred corners 10 px apart.
    assert!(
        active.len() <= 120 && active.len() >= 80,
        "{} active",
        active.len()
    );
    // Tracks that lived through the whole sequence moved by 5 steps, each point by one
    // (those starting 16 px or more inside: the synthetic frames repeat their edge pixels,
    // which do not move).
    let full: Vec<&&gpucv::flow::Track> = active
        .iter()
        .filter(|t| t.points.len() == frames)
        .filter(|t| {
            let (_, x, y) = t.points[0];
            (16.0..240.0).contains(&x) && (16.0..240.0).contains(&y)
        })
        .collect();
    assert!(full.len() >= 50, "only {} tracks lasted", full.len());
    let mut good = 0;
    for t in &full {
        let (f0, x0, y0) = t.points[0];
        let (f1, x1, y1) = *t.points.last().unwrap();
        assert_eq!((f0, f1), (0, frames - 1));
        let n = (frames - 1) as f32;
        if (x1 - x0 - 1.5 * n).hypot(y1 - y0 - 0.7 * n) <= 0.2 {
            good += 1;
        }
    }
    assert!(
        good * 10 >= full.len() * 9,
        "{good} of {} within 0.2 px after 5 frames",
        full.len()
    );
    // Ids are unique; the overlay draws on the frame.
    let mut ids: Vec<u64> = tracker.tracks.iter().map(|t| t.id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), tracker.tracks.len());
    let (frame, trail) = (frames - 1, 3);
    let mut canvas = vec![[0u8, 0, 0, 255]; 256 * 256];
    gpucv::flow::draw_tracks(&mut canvas, 256, 256, &tracker.tracks, frame, trail);
    // What is drawn lies on the tracks alive at the frame: each line joins two of a track's
    // last `trail` + 1 positions rounded to pixels (0.5 per axis) by steps truncated to whole
    // pixels (under 1 more), each dot is the current rounded position and its 8 neighbours:
    // every drawn pixel within 1.5 per axis, 1.5 sqrt 2 in all, of a segment of a track.
    let segments: Vec<([f64; 2], [f64; 2])> = tracker
        .tracks
        .iter()
        .filter_map(|t| {
            let end = t.points.iter().position(|p| p.0 == frame)?;
            let pts = &t.points[end.saturating_sub(trail)..=end];
            let xy = |p: &(usize, f32, f32)| [f64::from(p.1), f64::from(p.2)];
            Some(
                pts.windows(2)
                    .map(|q| (xy(&q[0]), xy(&q[1])))
                    .chain(std::iter::once((
                        xy(&pts[pts.len() - 1]),
                        xy(&pts[pts.len() - 1]),
                    )))
                    .collect::<Vec<_>>(),
            )
        })
        .flatten()
        .collect();
    let distance = |p: [f64; 2], (a, b): ([f64; 2], [f64; 2])| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
    };
    let mut drawn = 0;
    for (i, px) in canvas.iter().enumerate() {
        if px[..3] == [0, 0, 0] {
            continue;
        }
        drawn += 1;
        let p = [(i % 256) as f64, (i / 256) as f64];
        let near = segments
            .iter()
            .map(|&s| distance(p, s))
            .fold(f64::INFINITY, f64::min);
        assert!(
            near <= 1.5 * std::f64::consts::SQRT_2 + 1e-9,
            "pixel ({}, {}) drawn {near:.2} px from every track",
            p[0],
            p[1]
        );
    }
    // And every track alive at the frame is drawn: its dot at least.
    for t in tracker.active() {
        let &(f, x, y) = t.points.last().unwrap();
        assert_eq!(f, frame);
        let (x, y) = (x.round() as i64, y.round() as i64);
        // A position that rounds off the canvas has only its clipped dot drawn.
        if (0..256).contains(&x) && (0..256).contains(&y) {
            assert_ne!(
                canvas[(y * 256 + x) as usize][..3],
                [0, 0, 0],
                "track {} not drawn",
                t.id
            );
        }
    }
    assert!(drawn > 0);
}

#[test]
fn the_gpu_colour_wheel_matches_the_host_one() {
    let g = gpu();
    // Every direction and lengths up to twice the scale, plus a non-finite vector.
    let (w, h) = (64u32, 48u32);
    let field: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            if i == 7 {
                return [f32::NAN, 0.0, 0.0, 0.0];
            }
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            [(x - 32.0) * 0.25, (y - 24.0) * 0.25, 0.0, 0.0]
        })
        .collect();
    let img = GpuImage::<gpucv::Rgba>::from_slice(g, w, h, &field).unwrap();
    let mut rec = g.recorder();
    let col = rec.flow_color(&img, 5.0).unwrap();
    rec.submit().unwrap();
    let got = col.download(g).unwrap();
    let uv: Vec<[f32; 2]> = field.iter().map(|f| [f[0], f[1]]).collect();
    let want = gpucv::flow::flow_to_color(&uv, Some(5.0));
    let mut worst = 0.0f32;
    for (a, b) in got.iter().zip(&want) {
        for c in 0..4 {
            worst = worst.max((a[c] - f32::from(b[c])).abs());
        }
    }
    // f32 atan2 and rounding in another order: at most one level of 255.
    assert!(worst <= 1.0, "GPU and host colours differ by {worst}");
    let mut rec = g.recorder();
    assert!(rec.flow_color(&img, 0.0).is_err());
}
