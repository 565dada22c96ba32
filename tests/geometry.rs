//! Geometric transforms: warps against an exact CPU sampler and against OpenCV, the camera
//! model on a synthetic rig, and homographies from point pairs.

mod common;

use common::{gpu, load, opencv, upload_gray};
use gpucv::geometry::{
    apply_homography, find_homography, find_homography_ransac, Camera, Distortion, Interp, Ransac,
    View,
};
use gpucv::{Border, GpuImage};
use serde_json::Value;

fn manifest() -> Value {
    serde_json::from_str(&std::fs::read_to_string(common::data("opencv/manifest.json")).unwrap())
        .unwrap()
}

fn matrix<const R: usize>(v: &Value) -> [[f64; 3]; R] {
    std::array::from_fn(|i| std::array::from_fn(|j| v[i][j].as_f64().unwrap()))
}

/// A camera from a reference's K (rows) and distortion coefficients.
fn camera_of(k: &Value, dist: &Value) -> Camera {
    let k: [[f64; 3]; 3] = matrix(k);
    let d: Vec<f64> = dist
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let mut c = Camera::new(k[0][0], k[1][1], k[0][2], k[1][2]);
    c.dist = Distortion::from_slice(&d).unwrap();
    c
}

/// The source pixel (x, y) through a border mode, as OpenCV (None: the constant value).
fn tap(img: &[f32], w: usize, h: usize, x: i64, y: i64, border: Border) -> f64 {
    match (border.index(x, w as i64), border.index(y, h as i64)) {
        (Some(xi), Some(yi)) => f64::from(img[yi as usize * w + xi as usize]),
        _ => match border {
            Border::Constant(v) => f64::from(v),
            _ => unreachable!(),
        },
    }
}

/// An exact (f64) sample at (sx, sy).
fn sample(img: &[f32], w: usize, h: usize, sx: f64, sy: f64, interp: Interp, b: Border) -> f64 {
    match interp {
        Interp::Nearest => tap(
            img,
            w,
            h,
            (sx + 0.5).floor() as i64,
            (sy + 0.5).floor() as i64,
            b,
        ),
        Interp::Bilinear | Interp::Area => {
            let (x, y) = (sx.floor(), sy.floor());
            let (tx, ty) = (sx - x, sy - y);
            let (x, y) = (x as i64, y as i64);
            let t = |i, j| tap(img, w, h, x + i, y + j, b);
            (t(0, 0) * (1.0 - tx) + t(1, 0) * tx) * (1.0 - ty)
                + (t(0, 1) * (1.0 - tx) + t(1, 1) * tx) * ty
        }
        Interp::Bicubic => {
            let k = |t: f64| -> [f64; 4] {
                let a = -0.75;
                let w0 = ((a * (t + 1.0) - 5.0 * a) * (t + 1.0) + 8.0 * a) * (t + 1.0) - 4.0 * a;
                let w1 = ((a + 2.0) * t - (a + 3.0)) * t * t + 1.0;
                let w2 = ((a + 2.0) * (1.0 - t) - (a + 3.0)) * (1.0 - t) * (1.0 - t) + 1.0;
                [w0, w1, w2, 1.0 - w0 - w1 - w2]
            };
            let (x, y) = (sx.floor(), sy.floor());
            let (kx, ky) = (k(sx - x), k(sy - y));
            let mut acc = 0.0;
            for (j, wy) in ky.iter().enumerate() {
                for (i, wx) in kx.iter().enumerate() {
                    acc += wx
                        * wy
                        * tap(
                            img,
                            w,
                            h,
                            x as i64 + i as i64 - 1,
                            y as i64 + j as i64 - 1,
                            b,
                        );
                }
            }
            acc
        }
    }
}

fn border_of(name: &str) -> Border {
    match name {
        "constant" => Border::Constant(7.0),
        "replicate" => Border::Replicate,
        _ => Border::Reflect101,
    }
}

/// The largest change between neighbouring source pixels: a bilinear or bicubic sample moves
/// by at most about that much per pixel of position.
fn lipschitz(img: &[f32], w: usize) -> f64 {
    let mut m = 0.0f64;
    for (i, v) in img.iter().enumerate() {
        if (i + 1) % w != 0 {
            m = m.max(f64::from((img[i + 1] - v).abs()));
        }
        if i + w < img.len() {
            m = m.max(f64::from((img[i + w] - v).abs()));
        }
    }
    m
}

