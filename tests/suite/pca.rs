//! PCA against numpy's eigenvalues and cv2.PCACompute2's components
//! (tests/data/make_pca_refs.py), and against exact identities: `C v = lambda v` with the
//! covariance made in f64 here, orthonormal components, and back-projection of the full
//! subspace giving the samples back.

use crate::common::{data, gpu, load};
use gpucv::pca::{Keep, Pca};
use gpucv::{Gpu, GpuOptions};

/// The 8x8 blocks of camera_256.png, grey / 255 (1,024 samples of 64: the covariance case).
fn patches() -> (Vec<f32>, usize) {
    let img = load("camera_256.png");
    let mut out = Vec::new();
    for by in (0..256).step_by(8) {
        for bx in (0..256).step_by(8) {
            for y in 0..8 {
                for x in 0..8 {
                    out.push(img.data[(by + y) * 256 + bx + x] / 255.0);
                }
            }
        }
    }
    (out, 64)
}

/// 48 crops of 24x24 of astronaut_256_gray.png (48 samples of 576: the Gram-matrix case).
fn crops() -> (Vec<f32>, usize) {
    let img = load("astronaut_256_gray.png");
    let mut out = Vec::new();
    for gy in 0..6 {
        for gx in 0..8 {
            let (y0, x0) = (10 + gy * 38, 4 + gx * 31);
            for y in 0..24 {
                for x in 0..24 {
                    out.push(img.data[(y0 + y) * 256 + x0 + x] / 255.0);
                }
            }
        }
    }
    (out, 576)
}

fn csv_rows(name: &str) -> Vec<Vec<f64>> {
    std::fs::read_to_string(data(&format!("pca/{name}")))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

/// Eigenvalues within 1e-4 relative of numpy's where they hold at least 1e-4 of the top one
/// (49 of the patches' 64 and 44 of the crops' 48, within 6e-5 on lavapipe; the rest within
/// 1e-4 of the top one absolutely: f32 products), the mean, the first 8 components cv2's up to
/// sign (|cos| >= 0.9999), the components orthonormal to 1e-5, and each a solution of
/// `C v = lambda v` to 1e-5 of the top eigenvalue with C applied in f64 here.
fn matches_references(g: &Gpu, name: &str, (x, dims): (Vec<f32>, usize)) {
    let pca = g.pca(&x, dims, None, Keep::Max(0)).unwrap();
    let want: Vec<f64> = csv_rows(&format!("{name}_values.csv"))
        .into_iter()
        .map(|r| r[0])
        .collect();
    let n = x.len() / dims;
    assert_eq!(pca.components(), n.min(dims), "{name}: components");
    let top = want[0];
    let mut worst = 0.0f64;
    let mut relative = 0;
    for (i, (&got, &w)) in pca.eigenvalues.iter().zip(&want).enumerate() {
        let err = (f64::from(got) - w).abs();
        if w >= 1e-4 * top {
            worst = worst.max(err / w);
            assert!(
                err <= 1e-4 * w,
                "{name}: eigenvalue {i}: {got} against numpy's {w}"
            );
            relative += 1;
        } else {
            assert!(
                err <= 1e-4 * top,
                "{name}: small eigenvalue {i}: {got} against {w}"
            );
        }
    }
    let cv = csv_rows(&format!("{name}_cv2.csv"));
    // The mean against f64 sums made here (1e-6) and cv2's, which sums in f32 (1e-5).
    for (d, (a, b)) in pca.mean.iter().zip(&cv[0]).enumerate() {
        let exact = x.chunks(dims).map(|s| f64::from(s[d])).sum::<f64>() / n as f64;
        assert!(
            (f64::from(*a) - exact).abs() <= 1e-6,
            "{name}: mean {a} against {exact}"
        );
        assert!(
            (f64::from(*a) - b).abs() <= 1e-5,
            "{name}: mean {a} against cv2's {b}"
        );
    }
    let row = |i: usize| &pca.eigenvectors[i * dims..(i + 1) * dims];
    let mut least_cos = 1.0f64;
    for (i, want_v) in cv[1..].iter().enumerate() {
        let dot: f64 = row(i)
            .iter()
            .zip(want_v)
            .map(|(&a, b)| f64::from(a) * b)
            .sum();
        least_cos = least_cos.min(dot.abs());
        assert!(
            dot.abs() >= 0.9999,
            "{name}: component {i}: |cos| {dot} with cv2's"
        );
    }
    let kept = pca.components().min(16);
    for i in 0..kept {
        for j in i..kept {
            let dot: f64 = row(i)
                .iter()
                .zip(row(j))
                .map(|(&a, &b)| f64::from(a) * f64::from(b))
                .sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (dot - want).abs() <= 1e-5,
                "{name}: components {i}, {j}: dot {dot}"
            );
        }
    }
    // C v = lambda v, in the samples' space: with the Gram matrix, C = X'X / N is applied as
    // X' (X v) / N.
    let centred: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, &v)| f64::from(v) - f64::from(pca.mean[i % dims]))
        .collect();
    let mut worst_residual = 0.0f64;
    for i in 0..kept {
        let v = row(i);
        let xv: Vec<f64> = (0..n)
            .map(|s| {
                (0..dims)
                    .map(|d| centred[s * dims + d] * f64::from(v[d]))
                    .sum()
            })
            .collect();
        for d in 0..dims {
            let cv: f64 = (0..n).map(|s| centred[s * dims + d] * xv[s]).sum::<f64>() / n as f64;
            let r = (cv - f64::from(pca.eigenvalues[i]) * f64::from(v[d])).abs();
            worst_residual = worst_residual.max(r / top);
        }
    }
    assert!(
        worst_residual <= 1e-5,
        "{name}: C v - lambda v = {worst_residual} of the top"
    );
    println!(
        "{name}: {relative} eigenvalues within {worst:.1e} relative of numpy's, least |cos| with \
         cv2's components {least_cos:.7}, residual {worst_residual:.1e} of the top"
    );
}

