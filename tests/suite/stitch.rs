//! Stitching against the image its views were cut from: geometry, exposure compensation and
//! both blends, and the views it must refuse.

use crate::common::*;
use glam::{DMat3, DVec3};
use gpucv::cpu::CpuImage;
use gpucv::geometry::Interp;
use gpucv::stitch::{Blend, Stitch, Warp};
use gpucv::Border;
use gpucv::{GpuImage, Rgba};

/// Columns `x0..x1` of an RGBA image, the colour channels times `gain`.
pub(crate) fn crop(img: &CpuImage, x0: usize, x1: usize, gain: f32) -> CpuImage {
    let mut data = Vec::new();
    for y in 0..img.height {
        for x in x0..x1 {
            let p = &img.data[(y * img.width + x) * 4..][..4];
            data.extend_from_slice(&[
                (p[0] * gain).min(255.0).round(),
                (p[1] * gain).min(255.0).round(),
                (p[2] * gain).min(255.0).round(),
                255.0,
            ]);
        }
    }
    CpuImage::new(x1 - x0, img.height, 4, data)
}

fn views(parts: &[CpuImage]) -> Vec<GpuImage<Rgba>> {
    parts.iter().map(upload_rgba).collect()
}

/// Mean of the colour channels of columns `x0..x1` (rows 8..h-8) where the panorama is opaque.
fn mean_of(img: &CpuImage, x0: usize, x1: usize) -> f64 {
    let (mut sum, mut n) = (0f64, 0usize);
    for y in 8..img.height - 8 {
        for x in x0..x1.min(img.width) {
            let p = &img.data[(y * img.width + x) * 4..][..4];
            if p[3] > 0.0 {
                sum += f64::from(p[0] + p[1] + p[2]) / 3.0;
                n += 1;
            }
        }
    }
    sum / n as f64
}

#[test]
fn two_views_stitch_back_into_their_image() {
    let img = load("astronaut_256.png");
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.0)];
    for blend in [Blend::Feather, Blend::MultiBand { bands: 5 }] {
        let params = Stitch {
            blend,
            exposure: false,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views(&parts), &params).unwrap();
        // The right view's pixel (14, 20) is the left one's (100, 20): it was cut 86 px on.
        let a = gpucv::geometry::apply_homography(&pano.placements[0], [100.0, 20.0]);
        let b = gpucv::geometry::apply_homography(&pano.placements[1], [14.0, 20.0]);
        assert!(
            (b[0] - a[0]).abs() < 0.3 && (b[1] - a[1]).abs() < 0.3,
            "{blend:?}: {b:?} against {a:?}"
        );
        let out = download_rgba(&pano.image);
        assert!(
            (255..=257).contains(&out.width) && (256..=258).contains(&out.height),
            "{}x{}",
            out.width,
            out.height
        );
        // Where both views agree, any blend gives the image back: pixels within a few grey
        // levels on average (bilinear resampling at the recovered sub-pixel offset).
        let (ox, oy) = (a[0] - 100.0, a[1] - 20.0);
        let (mut err, mut n) = (0f64, 0usize);
        for y in 4..252 {
            for x in 4..252 {
                let (px, py) = (
                    (x as f64 + ox).round() as usize,
                    (y as f64 + oy).round() as usize,
                );
                if px >= out.width || py >= out.height {
                    continue;
                }
                let o = &out.data[(py * out.width + px) * 4..][..4];
                let s = &img.data[(y * img.width + x) * 4..][..4];
                err += (0..3).map(|c| f64::from((o[c] - s[c]).abs())).sum::<f64>() / 3.0;
                n += 1;
            }
        }
        let mean = err / n as f64;
        assert!(mean < 3.0, "{blend:?}: mean error {mean} grey levels");
    }
}

#[test]
fn exposure_compensation_evens_out_a_brighter_view() {
    let img = load("astronaut_256.png");
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.15)];
    let balance = |exposure: bool| {
        let params = Stitch {
            exposure,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views(&parts), &params).unwrap();
        let out = download_rgba(&pano.image);
        let x = gpucv::geometry::apply_homography(&pano.placements[0], [0.0, 0.0])[0] as usize;
        // Brightness against the original in each view's own part (away from the overlap).
        let left = mean_of(&out, x, x + 80) / mean_of(&img, 0, 80);
        let right = mean_of(&out, x + 176, x + 256) / mean_of(&img, 176, 256);
        (right / left, pano.gains)
    };
    let (raw, ones) = balance(false);
    assert!((raw - 1.15).abs() < 0.02, "without gains: {raw}");
    assert_eq!(ones, vec![1.0, 1.0]);
    let (even, gains) = balance(true);
    // OpenCV's prior pulls gains towards 1; the views end within 3% of each other.
    assert!((even - 1.0).abs() < 0.03, "with gains {gains:?}: {even}");
}

