//! Gradient magnitude and orientation, derivative of Gaussian and Laplacian of Gaussian on the
//! GPU, against f64 references and exact identities (cv2.Sobel / Scharr / Laplacian are
//! checked in tests/suite/opencv_refs.rs), on inputs that vary along both axes.

use crate::common::{download_gray, gpu, opencv, upload_gray};
use gpucv::cpu::CpuImage;
use gpucv::derivative::{Norm, SCHARR};
use gpucv::{Border, Error};

#[test]
fn magnitude_and_orientation_of_opencvs_sobel() {
    // OpenCV's own Sobel derivatives of the cameraman as input; f64 hypot and atan2 as reference.
    let g = gpu();
    let (gx, gy) = (opencv("camera_sobel_10_k3"), opencv("camera_sobel_01_k3"));
    let (dx, dy) = (upload_gray(&gx), upload_gray(&gy));
    let mut rec = g.recorder();
    let l2 = rec.gradient_magnitude(&dx, &dy, Norm::L2).unwrap();
    let l1 = rec.gradient_magnitude(&dx, &dy, Norm::L1).unwrap();
    let rad = rec.gradient_orientation(&dx, &dy, false).unwrap();
    let deg = rec.gradient_orientation(&dx, &dy, true).unwrap();
    rec.submit().unwrap();
    let (l2, l1, rad, deg) = (
        download_gray(&l2),
        download_gray(&l1),
        download_gray(&rad),
        download_gray(&deg),
    );
    let tau = std::f64::consts::TAU;
    for i in 0..gx.data.len() {
        let (x, y) = (f64::from(gx.data[i]), f64::from(gy.data[i]));
        let m = x.hypot(y);
        assert!(
            (f64::from(l2.data[i]) - m).abs() <= 1e-6 * m.max(1.0),
            "L2 at {i}"
        );
        assert!((f64::from(l1.data[i]) - (x.abs() + y.abs())).abs() <= 1e-6 * m.max(1.0));
        let a = f64::from(rad.data[i]);
        assert!((0.0..tau).contains(&a), "angle {a} out of [0, 2 pi)");
        if m > 0.0 {
            let want = y.atan2(x).rem_euclid(tau);
            let d = (a - want).rem_euclid(tau);
            assert!(d.min(tau - d) <= 1e-5, "angle at {i}: {a} vs {want}");
            let dd = (f64::from(deg.data[i]) - want.to_degrees()).rem_euclid(360.0);
            assert!(dd.min(360.0 - dd) <= 1e-3, "degrees at {i}");
        }
    }
}

fn ramp(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> CpuImage {
    let data = (0..w * h)
        .map(|i| f((i % w) as f64, (i / w) as f64) as f32)
        .collect();
    CpuImage::new(w, h, 1, data)
}

#[test]
fn derivative_of_gaussian_differentiates_polynomials() {
    // d/dx of 3x + 2y is 3 and d/dy is 2; d2/dx2 of x^2 / 2 is 1: exactly, away from borders.
    let g = gpu();
    let (w, h) = (64usize, 48usize);
    let lin = upload_gray(&ramp(w, h, |x, y| 3.0 * x + 2.0 * y));
    let quad = upload_gray(&ramp(w, h, |x, _| 0.5 * (x - 32.0) * (x - 32.0)));
    let mut rec = g.recorder();
    let dx = rec
        .gaussian_derivative(&lin, 1.5, 1, 0, Border::Reflect101)
        .unwrap();
    let dy = rec
        .gaussian_derivative(&lin, 1.5, 0, 1, Border::Reflect101)
        .unwrap();
    let dxx = rec
        .gaussian_derivative(&quad, 1.5, 2, 0, Border::Reflect101)
        .unwrap();
    let log = rec
        .laplacian_of_gaussian(&quad, 1.5, Border::Reflect101)
        .unwrap();
    rec.submit().unwrap();
    let (dx, dy, dxx, log) = (
        download_gray(&dx),
        download_gray(&dy),
        download_gray(&dxx),
        download_gray(&log),
    );
    let r = 7; // the 13-tap kernel's radius, plus the Laplacian's 1
    for y in r..h - r {
        for x in r..w - r {
            let i = y * w + x;
            assert!(
                (dx.data[i] - 3.0).abs() <= 1e-4,
                "dx at ({x}, {y}): {}",
                dx.data[i]
            );
            assert!(
                (dy.data[i] - 2.0).abs() <= 1e-4,
                "dy at ({x}, {y}): {}",
                dy.data[i]
            );
            assert!(
                (dxx.data[i] - 1.0).abs() <= 1e-3,
                "dxx at ({x}, {y}): {}",
                dxx.data[i]
            );
            // The Gaussian keeps a quadratic's curvature: the Laplacian of x^2 / 2 is 1.
            assert!(
                (log.data[i] - 1.0).abs() <= 1e-3,
                "LoG at ({x}, {y}): {}",
                log.data[i]
            );
        }
    }
}

#[test]
fn bad_derivative_parameters_are_typed_errors() {
    let g = gpu();
    let img = upload_gray(&ramp(16, 8, |x, _| x));
    let other = upload_gray(&ramp(8, 16, |x, _| x));
    let mut rec = g.recorder();
    let b = Border::Reflect101;
    for (dx, dy, k, needle) in [
        (0, 0, 3, "dx and dy"),
        (3, 0, 3, "up to order 2"),
        (1, 0, 4, "1, 3, 5 or 7"),
        (1, 1, SCHARR, "dx + dy == 1"),
    ] {
        let e = rec.sobel(&img, dx, dy, k, 1.0, b).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
    }
    assert!(rec.laplacian(&img, 2, 1.0, b).is_err());
    let e = rec.gaussian_derivative(&img, 0.0, 1, 0, b).unwrap_err();
    assert!(
        matches!(e, Error::InvalidParameter { name: "sigma", .. }),
        "{e}"
    );
    let e = rec.gradient_magnitude(&img, &other, Norm::L2).unwrap_err();
    assert!(matches!(e, Error::SizeMismatch(_)), "{e}");
}

/// The unit roundoff of f32.
const U: f64 = f32::EPSILON as f64 / 2.0;

fn manifest() -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(crate::common::data("opencv/manifest.json")).unwrap(),
    )
    .unwrap()
}