#[test]
fn pca_matches_numpy_and_opencv() {
    let g = gpu();
    matches_references(g, "patches", patches());
    matches_references(g, "crops", crops());
}

/// The products split into passes of 2 tiles along the inner dimension (as where a driver
/// ends long loops) give the same subspace.
#[test]
fn pca_split_passes_agree() {
    let split = Gpu::with_options(GpuOptions {
        loop_budget: Some(2),
        ..Default::default()
    })
    .unwrap();
    matches_references(&split, "crops", crops());
    let (x, dims) = patches();
    let a = gpu().pca(&x, dims, None, Keep::Max(6)).unwrap();
    let b = split.pca(&x, dims, None, Keep::Max(6)).unwrap();
    for (p, q) in a.eigenvalues.iter().zip(&b.eigenvalues) {
        assert!((p - q).abs() <= 1e-6 * a.eigenvalues[0], "{p} against {q}");
    }
}

/// cv2.PCACompute's count for a retained variance (OpenCV's rule, its off-by-one included),
/// and a maximum.
#[test]
fn pca_keeps_what_opencv_keeps() {
    let g = gpu();
    for (name, (x, dims)) in [("patches", patches()), ("crops", crops())] {
        for r in csv_rows(&format!("{name}_retained.csv")) {
            let pca = g.pca(&x, dims, None, Keep::RetainedVariance(r[0])).unwrap();
            assert_eq!(pca.components(), r[1] as usize, "{name}: retained {}", r[0]);
            assert_eq!(pca.eigenvectors.len(), pca.components() * dims);
        }
        let pca = g.pca(&x, dims, None, Keep::Max(5)).unwrap();
        assert_eq!(pca.components(), 5);
    }
}

/// Projection against f64 dot products made here; back-projection of the whole subspace
/// gives the samples back (an exact identity, to 1e-4 on values in 0..1); a caller's mean is
/// used as given.
#[test]
fn pca_projects_and_back_projects() {
    let g = gpu();
    let (x, dims) = patches();
    let pca = g.pca(&x, dims, None, Keep::Max(0)).unwrap();
    let coords = g.pca_project(&x, &pca).unwrap();
    let k = pca.components();
    let n = x.len() / dims;
    assert_eq!(coords.len(), n * k);
    for s in (0..n).step_by(37) {
        for c in 0..k {
            let want: f64 = (0..dims)
                .map(|d| {
                    (f64::from(x[s * dims + d]) - f64::from(pca.mean[d]))
                        * f64::from(pca.eigenvectors[c * dims + d])
                })
                .sum();
            let got = f64::from(coords[s * k + c]);
            assert!(
                (got - want).abs() <= 1e-5,
                "sample {s}, component {c}: {got} against {want}"
            );
        }
    }
    let back = g.pca_back_project(&coords, &pca).unwrap();
    let worst = back
        .iter()
        .zip(&x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst <= 1e-4, "back-projection off by {worst}");
    // Fewer components: the reconstruction error falls as components are added.
    let mut last = f64::MAX;
    for keep in [1, 4, 16] {
        let sub = Pca {
            eigenvalues: pca.eigenvalues[..keep].to_vec(),
            eigenvectors: pca.eigenvectors[..keep * dims].to_vec(),
            ..pca.clone()
        };
        let back = g
            .pca_back_project(&g.pca_project(&x, &sub).unwrap(), &sub)
            .unwrap();
        let err: f64 = back
            .iter()
            .zip(&x)
            .map(|(a, b)| f64::from(a - b).powi(2))
            .sum();
        assert!(
            err < last,
            "{keep} components: error {err} not below {last}"
        );
        last = err;
    }
    // A given mean (here all zeros) is the one used: the covariance about it.
    let zero = vec![0.0; dims];
    let about = g.pca(&x, dims, Some(&zero), Keep::Max(1)).unwrap();
    assert_eq!(about.mean, zero);
    let second: f64 = x
        .chunks(dims)
        .map(|s| {
            let t: f64 = s
                .iter()
                .zip(&about.eigenvectors)
                .map(|(&a, &b)| f64::from(a) * f64::from(b))
                .sum();
            t * t
        })
        .sum::<f64>()
        / n as f64;
    assert!(
        (second - f64::from(about.eigenvalues[0])).abs() <= 1e-4 * second,
        "the variance about 0 along the first component: {second} against {}",
        about.eigenvalues[0]
    );
}

#[test]
fn pca_rejects_bad_input() {
    let g = gpu();
    let msg = |r: gpucv::Result<Pca>| r.unwrap_err().to_string();
    assert!(msg(g.pca(&[], 4, None, Keep::Max(0))).contains("rows of 4 values"));
    assert!(msg(g.pca(&[1.0; 10], 4, None, Keep::Max(0))).contains("rows of 4 values"));
    assert!(msg(g.pca(&[1.0; 8], 4, Some(&[0.0; 3]), Keep::Max(0))).contains("mean has 3"));
    assert!(msg(g.pca(&[1.0; 8], 4, None, Keep::RetainedVariance(0.0))).contains("(0, 1]"));
    assert!(msg(g.pca(&[f32::NAN; 8], 4, None, Keep::Max(0))).contains("finite"));
    let pca = g
        .pca(&[1.0, 2.0, 3.0, 5.0, 0.0, 1.0], 2, None, Keep::Max(0))
        .unwrap();
    assert!(g.pca_project(&[1.0; 3], &pca).is_err());
    assert!(g.pca_back_project(&[1.0; 3], &pca).is_err());
}