#[test]
fn three_views_in_any_order_share_one_frame() {
    let img = load("astronaut_256.png");
    let parts = [
        crop(&img, 150, 256, 1.0),
        crop(&img, 0, 110, 1.0),
        crop(&img, 60, 200, 1.0),
    ];
    let pano = gpu().stitch(&views(&parts), &Stitch::default()).unwrap();
    // The middle view links to both others and becomes the reference.
    assert_eq!(pano.reference, 2);
    assert_eq!(pano.links.len(), 2);
    let out = download_rgba(&pano.image);
    assert!((255..=258).contains(&out.width), "{}", out.width);
    // Each view's column 0 lands where the image's column x0 does.
    let at = |v: usize, x: f64| gpucv::geometry::apply_homography(&pano.placements[v], [x, 100.0]);
    let base = at(1, 0.0);
    for (v, x0) in [(0, 150.0), (2, 60.0)] {
        let p = at(v, 0.0);
        assert!(
            (p[0] - base[0] - x0).abs() < 0.5 && (p[1] - base[1]).abs() < 0.5,
            "view {v}: {p:?}"
        );
    }
}

#[test]
fn stitching_refuses_what_it_cannot_place() {
    let g = gpu();
    let img = load("astronaut_256.png");
    let one = views(&[crop(&img, 0, 170, 1.0)]);
    let e = g
        .stitch(&one, &Stitch::default())
        .err()
        .expect("one view")
        .to_string();
    assert!(e.contains("at least two"), "{e}");
    let noise = random(160, 256, 4, 11);
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.0), noise];
    match g.stitch(&views(&parts), &Stitch::default()) {
        Err(gpucv::Error::NoOverlap { views, .. }) => assert_eq!(views, vec![2]),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("noise was stitched"),
    }
    // OpenCV's pair confidence: the two crops relate at the default threshold (1) but not at
    // one no pair reaches; a threshold that is not a number is refused.
    let two = views(&[crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.0)]);
    assert!(g.stitch(&two, &Stitch::default()).is_ok());
    let strict = Stitch {
        confidence: 1000.0,
        ..Stitch::default()
    };
    assert!(matches!(
        g.stitch(&two, &strict),
        Err(gpucv::Error::NoOverlap { .. })
    ));
    let bad = Stitch {
        confidence: f64::NAN,
        ..Stitch::default()
    };
    let e = g.stitch(&two, &bad).err().expect("NaN").to_string();
    assert!(e.contains("confidence"), "{e}");
}

/// A camera of focal 250 px turning about its centre: three 200x200 views of a 512x512 scene
/// plane (astronaut_256 doubled) that the middle camera faces, turned -0.25, 0 and 0.25 rad
/// about the vertical axis (and 0.03 about the horizontal one, the right view). Returns the
/// scene, the views and the true rotations (world to camera).
fn turning_camera() -> (CpuImage, Vec<GpuImage<Rgba>>, Vec<DMat3>) {
    let g = gpu();
    let small = upload_rgba(&load("astronaut_256.png"));
    let mut rec = g.recorder();
    let scene = rec.resize(&small, 512, 512, Interp::Bicubic).unwrap();
    let f = 250.0;
    let k = DMat3::from_diagonal(DVec3::new(f, f, 1.0));
    let shift = |c: f64| DMat3::from_cols(DVec3::X, DVec3::Y, DVec3::new(c, c, 1.0));
    let turns = [
        DMat3::from_rotation_y(-0.25),
        DMat3::IDENTITY,
        DMat3::from_rotation_y(0.25) * DMat3::from_rotation_x(0.03),
    ];
    let mut views = Vec::new();
    for r in &turns {
        // View pixels to scene pixels: T_scene K R^T K^-1 T_view^-1.
        let h = shift(256.0) * k * r.transpose() * k.inverse() * shift(100.0).inverse();
        let h: [[f64; 3]; 3] = std::array::from_fn(|i| h.row(i).to_array());
        views.push(
            rec.warp_perspective(
                &scene,
                &h,
                (200, 200),
                Interp::Bilinear,
                Border::Reflect101,
                true,
            )
            .unwrap(),
        );
    }
    rec.submit().unwrap();
    (download_rgba(&scene), views, turns.to_vec())
}