/// cv2.getGaussianKernel(13, 1.5) (float64, from the manifest): the smoothing taps of every
/// derivative of sigma 1.5 (side round(8 sigma + 1) | 1 = 13).
fn gauss13(m: &serde_json::Value) -> Vec<f64> {
    let e = m["gaussian_taps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["ksize"] == 13 && e["sigma"] == 1.5)
        .unwrap();
    e["taps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The documented first-order taps: x G(x) of the sampled Gaussian, scaled so that a ramp of
/// slope 1 gives 1 (sum x k = 1).
fn first_order(g: &[f64]) -> Vec<f64> {
    let r = (g.len() as f64 - 1.0) / 2.0;
    let m2: f64 = g
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - r).powi(2) * v)
        .sum();
    g.iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - r) * v / m2)
        .collect()
}

/// Bounds on the magnitudes of the second-order taps of sigma 1.5, for error bounds only:
/// (x^2 - sigma^2) G, less its mean (below 1e-4 of the largest value), scaled so that x^2 / 2
/// gives 1 (the scale s moves by less than 1 % with the mean).
fn second_order_magnitude(g: &[f64]) -> Vec<f64> {
    let r = (g.len() as f64 - 1.0) / 2.0;
    let raw: Vec<f64> = g
        .iter()
        .enumerate()
        .map(|(i, v)| ((i as f64 - r).powi(2) - 2.25) * v)
        .collect();
    let s: f64 = raw
        .iter()
        .enumerate()
        .map(|(i, v)| 0.5 * (i as f64 - r).powi(2) * v)
        .sum();
    let top = raw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    raw.iter()
        .map(|v| 1.01 * (v.abs() + 1e-4 * top) / s.abs())
        .collect()
}

/// The f64 correlation of `img` with the separable kernel (kx along x, ky along y) through
/// reflect-101, and a bound on the f32 error of a rows-then-columns (or columns-then-rows)
/// pass: each n-tap pass errs by (n + 1) u of sum |k v| (n roundings of products and sums, one
/// of its f32 taps), and the second pass carries the first's error with gain sum |k|: in all
/// 2 (n + 1) u sum_j |ky_j| sum_i |kx_i| |x_ij| (times 1.001 for second-order terms).
fn separable_f64(img: &CpuImage, kx: &[f64], ky: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (w, h) = (img.width as i64, img.height as i64);
    let (rx, ry) = (kx.len() as i64 / 2, ky.len() as i64 / 2);
    let n = kx.len().max(ky.len()) as f64;
    let b = Border::Reflect101;
    let mut out = Vec::new();
    let mut bound = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (mut s, mut m) = (0.0, 0.0);
            for (j, wy) in ky.iter().enumerate() {
                for (i, wx) in kx.iter().enumerate() {
                    let v = f64::from(img.at(x + i as i64 - rx, y + j as i64 - ry, 0, b));
                    s += wx * wy * v;
                    m += (wx * wy * v).abs();
                }
            }
            out.push(s);
            bound.push(2.0 * (n + 1.0) * U * m * 1.001);
        }
    }
    (out, bound)
}