#[test]
fn warps_match_an_exact_sampler_and_opencv() {
    let g = gpu();
    let m = manifest();
    let geo = &m["geometry"];
    let cam = load("camera_128x96.png");
    let (w, h) = (cam.width, cam.height);
    let src = upload_gray(&cam);
    let aff: [[f64; 3]; 2] = matrix(&geo["affine"]);
    let hom: [[f64; 3]; 3] = matrix(&geo["homography"]);
    let inv_aff = gpucv::geometry::invert_affine(&aff).unwrap();
    let inv_hom = gpucv::geometry::invert_homography(&hom).unwrap();
    let lip = lipschitz(&cam.data, w);
    for entry in geo["warps"].as_array().unwrap() {
        let kind = entry["kind"].as_str().unwrap();
        let interp = Interp::parse(entry["interp"].as_str().unwrap()).unwrap();
        let border = border_of(entry["border"].as_str().unwrap());
        let name = entry["file"].as_str().unwrap().trim_end_matches(".pfm");
        let expected = opencv(name);
        let (ow, oh) = (expected.width, expected.height);
        let mut rec = g.recorder();
        // The source position of each output pixel, as the test computes it (f64).
        let position: Box<dyn Fn(f64, f64) -> (f64, f64)> = match kind {
            "affine" => Box::new(move |x, y| {
                let m = inv_aff;
                (
                    m[0][0] * x + m[0][1] * y + m[0][2],
                    m[1][0] * x + m[1][1] * y + m[1][2],
                )
            }),
            "perspective" => Box::new(move |x, y| {
                let p = apply_homography(&inv_hom, [x, y]);
                (p[0], p[1])
            }),
            "remap" => Box::new(|x: f64, y: f64| {
                (
                    f64::from((x as f32) + 3.0 * (y as f32 / 9.0).sin()),
                    f64::from((y as f32) + 2.0 * (x as f32 / 13.0).cos()),
                )
            }),
            _ => {
                let cam = camera_of(&geo["camera"]["K"], &geo["camera"]["dist"]);
                let (k, dist) = (cam.k, cam.dist);
                Box::new(move |x, y| {
                    let (nx, ny) = ((x - k[0][2]) / k[0][0], (y - k[1][2]) / k[1][1]);
                    let (u, v) = dist.apply(nx, ny);
                    (k[0][0] * u + k[0][2], k[1][1] * v + k[1][2])
                })
            }
        };
        let out: GpuImage<gpucv::Gray> = match kind {
            "affine" => rec.warp_affine(&src, &aff, (ow as u32, oh as u32), interp, border, false),
            "perspective" => {
                rec.warp_perspective(&src, &hom, (ow as u32, oh as u32), interp, border, false)
            }
            "remap" => {
                let map: Vec<[f32; 2]> = (0..oh)
                    .flat_map(|y| (0..ow).map(move |x| (x, y)))
                    .map(|(x, y)| {
                        let (fx, fy) = (x as f32, y as f32);
                        [fx + 3.0 * (fy / 9.0).sin(), fy + 2.0 * (fx / 13.0).cos()]
                    })
                    .collect();
                let map =
                    GpuImage::<gpucv::Complex>::from_slice(g, ow as u32, oh as u32, &map).unwrap();
                rec.remap(&src, &map, interp, border)
            }
            _ => {
                let camera = camera_of(&geo["camera"]["K"], &geo["camera"]["dist"]);
                rec.undistort(&src, &camera, interp)
            }
        }
        .unwrap();
        rec.submit().unwrap();
        let got = out.download(g).unwrap();
        let border = if kind == "undistort" {
            Border::Constant(0.0)
        } else {
            border
        };
        let (mut worst_exact, mut sum_cv, mut worst_cv) = (0.0f64, 0.0f64, 0.0f64);
        for y in 0..oh {
            for x in 0..ow {
                let (sx, sy) = position(x as f64, y as f64);
                let exact = sample(&cam.data, w, h, sx, sy, interp, border);
                let ours = f64::from(got[y * ow + x]);
                // Nearest at a position within f32 rounding of a half pixel may round either way.
                let tie = interp == Interp::Nearest
                    && ((sx + 0.5).fract().abs() < 1e-3 || (sy + 0.5).fract().abs() < 1e-3);
                if !tie {
                    worst_exact = worst_exact.max((ours - exact).abs());
                }
                let d = (ours - f64::from(expected.data[y * ow + x])).abs();
                sum_cv += d;
                worst_cv = worst_cv.max(d);
            }
        }
        let mean_cv = sum_cv / (ow * oh) as f64;
        println!("{name}: max |gpucv - exact| {worst_exact:.2e}; against OpenCV mean {mean_cv:.4}, max {worst_cv:.3}");
        // f32 positions (affine and homography rows rounded to f32) against f64 ones.
        assert!(
            worst_exact <= 0.05,
            "{name}: {worst_exact} from the exact sampler"
        );
        // OpenCV may round positions to 1/32 pixel (cv2.undistort's fixed-point maps do; its
        // float warps here agree within 0.004): at most 1/64 per axis, so a bilinear or
        // bicubic sample differs by at most 2 * lip / 64 (bicubic's lobes: 1.25 times that);
        // nearest differs only where the rounding crosses a half pixel.
        if interp != Interp::Nearest {
            assert!(
                worst_cv <= 1.25 * 2.0 * lip / 64.0 + 1e-3,
                "{name}: {worst_cv} from OpenCV"
            );
            assert!(mean_cv <= 0.25, "{name}: mean {mean_cv} from OpenCV");
        } else {
            let differ = (0..ow * oh).filter(|&i| got[i] != expected.data[i]).count();
            assert!(
                differ * 100 <= ow * oh,
                "{name}: {differ} nearest pixels differ"
            );
        }
    }
}

