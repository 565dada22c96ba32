//! Levenberg-Marquardt for the host's small least-squares problems (homography refinement,
//! stitching's bundle adjustment): a dense Jacobian by central differences, the damped
//! normal equations `(J^T J + lambda diag(J^T J)) dx = -J^T r` solved by Gaussian
//! elimination, lambda divided by 10 after a step that lowers the cost and multiplied by 10
//! otherwise (Marquardt's scaling, as OpenCV's `LMSolver`).

/// Minimises the sum of squared `residuals` from `x0` in at most `iters` accepted steps:
/// the best parameters, or `None` where no step lowered the cost (or it is not finite).
pub(crate) fn levenberg_marquardt(
    x0: Vec<f64>,
    residuals: impl Fn(&[f64]) -> Vec<f64>,
    iters: usize,
) -> Option<Vec<f64>> {
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let m = x0.len();
    let mut x = x0;
    let mut r = residuals(&x);
    let start = cost(&r);
    if !start.is_finite() || m == 0 {
        return None;
    }
    let mut lambda = 1e-3;
    for _ in 0..iters {
        let mut jac = vec![vec![0.0; r.len()]; m];
        for (k, col) in jac.iter_mut().enumerate() {
            let h = 1e-6 * x[k].abs().max(1.0);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let (rp, rm) = (residuals(&xp), residuals(&xm));
            for (j, v) in col.iter_mut().enumerate() {
                *v = (rp[j] - rm[j]) / (2.0 * h);
            }
        }
        let mut jtj = vec![vec![0.0; m]; m];
        let mut jtr = vec![0.0; m];
        for a in 0..m {
            for b in a..m {
                let v: f64 = jac[a].iter().zip(&jac[b]).map(|(p, q)| p * q).sum();
                jtj[a][b] = v;
                jtj[b][a] = v;
            }
            jtr[a] = jac[a].iter().zip(&r).map(|(p, q)| p * q).sum();
        }
        let mut improved = false;
        while lambda < 1e10 {
            let mut sys = jtj.clone();
            for (k, row) in sys.iter_mut().enumerate() {
                row[k] += lambda * jtj[k][k].max(1e-12);
            }
            let rhs: Vec<f64> = jtr.iter().map(|v| -v).collect();
            let Some(step) = solve(sys, rhs) else {
                lambda *= 10.0;
                continue;
            };
            let next: Vec<f64> = x.iter().zip(&step).map(|(a, b)| a + b).collect();
            let rn = residuals(&next);
            let (before, after) = (cost(&r), cost(&rn));
            if after < before {
                x = next;
                r = rn;
                lambda = (lambda / 10.0).max(1e-12);
                improved = before - after > 1e-12 * after.max(1e-30);
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (cost(&r) < start && r.iter().all(|v| v.is_finite())).then_some(x)
}

/// The solution of a small dense system (Gaussian elimination, partial pivoting).
pub(crate) fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c].clone();
        for r in c + 1..n {
            let f = a[r][c] / pivot[c];
            for (v, p) in a[r].iter_mut().zip(&pivot).skip(c) {
                *v -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::levenberg_marquardt;

    #[test]
    fn rosenbrock_reaches_its_minimum() {
        // Residuals (1 - x, 10 (y - x^2)): the minimum (1, 1) from (-1.2, 1).
        let x = levenberg_marquardt(
            vec![-1.2, 1.0],
            |p| vec![1.0 - p[0], 10.0 * (p[1] - p[0] * p[0])],
            200,
        )
        .unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?}"
        );
    }
}
