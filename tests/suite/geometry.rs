//! Geometric transforms: warps against an exact CPU sampler and against OpenCV, the camera
//! model on a synthetic rig, and homographies from point pairs.

use crate::common::{gpu, load, opencv, upload_gray};
use gpucv::geometry::{
    apply_homography, find_homography, find_homography_ransac, Camera, Distortion, Interp, Ransac,
    View,
};
use gpucv::{Border, GpuImage};
use serde_json::Value;

fn manifest() -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(crate::common::data("opencv/manifest.json")).unwrap(),
    )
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

/// The unit roundoff of f32.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// Bounds on how fast the interpolant at (sx, sy) changes per pixel of position along x and
/// along y, from the taps around it (with the border): a position error (dx, dy) moves the
/// sample by at most gx dx + gy dy.
///
/// Bilinear: within a cell the slope along x is a blend of the two rows' tap differences,
/// so at most the largest adjacent difference; the window holds the neighbouring cells too,
/// for positions that cross a cell edge. Bicubic (Keys, a = -0.75): d/dt sum w_i(t) v_i =
/// sum w_i'(t) (v_i - c) for any c, since the weights sum to 1; max_t sum |w_i'| = 3, so a row
/// moves by at most 1.5 times its range, and the other axis' weights add at most
/// max_t sum |w_j| = 1.375: 2.0625 times the largest row (column) range of the taps, the window
/// again one tap wider on each side for a crossing.
fn slope_bound(
    img: &[f32],
    (w, h): (usize, usize),
    (sx, sy): (f64, f64),
    interp: Interp,
    b: Border,
) -> (f64, f64) {
    let (x0, y0) = (sx.floor() as i64, sy.floor() as i64);
    let (lo, hi) = match interp {
        Interp::Bicubic => (-2, 3),
        _ => (-1, 2),
    };
    let t = |i: i64, j: i64| tap(img, w, h, x0 + i, y0 + j, b);
    let (mut gx, mut gy) = (0.0f64, 0.0f64);
    match interp {
        Interp::Bicubic => {
            for k in lo..=hi {
                let (mut rmin, mut rmax, mut cmin, mut cmax) =
                    (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
                for i in lo..=hi {
                    rmin = rmin.min(t(i, k));
                    rmax = rmax.max(t(i, k));
                    cmin = cmin.min(t(k, i));
                    cmax = cmax.max(t(k, i));
                }
                gx = gx.max(rmax - rmin);
                gy = gy.max(cmax - cmin);
            }
            (2.0625 * gx, 2.0625 * gy)
        }
        _ => {
            for j in lo..=hi {
                for i in lo..hi {
                    gx = gx.max((t(i + 1, j) - t(i, j)).abs());
                    gy = gy.max((t(j, i + 1) - t(j, i)).abs());
                }
            }
            (gx, gy)
        }
    }
}

/// Rounding error of the f32 interpolation itself (weights, products, sums; the positions'
/// error is separate), on one side, for taps up to 255: bilinear rounds each of its three
/// blends (two products and a sum, the weight 1 - t once more) at most 4 u relative of a
/// value at most 255: 12 u 255; bicubic rounds each Keys weight (a cubic in Horner form, 6
/// operations: 6 u of |w| <= 1.375), 16 products and 15 sums of partial sums bounded by
/// 1.375^2 255: (6 + 6 + 32) u 1.375^2 255.
fn arithmetic_bound(interp: Interp) -> f64 {
    match interp {
        Interp::Bicubic => 44.0 * U * 1.375 * 1.375 * 255.0,
        _ => 12.0 * U * 255.0,
    }
}

/// Every warp against an f64 sampler and against OpenCV, pixel by pixel, within a bound
/// derived for that pixel. On float32 input OpenCV 5.1 warps in float (no INTER_BITS = 5
/// rounding of the position: rounded to 1/32 pixel these references would differ from the
/// f64 sampler by up to 3.5 grey levels, they differ by less than 0.004), so both sides are
/// the same interpolant taken at the f64 position rounded through a few f32 operations: the
/// difference is at most the slope of the interpolant there times the two position errors,
/// plus each side's rounding of the interpolation. That bound is below the CLI test's 0.01 on
/// nearly every pixel (mean 4e-4 bilinear); only next to the strongest edges, where slopes
/// near 255 per pixel meet positions far from the origin, does the worst case (every rounding
/// adding up) reach 0.015 bilinear and 0.039 bicubic, so a flat 0.01 would not be derived.
/// cv2.undistort alone goes through fixed-point maps (1/32 pixel).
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
        // Bounds on the f32 position error of each side per axis, in pixels (see below).
        let cam_k = camera_of(&geo["camera"]["K"], &geo["camera"]["dist"]).k;
        let position_error = |x: f64, y: f64, (sx, sy): (f64, f64)| -> ((f64, f64), (f64, f64)) {
            let dot = |r: &[f64; 3]| r[0].abs() * x + r[1].abs() * y + r[2].abs();
            match kind {
                // A row of the matrix rounded to f32 (u per entry) and a dot product of three
                // terms (gamma_3 = 3 u of the sum of |terms|, with or without fused adds): 4 u
                // of sum |m_j d_j|. OpenCV's float warp (warpAffine's 32F kernels: M in f32,
                // M[1] y + M[2] per row, then fma(M[0], x, that)) rounds as often.
                "affine" => {
                    let e = (4.0 * U * dot(&inv_aff[0]), 4.0 * U * dot(&inv_aff[1]));
                    (e, e)
                }
                // X and W as above, then X / W: (eX + |s| eW) / |W|, and the division (OpenCV:
                // a reciprocal and a product) 2 u |s|.
                "perspective" => {
                    let w = (inv_hom[2][0] * x + inv_hom[2][1] * y + inv_hom[2][2]).abs();
                    let ew = 4.0 * U * dot(&inv_hom[2]);
                    let e = (
                        (4.0 * U * dot(&inv_hom[0]) + sx.abs() * ew) / w + 2.0 * U * sx.abs(),
                        (4.0 * U * dot(&inv_hom[1]) + sy.abs() * ew) / w + 2.0 * U * sy.abs(),
                    );
                    (e, e)
                }
                // gpucv reads the test's f32 map, the position the exact sampler takes; numpy
                // made OpenCV's map in float32 by the same five operations (the division, sin
                // within an ulp, the product, the sum), each within u of its value, and so did
                // this test: two maps within 2 u (|s| + 3 (|y| / 9 + 2) + 3) of each other.
                "remap" => (
                    (0.0, 0.0),
                    (
                        2.0 * U * (sx.abs() + 3.0 * (y / 9.0 + 2.0) + 3.0),
                        2.0 * U * (sy.abs() + 2.0 * (x / 13.0 + 2.0) + 2.0),
                    ),
                ),
                // The camera mapping: a matrix row (4 u), a division (u), the distortion
                // polynomial (about 20 operations on normalised values below 1) and fx u + cx:
                // within 32 u of fx + |sx - cx| + cx. OpenCV: fixed-point maps (below).
                _ => {
                    let e = (
                        32.0 * U * (cam_k[0][0] + (sx - cam_k[0][2]).abs() + cam_k[0][2]),
                        32.0 * U * (cam_k[1][1] + (sy - cam_k[1][2]).abs() + cam_k[1][2]),
                    );
                    (e, (1.0 / 64.0, 1.0 / 64.0))
                }
            }
        };
        let (mut worst_exact, mut sum_cv, mut worst_cv) = (0.0f64, 0.0f64, 0.0f64);
        let (mut worst_ratio_exact, mut worst_ratio_cv) = (0.0f64, 0.0f64);
        for y in 0..oh {
            for x in 0..ow {
                let (sx, sy) = position(x as f64, y as f64);
                let exact = sample(&cam.data, w, h, sx, sy, interp, border);
                let ours = f64::from(got[y * ow + x]);
                let theirs = f64::from(expected.data[y * ow + x]);
                let d = (ours - theirs).abs();
                sum_cv += d;
                worst_cv = worst_cv.max(d);
                let ((gex, gey), (cex, cey)) = position_error(x as f64, y as f64, (sx, sy));
                if interp == Interp::Nearest {
                    // Nearest rounds the position: a side may pick another pixel than the
                    // exact one only where its position error reaches a half pixel's edge.
                    let near_edge = |s: f64, e: f64| ((s + 0.5) - (s + 0.5).round()).abs() <= e;
                    if !(near_edge(sx, gex) || near_edge(sy, gey)) {
                        assert_eq!(ours, exact, "{name} at ({x}, {y})");
                    }
                    if d > 0.0 {
                        assert!(
                            near_edge(sx, gex + cex) || near_edge(sy, gey + cey),
                            "{name} at ({x}, {y}): {ours} vs OpenCV {theirs}, source ({sx}, {sy}) not at a half pixel"
                        );
                    }
                    continue;
                }
                // Each side is the exact interpolant at its own rounded position, rounded
                // again by its arithmetic: |side - exact| <= gx ex + gy ey + arithmetic, and
                // gpucv against OpenCV by the sum of both sides' bounds. The f32 output of
                // each rounds once more (u of 255).
                let (gx, gy) = slope_bound(&cam.data, (w, h), (sx, sy), interp, border);
                let arith = arithmetic_bound(interp) + U * 255.0;
                let bound_exact = gx * gex + gy * gey + arith;
                let e = (ours - exact).abs();
                worst_exact = worst_exact.max(e);
                worst_ratio_exact = worst_ratio_exact.max(e / bound_exact);
                assert!(
                    e <= bound_exact,
                    "{name} at ({x}, {y}): {e} from the exact sampler > {bound_exact}"
                );
                // cv2.undistort's maps are fixed point (INTER_BITS = 5): positions rounded to
                // 1/32 pixel, at most 1/64 per axis off (its cex, cey); over that distance the
                // interpolant may cross into the next cell, whose slope the window holds.
                let bound_cv = gx * (gex + cex) + gy * (gey + cey) + 2.0 * arith;
                worst_ratio_cv = worst_ratio_cv.max(d / bound_cv);
                assert!(
                    d <= bound_cv,
                    "{name} at ({x}, {y}): {d} from OpenCV > {bound_cv} (source ({sx}, {sy}))"
                );
            }
        }
        let mean_cv = sum_cv / (ow * oh) as f64;
        println!(
            "{name}: max |gpucv - exact| {worst_exact:.2e} ({:.0} % of its bound); against OpenCV mean {mean_cv:.4}, max {worst_cv:.3} ({:.0} % of its bound)",
            100.0 * worst_ratio_exact,
            100.0 * worst_ratio_cv
        );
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

/// The bilinear resize modes (INTER_LINEAR, and INTER_AREA growing) have two shapes where the
/// image grows down or shrinks by less than half: the CPU adapters' stream of 4 x 16 outputs an invocation (the shape the
/// OpenCV references above check on lavapipe) and one output an invocation on GPUs. Their sums are the same in the
/// same order, so they must agree exactly, grey and colour, growing, shrinking and mixed, at
/// widths and heights that leave partial blocks.
#[test]
fn resize_shapes_agree_exactly() {
    let narrow = gpu();
    let wide = gpucv::Gpu::with_options(gpucv::GpuOptions {
        shape: Some(gpucv::KernelShape::Workgroup),
        ..Default::default()
    })
    .unwrap();
    let cam = load("camera_128x96.png");
    let rgba: Vec<[f32; 4]> = cam
        .data
        .iter()
        .enumerate()
        .map(|(i, &v)| [v, 255.0 - v, (i % 7) as f32, 1.0])
        .collect();
    let sizes = [
        (256, 192),
        (203, 77),
        (61, 150),
        (37, 23),
        (1, 1),
        (128, 96),
        // Shrinking by less than half both ways (ORB's 1 / 1.2 levels): streamed on CPUs.
        (107, 80),
    ];
    for interp in [Interp::Bilinear, Interp::Area] {
        for (w, h) in sizes {
            let on = |g: &gpucv::Gpu| {
                let grey = GpuImage::<gpucv::Gray>::from_slice(g, 128, 96, &cam.data).unwrap();
                let colour = GpuImage::<gpucv::Rgba>::from_slice(g, 128, 96, &rgba).unwrap();
                let mut rec = g.recorder();
                let a = rec.resize(&grey, w, h, interp).unwrap();
                let b = rec.resize(&colour, w, h, interp).unwrap();
                rec.submit().unwrap();
                (a.download(g).unwrap(), b.download(g).unwrap())
            };
            let (ga, gb) = on(narrow);
            let (wa, wb) = on(&wide);
            assert_eq!(ga, wa, "{interp:?} grey {w}x{h}");
            assert_eq!(gb, wb, "{interp:?} colour {w}x{h}");
        }
    }
}

/// RANSAC on the GPU against its CPU twin and the truth: 2,000 pairs of a 1600x1200 view under
/// a perspective homography, with noise of up to 0.5 px and 40 % outliers (moved 10 to 200 px).
/// Both draw the same samples, and the GPU scores them in f32: the kept model's inliers are
/// the CPU's but for pairs at the threshold, and both models put the image's corners within
/// 0.5 px of the truth.
#[test]
fn ransac_on_the_gpu_finds_the_cpu_twins_inliers() {
    let g = crate::common::gpu();
    let h_true = [[0.92, 0.08, 35.0], [-0.05, 1.04, -20.0], [6e-5, -4e-5, 1.0]];
    let mut s = 12345u64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = 2000;
    let src: Vec<[f64; 2]> = (0..n).map(|_| [1600.0 * rnd(), 1200.0 * rnd()]).collect();
    let mut outlier = vec![false; n];
    let dst: Vec<[f64; 2]> = src
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let q = apply_homography(&h_true, p);
            let mut d = [q[0] + (rnd() - 0.5), q[1] + (rnd() - 0.5)];
            if i % 5 < 2 {
                outlier[i] = true;
                let (r, a) = (10.0 + 190.0 * rnd(), std::f64::consts::TAU * rnd());
                d = [d[0] + r * a.cos(), d[1] + r * a.sin()];
            }
            d
        })
        .collect();
    let params = Ransac::default();
    let (hc, mc) = find_homography_ransac(&src, &dst, &params).unwrap();
    let (hg, mg) = g.find_homography_ransac(&src, &dst, &params).unwrap();
    let corners = [[0.0, 0.0], [1600.0, 0.0], [0.0, 1200.0], [1600.0, 1200.0]];
    for (h, what) in [(&hc, "CPU"), (&hg, "GPU")] {
        let worst = corners
            .iter()
            .map(|&c| {
                let (a, b) = (apply_homography(h, c), apply_homography(&h_true, c));
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .fold(0.0, f64::max);
        println!("{what}: corners within {worst:.4} px");
        assert!(worst <= 0.5, "{what}: corners off by {worst} px");
    }
    let differ = mc.iter().zip(&mg).filter(|(a, b)| a != b).count();
    assert!(differ <= n / 200, "{differ} pairs differ between the twins");
    // Every true inlier is within the threshold; outliers moved less than 3 px are rare.
    let missed = (0..n).filter(|&i| !outlier[i] && !mg[i]).count();
    let taken = (0..n).filter(|&i| outlier[i] && mg[i]).count();
    println!("twins differ on {differ} pairs; missed {missed} inliers, took {taken} outliers");
    assert!(
        missed == 0 && taken <= 10,
        "missed {missed}, outliers taken {taken}"
    );
    // Three outliers in four: the stop comes after 1,354 samples (w = 1/4), in the fifth batch
    // (64, 128, 256, 512, 1,024 samples); the twins still agree.
    let few: Vec<[f64; 2]> = (0..400)
        .map(|i| {
            let q = apply_homography(&h_true, src[i]);
            if i % 4 == 0 {
                q
            } else {
                [q[0] + 30.0 + (i % 37) as f64, q[1] - 20.0 - (i % 23) as f64]
            }
        })
        .collect();
    let (hc, mc) = find_homography_ransac(&src[..400], &few, &params).unwrap();
    let (hg, mg) = g
        .find_homography_ransac(&src[..400], &few, &params)
        .unwrap();
    assert_eq!(mc, mg, "75 % outliers: the masks differ");
    for (i, m) in mg.iter().enumerate() {
        assert_eq!(*m, i % 4 == 0, "pair {i}");
    }
    let off = corners
        .iter()
        .map(|&c| {
            let (a, b) = (apply_homography(&hc, c), apply_homography(&hg, c));
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .fold(0.0, f64::max);
    assert!(off <= 0.01, "75 % outliers: the models differ by {off} px");
    // The same errors as the twin.
    let e = g
        .find_homography_ransac(&src[..3], &dst[..3], &params)
        .unwrap_err();
    assert!(e.to_string().contains("four"), "{e}");
}

/// LO-RANSAC (`Ransac::local_optimization`, Python's USAC_DEFAULT) against plain RANSAC on
/// noisy pairs: 500 pairs of a 640x480 view, Gaussian noise of 2 px (so a third of the true
/// pairs fall outside the 3 px threshold), 20 % outliers anywhere in the view, eight draws.
/// Plain RANSAC keeps the 4-pair sample with the most inliers, and that count is a noisy
/// measure here; LO's least-squares models put the view's corners nearer the truth (here
/// 0.65 against 0.97 px mean; the test asks for 15 % better), on the GPU path as in the twin,
/// the same from the same seed. MAGSAC++ (`Ransac::magsac`, USAC_MAGSAC) more so (0.42 px;
/// the test asks for 45 % below plain and 20 % below LO), its mask the pairs within
/// the threshold, the GPU path (losses summed on the GPU) giving the twin's models (half of
/// them asked, all seen). `benches/ransac_accuracy.py` sets them beside OpenCV's.
#[test]
fn lo_ransac_and_magsac_beat_plain_ransac_on_noisy_pairs() {
    let g = crate::common::gpu();
    let h_true = [[0.9, 0.1, 30.0], [-0.08, 1.05, 12.0], [3e-4, -2e-4, 1.0]];
    let corners = [[0.0, 0.0], [640.0, 0.0], [640.0, 480.0], [0.0, 480.0]];
    let corner_error = |h: &[[f64; 3]; 3]| {
        corners
            .iter()
            .map(|&c| {
                let (a, b) = (apply_homography(h, c), apply_homography(&h_true, c));
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .sum::<f64>()
            / 4.0
    };
    let plain = Ransac::default();
    let lo = Ransac {
        local_optimization: true,
        ..Ransac::default()
    };
    let magsac = Ransac {
        magsac: true,
        ..Ransac::default()
    };
    let (mut e_plain, mut e_lo, mut e_gpu, mut e_mag) = (0.0, 0.0, 0.0, 0.0);
    let (mut e_mag_gpu, mut same_mag) = (0.0, 0);
    for draw in 0..8u64 {
        let mut s = 777 + draw;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let n = 500;
        let src: Vec<[f64; 2]> = (0..n).map(|_| [640.0 * rnd(), 480.0 * rnd()]).collect();
        let dst: Vec<[f64; 2]> = src
            .iter()
            .map(|&p| {
                if rnd() < 0.2 {
                    return [640.0 * rnd(), 480.0 * rnd()];
                }
                let q = apply_homography(&h_true, p);
                // Box-Muller: two normal deviates of 2 px.
                let (r, a) = (
                    (-2.0 * rnd().ln()).sqrt() * 2.0,
                    std::f64::consts::TAU * rnd(),
                );
                [q[0] + r * a.cos(), q[1] + r * a.sin()]
            })
            .collect();
        let (hp, _) = find_homography_ransac(&src, &dst, &plain).unwrap();
        let (hl, ml) = find_homography_ransac(&src, &dst, &lo).unwrap();
        let (hg, _) = g.find_homography_ransac(&src, &dst, &lo).unwrap();
        assert_eq!(
            find_homography_ransac(&src, &dst, &lo).unwrap(),
            (hl, ml),
            "draw {draw}: LO is not reproducible"
        );
        let (hm, mm) = find_homography_ransac(&src, &dst, &magsac).unwrap();
        // The GPU path sums the losses in f32: the same model, up to that.
        let (gh, _) = g.find_homography_ransac(&src, &dst, &magsac).unwrap();
        same_mag += usize::from(gh == hm);
        e_mag_gpu += corner_error(&gh) / 8.0;
        let t2 = magsac.threshold * magsac.threshold;
        for (i, &m) in mm.iter().enumerate() {
            let q = apply_homography(&hm, src[i]);
            let e2 = (q[0] - dst[i][0]).powi(2) + (q[1] - dst[i][1]).powi(2);
            assert_eq!(m, e2 <= t2, "draw {draw}: MAGSAC++'s mask at pair {i}");
        }
        e_plain += corner_error(&hp) / 8.0;
        e_lo += corner_error(&hl) / 8.0;
        e_gpu += corner_error(&hg) / 8.0;
        e_mag += corner_error(&hm) / 8.0;
    }
    println!("mean corner error: plain {e_plain:.3} px, LO {e_lo:.3} px, LO on the GPU path {e_gpu:.3} px, MAGSAC++ {e_mag:.3} px, on the GPU path {e_mag_gpu:.3} px ({same_mag} of 8 models the twin's)");
    assert!(
        e_lo <= 0.85 * e_plain,
        "LO {e_lo} px against plain {e_plain}"
    );
    assert!(
        e_gpu <= 0.85 * e_plain,
        "GPU LO {e_gpu} px against plain {e_plain}"
    );
    assert!(
        e_mag <= 0.55 * e_plain && e_mag <= 0.8 * e_lo,
        "MAGSAC++ {e_mag} px against plain {e_plain}, LO {e_lo}"
    );
    assert!(
        e_mag_gpu <= 1.05 * e_mag && same_mag >= 4,
        "MAGSAC++ on the GPU path {e_mag_gpu} px against {e_mag}, {same_mag} the same"
    );
}