#[test]
fn undistorted_points_match_opencv() {
    let m = manifest();
    let geo = &m["geometry"];
    let camera = camera_of(&geo["camera"]["K"], &geo["camera"]["dist"]);
    let k = camera.k;
    let pts = geo["undistort_points"]["points"].as_array().unwrap();
    let want = geo["undistort_points"]["undistorted"].as_array().unwrap();
    for (p, q) in pts.iter().zip(want) {
        let p = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()];
        let u = camera.undistort_point(p);
        let (qx, qy) = (q[0].as_f64().unwrap(), q[1].as_f64().unwrap());
        assert!(
            (u[0] - qx).abs() < 1e-6 && (u[1] - qy).abs() < 1e-6,
            "{p:?}: {u:?} vs ({qx}, {qy})"
        );
        // And back through the lens.
        let (nx, ny) = camera.normalize(p);
        let (dx, dy) = camera.dist.apply(nx, ny);
        let back = [k[0][0] * dx + k[0][2], k[1][1] * dy + k[1][2]];
        assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9);
    }
}

#[test]
fn the_camera_model_projects_and_back_projects() {
    // A rig: camera turned 10 degrees about y and 5 about x, shifted; points in front of it.
    let (a, b) = (10f64.to_radians(), 5f64.to_radians());
    let ry = [
        [a.cos(), 0.0, a.sin()],
        [0.0, 1.0, 0.0],
        [-a.sin(), 0.0, a.cos()],
    ];
    let rx = [
        [1.0, 0.0, 0.0],
        [0.0, b.cos(), -b.sin()],
        [0.0, b.sin(), b.cos()],
    ];
    let r =
        gpucv::geometry::rows_of(&(gpucv::geometry::mat3_of(&rx) * gpucv::geometry::mat3_of(&ry)));
    let mut cam = Camera::new(800.0, 780.0, 320.0, 240.0);
    cam.r = r;
    cam.t = [0.1, -0.2, 0.5];
    let p = cam.projection_matrix();
    for i in 0..50 {
        let f = i as f64;
        let world = [
            (f * 0.37).sin() * 2.0,
            (f * 0.53).cos() * 1.5,
            6.0 + (f * 0.11).sin(),
        ];
        let px = cam.project(world).unwrap();
        // P X, divided: the same pixel without distortion.
        let h: Vec<f64> = (0..3)
            .map(|k| p[k][0] * world[0] + p[k][1] * world[1] + p[k][2] * world[2] + p[k][3])
            .collect();
        assert!((h[0] / h[2] - px[0]).abs() < 1e-9 && (h[1] / h[2] - px[1]).abs() < 1e-9);
        // Back-projection at the point's depth returns it.
        let depth = h[2];
        let back = cam.back_project(px, depth);
        for k in 0..3 {
            assert!((back[k] - world[k]).abs() < 1e-9, "{back:?} vs {world:?}");
        }
    }
    // With distortion, projection then back-projection still round-trips.
    cam.dist = Distortion {
        k1: -0.2,
        k2: 0.05,
        p1: 0.001,
        p2: -0.0005,
        k3: 0.0,
    };
    let world = [0.4, -0.3, 5.0];
    let px = cam.project(world).unwrap();
    let c = gpucv::geometry::mat3_of(&cam.r) * gpucv::glam::DVec3::from(world)
        + gpucv::glam::DVec3::from(cam.t);
    let back = cam.back_project(px, c.z);
    assert!(
        (0..3).all(|k| (back[k] - world[k]).abs() < 1e-9),
        "{back:?}"
    );
    assert!(cam.project([0.0, 0.0, -5.0]).is_none());
}