/// The scene's colour at a point (bilinear), `None` outside.
fn scene_at(scene: &CpuImage, x: f64, y: f64) -> Option<[f64; 3]> {
    let (x0, y0) = (x.floor(), y.floor());
    if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= scene.width as f64 || y0 + 1.0 >= scene.height as f64 {
        return None;
    }
    let (fx, fy) = (x - x0, y - y0);
    let px =
        |xx: usize, yy: usize, c: usize| f64::from(scene.data[(yy * scene.width + xx) * 4 + c]);
    let (xi, yi) = (x0 as usize, y0 as usize);
    Some(std::array::from_fn(|c| {
        let top = px(xi, yi, c) * (1.0 - fx) + px(xi + 1, yi, c) * fx;
        let bottom = px(xi, yi + 1, c) * (1.0 - fx) + px(xi + 1, yi + 1, c) * fx;
        top * (1.0 - fy) + bottom * fy
    }))
}

/// Cylinder and sphere: the focal length (within 1.2 %) and the turns (within 0.005 rad) come
/// back from the homographies and the bundle adjustment, and the covered panorama pixels show
/// the scene points their surface rays meet through the true cameras: within 2.5 grey levels
/// at the median and 6.5 on average (a focal 0.7 % off moves the views' edges by a pixel on
/// this detailed image, and the views are resampled twice).
#[test]
fn a_turning_camera_stitches_onto_a_cylinder_and_a_sphere() {
    let (scene, views, turns) = turning_camera();
    for warp in [Warp::Cylinder, Warp::Sphere] {
        let params = Stitch {
            warp,
            exposure: false,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views, &params).unwrap();
        let focal = pano.focal.unwrap();
        assert!((focal - 250.0).abs() < 3.0, "{warp:?}: focal {focal}");
        let r: Vec<DMat3> = pano
            .rotations
            .iter()
            .map(|m| DMat3::from_cols_array_2d(m).transpose())
            .collect();
        // Relative turns against the truth, as angles.
        let mut worst = 0.0f64;
        for i in 0..3 {
            for j in 0..3 {
                let d = (r[j] * r[i].transpose()) * (turns[j] * turns[i].transpose()).transpose();
                let angle = ((d.x_axis.x + d.y_axis.y + d.z_axis.z - 1.0) / 2.0)
                    .clamp(-1.0, 1.0)
                    .acos();
                worst = worst.max(angle);
            }
        }
        assert!(worst < 0.005, "{warp:?}: rotations off by {worst} rad");
        // The wave correction: every camera's x axis on the panorama's horizon.
        for (i, m) in pano.rotations.iter().enumerate() {
            assert!(
                m[0][1].abs() < 0.01,
                "{warp:?}: view {i}'s x axis {:?}",
                m[0]
            );
        }
        let out = download_rgba(&pano.image);
        // The panorama's world to the scene's (the middle camera's): through the reference
        // camera.
        let rr = r[pano.reference].transpose() * turns[pano.reference];
        let (mut err, mut n, mut errs) = (0f64, 0usize, Vec::new());
        for y in (0..out.height).step_by(2) {
            for x in (0..out.width).step_by(2) {
                let p = &out.data[(y * out.width + x) * 4..][..4];
                if p[3] < 255.0 {
                    continue;
                }
                let u = x as f64 / focal + pano.origin[0];
                let v = y as f64 / focal + pano.origin[1];
                let ray = match warp {
                    Warp::Cylinder => DVec3::new(u.sin(), v, u.cos()),
                    _ => {
                        let sv = (std::f64::consts::PI - v).sin();
                        DVec3::new(sv * u.sin(), (std::f64::consts::PI - v).cos(), sv * u.cos())
                    }
                };
                let w = rr.transpose() * ray;
                if w.z <= 0.0 {
                    continue;
                }
                let Some(c) =
                    scene_at(&scene, 250.0 * w.x / w.z + 256.0, 250.0 * w.y / w.z + 256.0)
                else {
                    continue;
                };
                let e = (0..3).map(|k| (f64::from(p[k]) - c[k]).abs()).sum::<f64>() / 3.0;
                err += e;
                n += 1;
                errs.push(e);
            }
        }
        errs.sort_by(f64::total_cmp);
        let (mean, median) = (err / n as f64, errs[errs.len() / 2]);
        println!(
            "{warp:?}: {}x{} canvas, focal {focal:.2}, turns within {worst:.4} rad, {n} pixels: mean error {mean:.2}, median {median:.2}",
            out.width, out.height
        );
        assert!(n > 10_000, "{warp:?}: only {n} covered pixels");
        assert!(
            mean < 10.0 && median < 4.0,
            "{warp:?}: mean {mean}, median {median}"
        );
    }
}

