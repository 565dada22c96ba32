//! The symmetric eigenproblem on the host, in f64: Householder reduction to a tridiagonal
//! matrix, then implicit QL steps with Wilkinson's shift on it (the EISPACK `tred2` / `tql2`
//! method, as in Golub and Van Loan), the reflections and rotations gathered into the
//! eigenvectors. O(n^3); the reduction's products run over the host's cores.

/// Eigenvalues (descending) and eigenvectors (row `i` belongs to value `i`, unit length) of
/// the symmetric `n x n` matrix `a` (row-major; only its lower triangle is read).
pub(crate) fn symmetric_eigen(a: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    assert_eq!(a.len(), n * n);
    if n == 0 {
        return Some((Vec::new(), Vec::new()));
    }
    let mut m: Vec<f64> = (0..n * n)
        .map(|i| {
            let (r, c) = (i / n, i % n);
            if r >= c {
                a[i]
            } else {
                a[c * n + r]
            }
        })
        .collect();
    // qt holds Q transposed: the reflections applied to its rows.
    let mut qt: Vec<f64> = (0..n * n)
        .map(|i| if i / n == i % n { 1.0 } else { 0.0 })
        .collect();
    let mut diag = vec![0.0; n];
    let mut off = vec![0.0; n];
    tridiagonalise(&mut m, &mut qt, n, &mut diag, &mut off);
    ql_implicit(&mut diag, &mut off, &mut qt, n)?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| diag[j].total_cmp(&diag[i]));
    let values = order.iter().map(|&i| diag[i]).collect();
    let mut vectors = Vec::with_capacity(n * n);
    for &i in &order {
        vectors.extend_from_slice(&qt[i * n..(i + 1) * n]);
    }
    Some((values, vectors))
}

/// Rows `from..n` of `rows` (of length `n`), split over the host's cores: `f(row, values)`.
fn par_rows(rows: &mut [f64], n: usize, from: usize, f: impl Fn(usize, &mut [f64]) + Sync) {
    let tail = &mut rows[from * n..];
    let count = n - from;
    let threads = if count * n > 1 << 16 {
        std::thread::available_parallelism().map_or(1, |t| t.get().min(8))
    } else {
        1
    };
    let per = count.div_ceil(threads).max(1);
    let f = &f;
    std::thread::scope(|scope| {
        for (part, chunk) in tail.chunks_mut(per * n).enumerate() {
            scope.spawn(move || {
                for (k, row) in chunk.chunks_mut(n).enumerate() {
                    f(from + part * per + k, row);
                }
            });
        }
    });
}

/// Householder reduction of the symmetric `m` to tridiagonal form `diag` / `off` (`off[i]`
/// couples `i` and `i + 1`), each reflection also applied to the rows of `qt`.
fn tridiagonalise(m: &mut [f64], qt: &mut [f64], n: usize, diag: &mut [f64], off: &mut [f64]) {
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let s = k + 1;
        // The column below the diagonal, x = m[s.., k].
        let norm = (s..n)
            .map(|i| m[i * n + k] * m[i * n + k])
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            continue;
        }
        let x0 = m[s * n + k];
        let alpha = if x0 > 0.0 { -norm } else { norm };
        // v = x - alpha e1, normalised.
        for i in s..n {
            v[i] = m[i * n + k];
        }
        v[s] -= alpha;
        let vn = (s..n).map(|i| v[i] * v[i]).sum::<f64>().sqrt();
        if vn == 0.0 {
            continue;
        }
        for vi in &mut v[s..n] {
            *vi /= vn;
        }
        // p = M v over the trailing block, w = 2 p - 2 (v . p) v; M -= v w' + w v'.
        {
            let v = &v;
            let mut p = vec![0.0; n];
            let rows = &*m;
            let threads_p = &mut p[s..];
            let chunk = (n - s)
                .div_ceil(std::thread::available_parallelism().map_or(1, |t| t.get().min(8)));
            std::thread::scope(|scope| {
                for (part, out) in threads_p.chunks_mut(chunk.max(1)).enumerate() {
                    scope.spawn(move || {
                        for (j, o) in out.iter_mut().enumerate() {
                            let i = s + part * chunk.max(1) + j;
                            let row = &rows[i * n..(i + 1) * n];
                            *o = (s..n).map(|c| row[c] * v[c]).sum();
                        }
                    });
                }
            });
            let vp: f64 = (s..n).map(|i| v[i] * p[i]).sum();
            for i in s..n {
                w[i] = 2.0 * p[i] - 2.0 * vp * v[i];
            }
        }
        {
            let (v, w) = (&v, &w);
            par_rows(m, n, s, |i, row| {
                for c in s..n {
                    row[c] -= v[i] * w[c] + w[i] * v[c];
                }
            });
        }
        m[s * n + k] = alpha;
        m[k * n + s] = alpha;
        for i in s + 1..n {
            m[i * n + k] = 0.0;
            m[k * n + i] = 0.0;
        }
        // qt <- H qt: rows s.. of qt minus 2 v (v' qt).
        let mut u = vec![0.0; n];
        for i in s..n {
            if v[i] != 0.0 {
                let row = &qt[i * n..(i + 1) * n];
                for c in 0..n {
                    u[c] += v[i] * row[c];
                }
            }
        }
        {
            let (v, u) = (&v, &u);
            par_rows(qt, n, s, |i, row| {
                let f = 2.0 * v[i];
                for c in 0..n {
                    row[c] -= f * u[c];
                }
            });
        }
    }
    for i in 0..n {
        diag[i] = m[i * n + i];
        off[i] = if i + 1 < n { m[(i + 1) * n + i] } else { 0.0 };
    }
}