#[test]
fn homographies_from_point_pairs() {
    let h_true = [[1.1, 0.05, 12.0], [-0.04, 0.95, -7.0], [3e-4, -2e-4, 1.0]];
    let src: Vec<[f64; 2]> = (0..40)
        .map(|i| {
            let f = i as f64;
            [
                160.0 + 150.0 * (f * 1.37).sin(),
                120.0 + 110.0 * (f * 2.71).cos(),
            ]
        })
        .collect();
    let dst: Vec<[f64; 2]> = src.iter().map(|&p| apply_homography(&h_true, p)).collect();
    // Exact pairs: four, and forty (least squares).
    for n in [4, 40] {
        let h = find_homography(&src[..n], &dst[..n]).unwrap();
        let worst = src[..40]
            .iter()
            .zip(&dst)
            .map(|(&s, d)| {
                let q = apply_homography(&h, s);
                (q[0] - d[0]).hypot(q[1] - d[1])
            })
            .fold(0.0, f64::max);
        assert!(worst <= 0.01, "{n} pairs: reprojection error {worst}");
    }
    // Noisy pairs with a quarter of outliers: RANSAC finds the inliers.
    let mut noisy = dst.clone();
    for (i, p) in noisy.iter_mut().enumerate() {
        let f = i as f64;
        p[0] += 0.3 * (f * 1.7).sin();
        p[1] += 0.3 * (f * 2.3).cos();
        if i % 4 == 1 {
            p[0] += 40.0 + f;
            p[1] -= 25.0;
        }
    }
    let (h, mask) = find_homography_ransac(&src, &noisy, &Ransac::default()).unwrap();
    for (i, &m) in mask.iter().enumerate() {
        assert_eq!(m, i % 4 != 1, "pair {i}");
    }
    let worst = src
        .iter()
        .zip(&dst)
        .map(|(&s, d)| {
            let q = apply_homography(&h, s);
            (q[0] - d[0]).hypot(q[1] - d[1])
        })
        .fold(0.0, f64::max);
    assert!(worst <= 0.5, "RANSAC model off by {worst}");
    // Bad input: three pairs, collinear points, a singular matrix.
    assert!(find_homography(&src[..3], &dst[..3])
        .unwrap_err()
        .to_string()
        .contains("four"));
    let line: Vec<[f64; 2]> = (0..6).map(|i| [i as f64, 2.0 * i as f64 + 1.0]).collect();
    assert!(find_homography(&line, &dst[..6])
        .unwrap_err()
        .to_string()
        .contains("collinear"));
    assert!(gpucv::geometry::invert_homography(&[
        [1.0, 2.0, 3.0],
        [2.0, 4.0, 6.0],
        [0.0, 0.0, 1.0]
    ])
    .is_err());
    assert!(gpucv::geometry::invert_affine(&[[1.0, 2.0, 0.0], [2.0, 4.0, 0.0]]).is_err());
    let g = gpu();
    let img = upload_gray(&load("camera_128x96.png"));
    let mut rec = g.recorder();
    assert!(rec.resize(&img, 0, 10, Interp::Bilinear).is_err());
    let view = View {
        r: h_true,
        k: [[0.0; 3]; 3],
        size: (10, 10),
    };
    let cam = Camera::new(100.0, 100.0, 64.0, 48.0);
    assert!(rec
        .undistort_rectify(&img, &cam, &view, Interp::Bilinear, Border::Replicate)
        .is_err());
}