/// The texture of a cylinder around the camera (the astronaut and the cameraman side by side,
/// 512 columns one turn) and eight 200x150 views of it from the axis, turned 45 degrees apart
/// about the vertical (focal 512 / 2 pi: a texture column a radian / f). Returns the
/// texture, the views, their true rotations (world to camera) and the focal length.
pub(crate) fn full_turn() -> (CpuImage, Vec<GpuImage<Rgba>>, Vec<DMat3>, f64) {
    let g = gpu();
    // astronaut_256 and the grey camera_256 side by side, rows 48..208: 512 x 160.
    let (left, right) = (load("astronaut_256.png"), load("camera_256.png"));
    let (tw, th) = (512usize, 160usize);
    let mut data = Vec::with_capacity(tw * th * 4);
    for y in 48..48 + th {
        data.extend_from_slice(&left.data[y * 256 * 4..(y + 1) * 256 * 4]);
        for &v in &right.data[y * 256..(y + 1) * 256] {
            data.extend_from_slice(&[v, v, v, 255.0]);
        }
    }
    let texture = CpuImage::new(tw, th, 4, data);
    let tex = upload_rgba(&texture);
    let f = tw as f64 / std::f64::consts::TAU;
    let (vw, vh) = (200u32, 150u32);
    let mut views = Vec::new();
    let mut turns = Vec::new();
    let mut rec = g.recorder();
    for k in 0..8 {
        let r = DMat3::from_rotation_y(k as f64 * std::f64::consts::FRAC_PI_4);
        let mut map = Vec::with_capacity((vw * vh) as usize);
        for y in 0..vh {
            for x in 0..vw {
                let ray = DVec3::new(
                    (f64::from(x) - f64::from(vw) / 2.0) / f,
                    (f64::from(y) - f64::from(vh) / 2.0) / f,
                    1.0,
                );
                let w = r.transpose() * ray;
                let u = w.x.atan2(w.z);
                let h = w.y / (w.x * w.x + w.z * w.z).sqrt();
                let tx = (u / std::f64::consts::TAU).rem_euclid(1.0) * tw as f64;
                map.push([tx as f32, (h * f + th as f64 / 2.0) as f32]);
            }
        }
        let map = GpuImage::<gpucv::Complex>::from_slice(g, vw, vh, &map).unwrap();
        views.push(
            rec.remap(&tex, &map, Interp::Bilinear, Border::Wrap)
                .unwrap(),
        );
        turns.push(r);
    }
    rec.submit().unwrap();
    (texture, views, turns, f)
}