/// Implicit QL with Wilkinson's shift on the tridiagonal `diag` / `off`, the rotations applied
/// to the rows of `zt`. `None` if an eigenvalue takes more than 60 steps.
fn ql_implicit(diag: &mut [f64], off: &mut [f64], zt: &mut [f64], n: usize) -> Option<()> {
    for l in 0..n {
        let mut steps = 0;
        loop {
            // The first negligible coupling at or after l.
            let mut m = l;
            while m + 1 < n {
                let scale = diag[m].abs() + diag[m + 1].abs();
                if off[m].abs() <= f64::EPSILON * scale {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            steps += 1;
            if steps > 60 {
                return None;
            }
            // The shift: the eigenvalue of the leading 2 x 2 block nearer diag[l].
            let g0 = (diag[l + 1] - diag[l]) / (2.0 * off[l]);
            let r0 = g0.hypot(1.0);
            let mut g = diag[m] - diag[l] + off[l] / (g0 + r0.copysign(g0));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut deflated = false;
            let mut i = m;
            while i > l {
                i -= 1;
                let f = s * off[i];
                let b = c * off[i];
                let r = f.hypot(g);
                off[i + 1] = r;
                if r == 0.0 {
                    // An exact split: undo the partial shift and start again.
                    diag[i + 1] -= p;
                    off[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = diag[i + 1] - p;
                let t = (diag[i] - g) * s + 2.0 * c * b;
                p = s * t;
                diag[i + 1] = g + p;
                g = c * t - b;
                // The rotation of rows i and i + 1 of zt.
                let (lo, hi) = zt.split_at_mut((i + 1) * n);
                let zi = &mut lo[i * n..];
                let zj = &mut hi[..n];
                for k in 0..n {
                    let fj = zj[k];
                    zj[k] = s * zi[k] + c * fj;
                    zi[k] = c * zi[k] - s * fj;
                }
            }
            if deflated {
                continue;
            }
            diag[l] -= p;
            off[l] = g;
            off[m] = 0.0;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::symmetric_eigen;

    #[test]
    fn eigenpairs_satisfy_the_definition() {
        // A symmetric matrix with a repeated eigenvalue and a zero one.
        let n = 7;
        let mut a = vec![0.0; n * n];
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let b: Vec<f64> = (0..n * (n - 2)).map(|_| next()).collect();
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n - 2)
                    .map(|k| b[i * (n - 2) + k] * b[j * (n - 2) + k])
                    .sum();
            }
        }
        let (values, vectors) = symmetric_eigen(&a, n).unwrap();
        for w in values.windows(2) {
            assert!(w[0] >= w[1]);
        }
        for e in 0..n {
            let v = &vectors[e * n..(e + 1) * n];
            let norm: f64 = v.iter().map(|x| x * x).sum();
            assert!((norm - 1.0).abs() < 1e-12);
            for i in 0..n {
                let av: f64 = (0..n).map(|j| a[i * n + j] * v[j]).sum();
                assert!((av - values[e] * v[i]).abs() < 1e-12, "A v = lambda v");
            }
        }
        // Rank n - 2: two zero eigenvalues.
        assert!(values[n - 1].abs() < 1e-12 && values[n - 2].abs() < 1e-12);
    }
}