fn rig_from(v: &Value) -> gpucv::geometry::StereoRig {
    let cam = camera_of;
    let t: Vec<f64> = v["T"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    gpucv::geometry::StereoRig {
        left: cam(&v["K1"], &v["D1"]),
        right: cam(&v["K2"], &v["D2"]),
        r: matrix(&v["R"]),
        t: [t[0], t[1], t[2]],
        size: (
            v["size"][0].as_u64().unwrap() as u32,
            v["size"][1].as_u64().unwrap() as u32,
        ),
    }
}

#[test]
fn stereo_rectification_matches_opencv_and_aligns_rows() {
    let m = manifest();
    for v in m["geometry"]["rigs"].as_array().unwrap() {
        let rig = rig_from(v);
        let rect = gpucv::geometry::stereo_rectify(&rig).unwrap();
        let r1: [[f64; 3]; 3] = matrix(&v["R1"]);
        let r2: [[f64; 3]; 3] = matrix(&v["R2"]);
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (rect.r1[i][j] - r1[i][j]).abs() < 1e-9,
                    "R1 {:?} vs {r1:?}",
                    rect.r1
                );
                assert!(
                    (rect.r2[i][j] - r2[i][j]).abs() < 1e-9,
                    "R2 {:?} vs {r2:?}",
                    rect.r2
                );
            }
        }
        for (name, ours) in [("P1", rect.p1), ("P2", rect.p2)] {
            for i in 0..3 {
                for j in 0..4 {
                    let want = v[name][i][j].as_f64().unwrap();
                    // OpenCV stores the undistorted corners in float32: 1e-3 px on the
                    // principal point; the rest agree to f64 rounding.
                    assert!(
                        (ours[i][j] - want).abs() < 1e-3,
                        "{name}[{i}][{j}]: {} vs {want}",
                        ours[i][j]
                    );
                }
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                let want = v["Q"][i][j].as_f64().unwrap();
                assert!(
                    (rect.q[i][j] - want).abs() < 1e-3 * want.abs().max(1.0),
                    "Q[{i}][{j}]"
                );
            }
        }
        // Synthetic scene: points seen by both cameras land on the same rectified row.
        let mut worst = 0.0f64;
        let (w, h) = (f64::from(rig.size.0), f64::from(rig.size.1));
        for i in 0..200 {
            let f = i as f64;
            let z = 20.0 * w / 128.0 + 10.0 * (f * 0.7).sin().abs() * w / 128.0;
            let left_px = [
                w * (0.1 + 0.8 * (f * 0.37).sin().abs()),
                h * (0.1 + 0.8 * (f * 0.61).cos().abs()),
            ];
            let world = rig.left.back_project(left_px, z);
            let mut right = rig.right;
            right.r = rig.r;
            right.t = rig.t;
            let Some(right_px) = right.project(world) else {
                continue;
            };
            let a = rect.rectify_point(&rig.left, 0, left_px);
            let b = rect.rectify_point(&rig.right, 1, right_px);
            worst = worst.max((a[1] - b[1]).abs());
        }
        println!(
            "rig {}x{}: worst row misalignment {worst:.2e} px",
            rig.size.0, rig.size.1
        );
        assert!(worst <= 0.01, "rows differ by {worst} px");
        // The rectified left image, against initUndistortRectifyMap + remap (float maps).
        if let Some(file) = v.get("left_image").and_then(Value::as_str) {
            let g = gpu();
            let img = upload_gray(&load("camera_128x96.png"));
            let mut rec = g.recorder();
            let out = rec
                .undistort_rectify(
                    &img,
                    &rig.left,
                    &rect.view(0, rig.size),
                    Interp::Bilinear,
                    Border::Constant(0.0),
                )
                .unwrap();
            rec.submit().unwrap();
            let got = out.download(g).unwrap();
            let want = opencv(file.trim_end_matches(".pfm"));
            let worst = got
                .iter()
                .zip(&want.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            println!("rectified left image: max |gpucv - OpenCV| {worst}");
            assert!(worst <= 0.05, "rectified image differs by {worst}");
        }
    }
}