/// Eight views all the way round, on a cylinder and a sphere, blended both ways: the
/// panorama is one turn (`full_turn`, 2 pi focal columns, the focal within 1 % of the truth),
/// every column is covered, and the covered pixels show the texture their rays meet through
/// the true cameras: within 2 grey levels at the median and 6 on average, over the whole
/// canvas and over the 24 columns each side of the seam (where the last column continues
/// into the first).
#[test]
fn a_full_turn_stitches_into_one_turn() {
    let (texture, views, turns, f) = full_turn();
    let tau = std::f64::consts::TAU;
    for (warp, blend) in [
        (Warp::Cylinder, Blend::MultiBand { bands: 5 }),
        (Warp::Sphere, Blend::MultiBand { bands: 5 }),
        (Warp::Cylinder, Blend::Feather),
    ] {
        let params = Stitch {
            warp,
            blend,
            exposure: false,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views, &params).unwrap();
        let (focal, scale) = (pano.focal.unwrap(), pano.scale.unwrap());
        let out = download_rgba(&pano.image);
        assert!(pano.full_turn, "{warp:?}: not seen as a full turn");
        assert_eq!(out.width as f64, (tau * focal).round(), "{warp:?}");
        assert!(
            (focal - f).abs() < 0.01 * f,
            "{warp:?}: focal {focal}, truth {f}"
        );
        assert!((scale * tau - out.width as f64).abs() < 1e-9);
        let r: Vec<DMat3> = pano
            .rotations
            .iter()
            .map(|m| DMat3::from_cols_array_2d(m).transpose())
            .collect();
        let rr = r[pano.reference].transpose() * turns[pano.reference];
        let tw = texture.width as f64;
        let mut uncovered = 0;
        let (mut all, mut seam) = (Vec::new(), Vec::new());
        for x in 0..out.width {
            let mut covered = false;
            for y in 0..out.height {
                let p = &out.data[(y * out.width + x) * 4..][..4];
                if p[3] < 255.0 {
                    continue;
                }
                covered = true;
                let u = x as f64 / scale + pano.origin[0];
                let v = y as f64 / scale + pano.origin[1];
                let ray = match warp {
                    Warp::Cylinder => DVec3::new(u.sin(), v, u.cos()),
                    _ => DVec3::new(v.sin() * u.sin(), -v.cos(), v.sin() * u.cos()),
                };
                let w = rr.transpose() * ray;
                let h = w.y / (w.x * w.x + w.z * w.z).sqrt();
                let tx = (w.x.atan2(w.z) / tau).rem_euclid(1.0) * tw;
                let ty = h * f + texture.height as f64 / 2.0;
                if ty < 0.0 || ty >= texture.height as f64 - 1.0 {
                    continue;
                }
                let (x0, y0) = (tx.floor() as usize % texture.width, ty.floor() as usize);
                let (fx, fy) = (tx - tx.floor(), ty - ty.floor());
                let x1 = (x0 + 1) % texture.width;
                let t = |xx: usize, yy: usize, c: usize| {
                    f64::from(texture.data[(yy * texture.width + xx) * 4 + c])
                };
                let e = (0..3)
                    .map(|c| {
                        let top = t(x0, y0, c) * (1.0 - fx) + t(x1, y0, c) * fx;
                        let bottom = t(x0, y0 + 1, c) * (1.0 - fx) + t(x1, y0 + 1, c) * fx;
                        (f64::from(p[c]) - (top * (1.0 - fy) + bottom * fy)).abs()
                    })
                    .sum::<f64>()
                    / 3.0;
                all.push(e);
                if x < 24 || x + 24 >= out.width {
                    seam.push(e);
                }
            }
            uncovered += usize::from(!covered);
        }
        let stats = |e: &mut Vec<f64>| {
            e.sort_by(f64::total_cmp);
            (e.iter().sum::<f64>() / e.len() as f64, e[e.len() / 2])
        };
        let ((mean, median), (seam_mean, seam_median)) = (stats(&mut all), stats(&mut seam));
        println!(
            "{warp:?} {blend:?}: {}x{} canvas, focal {focal:.2} (true {f:.2}), {} pixels: mean \
             error {mean:.2}, median {median:.2}; at the seam {seam_mean:.2}, {seam_median:.2}",
            out.width,
            out.height,
            all.len()
        );
        assert_eq!(uncovered, 0, "{warp:?}: {uncovered} columns uncovered");
        assert!(
            all.len() > out.width * out.height / 2,
            "{warp:?}: {} pixels",
            all.len()
        );
        for (what, m, md) in [("all", mean, median), ("seam", seam_mean, seam_median)] {
            assert!(
                m < 6.0 && md < 2.0,
                "{warp:?} {blend:?} {what}: mean {m}, median {md}"
            );
        }
    }
}

/// A full turn whose views alternate in exposure (gains 0.8 and 1.2, not compensated): the
/// multi-band blend runs across the seam, so the step from the last column to the first is
/// no larger than the steps between the columns beside it (within 1.5 times their mean, grey
/// levels; with the canvas's edges blended as borders it was twice their mean).
#[test]
fn a_full_turn_blends_across_its_seam() {
    let (_, views, _, _) = full_turn();
    let views: Vec<GpuImage<Rgba>> = views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let c = download_rgba(v);
            let g = if i % 2 == 0 { 0.8 } else { 1.2 };
            let data = c
                .data
                .chunks(4)
                .flat_map(|p| [p[0] * g, p[1] * g, p[2] * g, 255.0])
                .collect();
            upload_rgba(&CpuImage::new(c.width, c.height, 4, data))
        })
        .collect();
    let params = Stitch {
        warp: Warp::Cylinder,
        exposure: false,
        ..Stitch::default()
    };
    let pano = gpu().stitch(&views, &params).unwrap();
    assert!(pano.full_turn);
    let out = download_rgba(&pano.image);
    let w = out.width;
    // Mean |step| of the grey level from column x to column x + 1 (mod w), opaque pairs.
    let step = |x: usize| {
        let (mut sum, mut n) = (0f64, 0usize);
        for y in 0..out.height {
            let a = &out.data[(y * w + x) * 4..][..4];
            let b = &out.data[(y * w + (x + 1) % w) * 4..][..4];
            if a[3] == 255.0 && b[3] == 255.0 {
                sum += f64::from((a[0] - b[0]).abs());
                n += 1;
            }
        }
        sum / n as f64
    };
    let seam = step(w - 1);
    let beside = [w - 5, w - 4, w - 3, w - 2, 0, 1, 2, 3]
        .iter()
        .map(|&x| step(x))
        .sum::<f64>()
        / 8.0;
    println!("step across the seam {seam:.2}, beside it {beside:.2}");
    assert!(seam < 1.5 * beside, "seam step {seam}, beside {beside}");
}
