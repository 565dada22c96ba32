//! Gradient magnitude and orientation, derivative of Gaussian and Laplacian of Gaussian on the
//! GPU, against f64 references and exact identities (cv2.Sobel / Scharr / Laplacian are
//! checked in tests/opencv_refs.rs).

mod common;

use common::{download_gray, gpu, opencv, upload_gray};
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