/// The 64x48 top-left crop of the cameraman (the LoG reference's input).
fn crop64() -> CpuImage {
    let full = crate::common::load("camera_128x96.png");
    let data = (0..48)
        .flat_map(|y| full.data[y * 128..y * 128 + 64].to_vec())
        .collect();
    CpuImage::new(64, 48, 1, data)
}

fn transpose(img: &CpuImage) -> CpuImage {
    let (w, h) = (img.width, img.height);
    let data = (0..w * h).map(|i| img.data[(i % h) * w + i / h]).collect();
    CpuImage::new(h, w, 1, data)
}

fn check(name: &str, got: &[f32], want: &[f64], bound: &[f64]) {
    for i in 0..got.len() {
        let d = (f64::from(got[i]) - want[i]).abs();
        assert!(
            d <= bound[i],
            "{name}: pixel {i}: {} vs {} (|diff| {d} > {})",
            got[i],
            want[i],
            bound[i]
        );
    }
}

#[test]
fn second_derivatives_and_log_differentiate_polynomials_in_both_axes() {
    // f = (x - 20)^2 / 2 + 3 (y - 16)^2 / 2 + (x - 20)(y - 16): d2f/dy2 = 3, d2f/dxdy = 1,
    // d2f/dx2 = 1, and the Laplacian of its Gaussian blur (a quadratic plus a constant) is
    // 1 + 3 = 4, the y term three times the x term. Exact with exact taps (their moments:
    // sum k = 1 or 0, sum x k = 0 or 1, sum x^2 k / 2 = 1 for second order), away from the
    // border; the f32 taps and sums err by the separable bound at that pixel.
    let g = gpu();
    let (w, h) = (40usize, 32usize);
    let f = |x: f64, y: f64| {
        let (a, b) = (x - 20.0, y - 16.0);
        0.5 * a * a + 1.5 * b * b + a * b
    };
    let img = ramp(w, h, f);
    let gi = upload_gray(&img);
    let mut rec = g.recorder();
    let b = Border::Reflect101;
    let dyy = rec.gaussian_derivative(&gi, 1.5, 0, 2, b).unwrap();
    let dxdy = rec.gaussian_derivative(&gi, 1.5, 1, 1, b).unwrap();
    let dxx = rec.gaussian_derivative(&gi, 1.5, 2, 0, b).unwrap();
    let log = rec.laplacian_of_gaussian(&gi, 1.5, b).unwrap();
    rec.submit().unwrap();
    let m = manifest();
    let g13 = gauss13(&m);
    let d1 = first_order(&g13);
    let d2 = second_order_magnitude(&g13);
    let (_, b_yy) = separable_f64(&img, &g13, &d2);
    let (_, b_xy) = separable_f64(&img, &d1, &d1);
    let (_, b_xx) = separable_f64(&img, &d2, &g13);
    // LoG: the blur's bound at the five Laplacian taps (gain sum |k| = 8 on the centre's
    // -4 and the four 1s), plus the Laplacian's own 9-term sum, 9 u sum |k b| <= 9 u 8 max b.
    let (blur, b_blur) = separable_f64(&img, &g13, &g13);
    let (dyy, dxdy, dxx, log) = (
        download_gray(&dyy),
        download_gray(&dxdy),
        download_gray(&dxx),
        download_gray(&log),
    );
    let r = 7;
    for y in r..h - r {
        for x in r..w - r {
            let i = y * w + x;
            for (name, got, want, bound) in [
                ("dyy", dyy.data[i], 3.0, b_yy[i]),
                ("dxdy", dxdy.data[i], 1.0, b_xy[i]),
                ("dxx", dxx.data[i], 1.0, b_xx[i]),
            ] {
                let d = (f64::from(got) - want).abs();
                assert!(d <= bound, "{name} at ({x}, {y}): {got} (bound {bound})");
            }
            let nb = [i, i - 1, i + 1, i - w, i + w];
            let lb = 4.0 * b_blur[i]
                + nb[1..].iter().map(|&j| b_blur[j]).sum::<f64>()
                + 9.0 * U * nb.iter().map(|&j| blur[j].abs()).sum::<f64>() * 4.0;
            let d = (f64::from(log.data[i]) - 4.0).abs();
            assert!(d <= lb, "LoG at ({x}, {y}): {} (bound {lb})", log.data[i]);
        }
    }
}

/// Derivatives of a real image, which varies along both axes: dy and dxdy against an f64
/// correlation with the documented taps (the first-order taps x G / sum x^2 G, the smoothing
/// taps cv2.getGaussianKernel's), dyy against dxx of the transposed image, and the LoG against
/// cv2.Laplacian(cv2.GaussianBlur(crop, (0, 0), 1.5), CV_32F) and its f64 twin.
#[test]
fn derivatives_of_a_real_image_along_y_match_references() {
    let g = gpu();
    let m = manifest();
    let img = crop64();
    let t = transpose(&img);
    let b = Border::Reflect101;
    let (gi, gt) = (upload_gray(&img), upload_gray(&t));
    let mut rec = g.recorder();
    let dy = rec.gaussian_derivative(&gi, 1.5, 0, 1, b).unwrap();
    let dxdy = rec.gaussian_derivative(&gi, 1.5, 1, 1, b).unwrap();
    let dyy = rec.gaussian_derivative(&gi, 1.5, 0, 2, b).unwrap();
    let dxx_t = rec.gaussian_derivative(&gt, 1.5, 2, 0, b).unwrap();
    let log = rec.laplacian_of_gaussian(&gi, 1.5, b).unwrap();
    rec.submit().unwrap();
    let g13 = gauss13(&m);
    let d1 = first_order(&g13);
    let (want, bound) = separable_f64(&img, &g13, &d1);
    check("dy", &download_gray(&dy).data, &want, &bound);
    let (want, bound) = separable_f64(&img, &d1, &d1);
    check("dxdy", &download_gray(&dxdy).data, &want, &bound);
    // The same taps along the other axis: each result within its separable bound of the same
    // f64 value, so within twice it of each other (the magnitude of the second-order taps
    // bounded by second_order_magnitude).
    let d2 = second_order_magnitude(&g13);
    let (_, bound) = separable_f64(&img, &g13, &d2);
    let back = transpose(&download_gray(&dxx_t));
    let want: Vec<f64> = back.data.iter().map(|&v| f64::from(v)).collect();
    let twice: Vec<f64> = bound.iter().map(|b| 2.0 * b).collect();
    check(
        "dyy vs dxx transposed",
        &download_gray(&dyy).data,
        &want,
        &twice,
    );
    // A y derivative that is not zero: the test would pass for a kernel ignoring y otherwise.
    assert!(want.iter().map(|v| v.abs()).fold(0.0, f64::max) > 10.0);
    // LoG: f64 blur with OpenCV's taps, then the 4-neighbour Laplacian (reflect-101).
    let (blur, b_blur) = separable_f64(&img, &g13, &g13);
    let (w, h) = (64i64, 48i64);
    let at = |v: &[f64], x: i64, y: i64| {
        let xi = b.index(x, w).unwrap();
        let yi = b.index(y, h).unwrap();
        v[(yi * w + xi) as usize]
    };
    let mut want = Vec::new();
    let mut bound = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let nb = [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)];
            want.push(
                nb.iter().map(|&(a, c)| at(&blur, a, c)).sum::<f64>() - 4.0 * at(&blur, x, y),
            );
            // Each side: the blur's error through the taps (gain 4 + 4 * 1), and the 9-tap
            // Laplacian's own sum, 9 u sum |k b|.
            let carried =
                4.0 * at(&b_blur, x, y) + nb.iter().map(|&(a, c)| at(&b_blur, a, c)).sum::<f64>();
            let own = 9.0
                * U
                * (4.0 * at(&blur, x, y) + nb.iter().map(|&(a, c)| at(&blur, a, c)).sum::<f64>());
            bound.push((carried + own) * 1.001);
        }
    }
    let ours = download_gray(&log).data;
    check("LoG (f64)", &ours, &want, &bound);
    let cv_entry = m["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["checked_in"] == "tests/suite/derivative.rs" && e["op"] == "log")
        .unwrap();
    assert_eq!(cv_entry["sigma"], 1.5);
    let cv = opencv(cv_entry["file"].as_str().unwrap().trim_end_matches(".pfm"));
    // OpenCV computes the same two f32 filters (its own orders): within the same bound of
    // the f64 value, so the two sides within twice it.
    let cv64: Vec<f64> = cv.data.iter().map(|&v| f64::from(v)).collect();
    check("LoG (OpenCV vs f64)", &cv.data, &want, &bound);
    let twice: Vec<f64> = bound.iter().map(|b| 2.0 * b).collect();
    check("LoG (gpucv vs OpenCV)", &ours, &cv64, &twice);
}
