//! Fundamental matrices from point correspondences, as `cv2.findFundamentalMat`: the
//! 7-point algorithm (up to three solutions, det F = 0 as a cubic), the normalised 8-point
//! algorithm (least squares, then the nearest matrix of rank 2), and RANSAC and LMedS over
//! noisy matches with OpenCV's error (the larger of the two squared distances of a pair's
//! points to the epipolar lines of the other). On the host in f64; the GPU RANSAC
//! ([`Gpu::find_fundamental_ransac`](crate::Gpu::find_fundamental_ransac)) solves and scores
//! the samples in parallel and shares the host's refit.
//!
//! F maps a point of the first image to its epipolar line in the second: `[p2; 1]^T F [p1; 1]
//! = 0`, F row-major, scaled so that F[2][2] = 1 where it is not (nearly) zero, else to unit
//! Frobenius norm.

use glam::{DMat3, DVec3};

use super::homography::{
    any_three_collinear, inverse_iteration, jacobi, normalizer, null_space, sampler, usable_sample,
    Ransac, Stopping,
};
use super::lo::{Best, Pairs, Scored};
use super::magsac::{Dof, Magsac, Offer, Search, MAX_THRESHOLD_F};
use super::{mat3, rows};
use crate::error::{Error, Result};

/// A fundamental matrix, row-major.
pub type Fundamental = [[f64; 3]; 3];

impl Ransac {
    /// `cv2.findFundamentalMat`'s RANSAC defaults: 3 px to the epipolar line, 1,000 samples
    /// at most, confidence 0.99.
    pub fn fundamental() -> Ransac {
        Ransac {
            threshold: 3.0,
            max_iters: 1000,
            confidence: 0.99,
            ..Ransac::default()
        }
    }
}

/// The fundamental matrices that seven pairs allow (one to three: the real roots of
/// det(a F1 + (1 - a) F2) = 0 over the pencil the seven equations leave). Errors: not
/// exactly seven pairs, non-finite points, or pairs that determine no pencil (three points
/// collinear in either image).
pub fn fundamental_7point(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Result<Vec<Fundamental>> {
    check_pairs(p1, p2, 7)?;
    if p1.len() != 7 {
        return Err(Error::param(
            "points",
            format!(
                "the 7-point algorithm takes exactly seven pairs, got {}",
                p1.len()
            ),
        ));
    }
    if any_three_collinear(p1) || any_three_collinear(p2) {
        return Err(degenerate());
    }
    let models = seven_point(p1, p2);
    if models.is_empty() {
        return Err(degenerate());
    }
    Ok(models.iter().map(rows).collect())
}

/// The fundamental matrix of eight or more pairs by the normalised 8-point algorithm (least
/// squares over all pairs, then the nearest matrix of rank 2), as `cv2.FM_8POINT`.
pub fn fundamental_8point(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Result<Fundamental> {
    check_pairs(p1, p2, 8)?;
    eight_point(p1, p2).map(|f| rows(&f)).ok_or_else(degenerate)
}

/// RANSAC (`cv2.findFundamentalMat(p1, p2, FM_RANSAC, threshold, confidence, maxIters)`):
/// the model with the most inliers among the 7-point solutions of 7-pair samples (each new
/// best locally optimised where `params.local_optimization` asks: LO-RANSAC), then
/// refitted by the 8-point algorithm on its inliers while that keeps or gains inliers (OpenCV
/// stops at the sample's model); returns it and which pairs are inliers. The CPU twin of
/// [`Gpu::find_fundamental_ransac`](crate::Gpu::find_fundamental_ransac).
pub fn find_fundamental_ransac(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    params: &Ransac,
) -> Result<(Fundamental, Vec<bool>)> {
    check_ransac(p1, p2, params)?;
    let n = p1.len();
    let t2 = params.threshold * params.threshold;
    let mut draw = sampler::<7>(n, params.seed);
    let mut stop = Stopping::new(n, 7, params);
    let mut best = Best::new();
    let mut magsac = params.magsac.then(|| magsac_search(params));
    let mut drawn = 0u64;
    while stop.goes_on() {
        drawn += 1;
        let Some((s, d)) = usable_sample(p1, p2, &draw()) else {
            continue;
        };
        for f in seven_point(&s, &d) {
            if let Some(search) = &mut magsac {
                magsac_offer(
                    p1,
                    p2,
                    f,
                    &mut stop,
                    search,
                    Offer {
                        seed: params.seed,
                        drawn,
                        cost: None,
                    },
                );
                continue;
            }
            let count = (0..n)
                .filter(|&i| epipolar_err2(&f, p1[i], p2[i]) <= t2)
                .count();
            if stop.better(count) {
                best.found(f, &mut stop, params.local_optimization, |f| {
                    local_optimisation(p1, p2, f, t2, params.seed, drawn)
                });
            }
        }
    }
    if let Some(search) = &magsac {
        return magsac_finish(p1, p2, search);
    }
    let f = best.model.ok_or_else(all_degenerate)?;
    Ok(refit(p1, p2, f, t2))
}

/// A MAGSAC++ search for fundamental matrices: errors of four degrees of freedom, OpenCV's
/// largest threshold for F.
pub(crate) fn magsac_search(params: &Ransac) -> Search<DMat3> {
    Search::new(Magsac::new(params.threshold, MAX_THRESHOLD_F, Dof::Four))
}

/// The end of a MAGSAC++ search: its model and the pairs within the threshold.
pub(crate) fn magsac_finish(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    search: &Search<DMat3>,
) -> Result<(Fundamental, Vec<bool>)> {
    let f = search.model().ok_or_else(all_degenerate)?;
    let t2 = search.tables().t2;
    let mask = (0..p1.len())
        .map(|i| epipolar_err2(&f, p1[i], p2[i]) <= t2)
        .collect();
    Ok((rows(&scaled(f)), mask))
}

/// MAGSAC++'s step for a sample's fundamental matrix `f`: scored by its loss and, where it is
/// the cheapest sample yet, polished by sigma-consensus++ with the weighted 8-point fit.
pub(crate) fn magsac_offer(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    f: DMat3,
    stop: &mut Stopping,
    search: &mut Search<DMat3>,
    offer: Offer,
) {
    let pairs = Pairs {
        p1,
        p2,
        least: 8,
        minimal: 7,
    };
    pairs.offer(search, f, stop, weighted_eight_point, epipolar_err2, offer);
}

/// LO-RANSAC's local optimisation of the best fundamental matrix so far, `f`, found by the
/// `drawn`-th sample: the normalised 8-point fit as the least-squares fit, OpenCV's error.
/// The cheapest model by MSAC (`f` where none is cheaper), with its inliers.
pub(crate) fn local_optimisation(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    f: DMat3,
    t2: f64,
    seed: u64,
    drawn: u64,
) -> Scored<DMat3> {
    let pairs = Pairs {
        p1,
        p2,
        least: 8,
        minimal: 7,
    };
    pairs.optimise(eight_point, epipolar_err2, f, t2, (seed, drawn))
}

/// LMedS (`cv2.findFundamentalMat(p1, p2, FM_LMEDS, 0, confidence, maxIters)`): the 7-point
/// model with the least median error over the samples that a 45 % outlier share needs at
/// `confidence` (at most `max_iters`; `threshold` is not used), its inliers those within
/// OpenCV's robust bound 2.5 * 1.4826 * (1 + 5 / (n - 7)) * sqrt(median), then refitted as
/// RANSAC's is.
pub fn find_fundamental_lmeds(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    params: &Ransac,
) -> Result<(Fundamental, Vec<bool>)> {
    check_pairs(p1, p2, 8)?;
    if !(params.confidence > 0.0 && params.confidence < 1.0) {
        return Err(Error::param("ransac", "the confidence must be in (0, 1)"));
    }
    let n = p1.len();
    let good = 1.0 - 0.45f64;
    let needed = ((1.0 - params.confidence).ln() / (1.0 - good.powi(7)).ln()).ceil();
    let iters = (needed as u32).clamp(1, params.max_iters.max(1));
    let mut draw = sampler::<7>(n, params.seed);
    let mut best: Option<(f64, DMat3)> = None;
    let mut errs = vec![0.0; n];
    for _ in 0..iters {
        let Some((s, d)) = usable_sample(p1, p2, &draw()) else {
            continue;
        };
        for f in seven_point(&s, &d) {
            for (i, e) in errs.iter_mut().enumerate() {
                *e = epipolar_err2(&f, p1[i], p2[i]);
            }
            let mid = n / 2;
            let median = *errs.select_nth_unstable_by(mid, f64::total_cmp).1;
            if best.is_none_or(|(m, _)| median < m) {
                best = Some((median, f));
            }
        }
    }
    let (median, f) = best.ok_or_else(all_degenerate)?;
    let bound = 2.5 * 1.4826 * (1.0 + 5.0 / (n as f64 - 7.0)) * median.sqrt();
    Ok(refit(p1, p2, f, bound * bound))
}

/// OpenCV's error of a pair under F (`computeError` of its fundamental-matrix RANSAC): the
/// larger of the squared distances of p2 to the line F p1 and of p1 to the line F^T p2.
pub fn epipolar_error2(f: &Fundamental, p1: [f64; 2], p2: [f64; 2]) -> f64 {
    epipolar_err2(&mat3(f), p1, p2)
}

/// `cv2.computeCorrespondEpilines`: the epipolar line (a, b, c), a x + b y + c = 0 with
/// a^2 + b^2 = 1, of each point in the other image: F p for points of the first image
/// (`which` = 1), F^T p for points of the second (`which` = 2).
pub fn correspond_epilines(
    points: &[[f64; 2]],
    which: u8,
    f: &Fundamental,
) -> Result<Vec<[f64; 3]>> {
    let m = match which {
        1 => mat3(f),
        2 => mat3(f).transpose(),
        _ => {
            return Err(Error::param(
                "which",
                format!("the image must be 1 or 2, got {which}"),
            ))
        }
    };
    Ok(points
        .iter()
        .map(|p| {
            let l = m * DVec3::new(p[0], p[1], 1.0);
            let nu = l.x * l.x + l.y * l.y;
            let nu = if nu > 0.0 { 1.0 / nu.sqrt() } else { 1.0 };
            [l.x * nu, l.y * nu, l.z * nu]
        })
        .collect())
}

/// The checks of both RANSACs: the pairs (eight at least) and the settings.
pub(crate) fn check_ransac(p1: &[[f64; 2]], p2: &[[f64; 2]], params: &Ransac) -> Result<()> {
    check_pairs(p1, p2, 8)?;
    let ok = params.threshold > 0.0 && params.confidence > 0.0 && params.confidence < 1.0;
    if !ok {
        return Err(Error::param(
            "ransac",
            "the threshold must be positive and the confidence in (0, 1)",
        ));
    }
    Ok(())
}

pub(crate) fn all_degenerate() -> Error {
    Error::param(
        "points",
        "every sample of seven pairs was degenerate (three collinear points, or no solution)",
    )
}

fn degenerate() -> Error {
    Error::param(
        "points",
        "the pairs are degenerate: they determine no fundamental matrix",
    )
}

fn check_pairs(p1: &[[f64; 2]], p2: &[[f64; 2]], least: usize) -> Result<()> {
    check_point_pairs(p1, p2, least, "a fundamental matrix")
}

/// Two views' point pairs: as many in each, at least `least`, all finite.
pub(crate) fn check_point_pairs(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    least: usize,
    model: &str,
) -> Result<()> {
    if p1.len() != p2.len() {
        return Err(Error::param(
            "points",
            format!(
                "{} points in the first image but {} in the second",
                p1.len(),
                p2.len()
            ),
        ));
    }
    if p1.len() < least {
        return Err(Error::param(
            "points",
            format!(
                "{model} needs at least {least} point pairs here, got {}",
                p1.len()
            ),
        ));
    }
    if p1.iter().chain(p2).flatten().any(|v| !v.is_finite()) {
        return Err(Error::param("points", "a point is not a finite number"));
    }
    Ok(())
}

pub(crate) fn epipolar_err2(f: &DMat3, p1: [f64; 2], p2: [f64; 2]) -> f64 {
    let l2 = *f * DVec3::new(p1[0], p1[1], 1.0);
    let l1 = f.transpose() * DVec3::new(p2[0], p2[1], 1.0);
    let d2 = p2[0] * l2.x + p2[1] * l2.y + l2.z;
    let d1 = p1[0] * l1.x + p1[1] * l1.y + l1.z;
    let (n2, n1) = (l2.x * l2.x + l2.y * l2.y, l1.x * l1.x + l1.y * l1.y);
    if n1 == 0.0 || n2 == 0.0 {
        return f64::INFINITY;
    }
    (d1 * d1 / n1).max(d2 * d2 / n2)
}

/// The best model refitted by the 8-point algorithm on its inliers (twice: a refit may gain a
/// few), kept only while it loses none; with the final inlier mask.
pub(crate) fn refit(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    mut f: DMat3,
    t2: f64,
) -> (Fundamental, Vec<bool>) {
    let n = p1.len();
    let inliers_of = |f: &DMat3| -> Vec<bool> {
        (0..n)
            .map(|i| epipolar_err2(f, p1[i], p2[i]) <= t2)
            .collect()
    };
    let mut mask = inliers_of(&f);
    for _ in 0..2 {
        let s: Vec<[f64; 2]> = (0..n).filter(|&i| mask[i]).map(|i| p1[i]).collect();
        let d: Vec<[f64; 2]> = (0..n).filter(|&i| mask[i]).map(|i| p2[i]).collect();
        if s.len() < 8 {
            break;
        }
        let Some(r) = eight_point(&s, &d) else { break };
        let m = inliers_of(&r);
        if m.iter().filter(|&&b| b).count() < s.len() {
            break;
        }
        f = r;
        mask = m;
    }
    (rows(&scaled(f)), mask)
}

/// F scaled to F[2][2] = 1, or to unit Frobenius norm where F[2][2] is (nearly) zero.
fn scaled(f: DMat3) -> DMat3 {
    let z = f.z_axis.z;
    let norm = f.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt();
    if z.abs() > 1e-9 * norm {
        f * (1.0 / z)
    } else if norm > 0.0 {
        f * (1.0 / norm)
    } else {
        f
    }
}

/// The row of the linear system of a pair (normalised points): p2^T F p1 = 0 in F's entries.
fn equation(a: DVec3, b: DVec3) -> [f64; 9] {
    [
        b.x * a.x,
        b.x * a.y,
        b.x,
        b.y * a.x,
        b.y * a.y,
        b.y,
        a.x,
        a.y,
        1.0,
    ]
}

/// A^T W A of the pairs' equations after Hartley's normalisation (pair i's equation weighted
/// by `w[i]`), with the normalisations.
fn weighted_normal_equations(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    w: &[f64],
) -> ([[f64; 9]; 9], DMat3, DMat3) {
    let (t1, t2) = (normalizer(p1), normalizer(p2));
    let mut ata = [[0.0f64; 9]; 9];
    for ((a, b), &wi) in p1.iter().zip(p2).zip(w) {
        let r = equation(
            t1 * DVec3::new(a[0], a[1], 1.0),
            t2 * DVec3::new(b[0], b[1], 1.0),
        );
        for i in 0..9 {
            for j in 0..9 {
                ata[i][j] += wi * r[i] * r[j];
            }
        }
    }
    (ata, t1, t2)
}

fn matrix_of(f: &[f64; 9]) -> DMat3 {
    mat3(&[[f[0], f[1], f[2]], [f[3], f[4], f[5]], [f[6], f[7], f[8]]])
}

/// The eigenvalues of a symmetric 9x9 matrix in ascending order, with their eigenvectors.
fn ascending_eigen(ata: [[f64; 9]; 9]) -> Vec<(f64, [f64; 9])> {
    let (values, v) = jacobi(ata);
    let mut pairs: Vec<(f64, [f64; 9])> = (0..9)
        .map(|c| (values[c], std::array::from_fn(|r| v[r][c])))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}

/// The 7-point solutions of a sample (pixel coordinates), each scaled as the outputs are.
pub(crate) fn seven_point(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Vec<DMat3> {
    let (t1, t2) = (normalizer(p1), normalizer(p2));
    let rows: Vec<[f64; 9]> = p1
        .iter()
        .zip(p2)
        .map(|(a, b)| {
            equation(
                t1 * DVec3::new(a[0], a[1], 1.0),
                t2 * DVec3::new(b[0], b[1], 1.0),
            )
        })
        .collect();
    let basis = null_space(&rows);
    let [ref fa, ref fb] = basis[..] else {
        return Vec::new();
    };
    let (fa, fb) = (matrix_of(fa), matrix_of(fb));
    // det(a Fa + (1 - a) Fb) = det(Fb + a (Fa - Fb)), a cubic in a: its coefficients from
    // four values.
    let d = fa - fb;
    let det_at = |a: f64| (fb + d * a).determinant();
    let (v0, v1, vm, v2) = (det_at(0.0), det_at(1.0), det_at(-1.0), det_at(2.0));
    let c2 = (v1 + vm) / 2.0 - v0;
    let c3 = (v2 - v0 - 4.0 * c2 - (v1 - vm)) / 6.0;
    let c1 = (v1 - vm) / 2.0 - c3;
    cubic_roots(c3, c2, c1, v0)
        .into_iter()
        .filter_map(|a| {
            let f = t2.transpose() * (fb + d * a) * t1;
            let f = scaled(f);
            f.to_cols_array().iter().all(|v| v.is_finite()).then_some(f)
        })
        .collect()
}

/// The normalised 8-point algorithm: the least squares F of the pairs, made rank 2.
pub(crate) fn eight_point(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Option<DMat3> {
    weighted_eight_point(p1, p2, &vec![1.0; p1.len()])
}

/// The normalised 8-point algorithm with pair i's equation weighted by `w[i]` (MAGSAC++'s fit).
pub(crate) fn weighted_eight_point(p1: &[[f64; 2]], p2: &[[f64; 2]], w: &[f64]) -> Option<DMat3> {
    let (ata, t1, t2) = weighted_normal_equations(p1, p2, w);
    // The system must pin F down to one direction: the second least eigenvalue is not zero
    // (above 1e-12 of the largest). Inverse iteration converges only where it is well above
    // the least (by a factor of 17 with its shift of 1e-13 of the trace), which then holds;
    // otherwise Jacobi's eigenvalues decide.
    let f = match inverse_iteration(&ata) {
        Some(v) => matrix_of(&v),
        None => {
            let eigen = ascending_eigen(ata);
            if eigen[1].0.abs() <= 1e-12 * eigen[8].0.abs().max(f64::MIN_POSITIVE) {
                return None;
            }
            matrix_of(&eigen[0].1)
        }
    };
    let f = t2.transpose() * rank2(f) * t1;
    let f = scaled(f);
    f.to_cols_array().iter().all(|v| v.is_finite()).then_some(f)
}

/// The nearest matrix of rank 2 (Frobenius): F minus its least singular component,
/// F (I - v v^T) with v the eigenvector of F^T F's least eigenvalue.
fn rank2(f: DMat3) -> DMat3 {
    let ftf = f.transpose() * f;
    let a: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| ftf.col(c)[r]));
    let (values, vecs) = jacobi(a);
    let k = (0..3)
        .min_by(|&i, &j| values[i].total_cmp(&values[j]))
        .expect("three eigenvalues");
    let v = DVec3::new(vecs[0][k], vecs[1][k], vecs[2][k]);
    let fv = f * v;
    f - DMat3::from_cols(fv * v.x, fv * v.y, fv * v.z)
}

/// The real roots of c3 a^3 + c2 a^2 + c1 a + c0 (a quadratic or a line where the leading
/// coefficients vanish), as OpenCV's `solveCubic`.
pub(crate) fn cubic_roots(c3: f64, c2: f64, c1: f64, c0: f64) -> Vec<f64> {
    let scale = c3.abs().max(c2.abs()).max(c1.abs()).max(c0.abs());
    if scale == 0.0 || !scale.is_finite() {
        return Vec::new();
    }
    let (c3, c2, c1, c0) = (c3 / scale, c2 / scale, c1 / scale, c0 / scale);
    if c3.abs() < 1e-12 {
        if c2.abs() < 1e-12 {
            return if c1.abs() < 1e-12 {
                Vec::new()
            } else {
                vec![-c0 / c1]
            };
        }
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return Vec::new();
        }
        let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
        let q = if q == 0.0 { -0.5 * disc.sqrt() } else { q };
        let mut r = vec![q / c2];
        if q != 0.0 {
            r.push(c0 / q);
        }
        return r;
    }
    // x^3 + a x^2 + b x + c, depressed by x = t - a / 3: t^3 + p t + q.
    let (a, b, c) = (c2 / c3, c1 / c3, c0 / c3);
    let p = b - a * a / 3.0;
    let q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
    let shift = -a / 3.0;
    let disc = q * q / 4.0 + p * p * p / 27.0;
    let mut roots = if disc > 0.0 {
        let s = disc.sqrt();
        vec![(-q / 2.0 + s).cbrt() + (-q / 2.0 - s).cbrt() + shift]
    } else if p == 0.0 {
        vec![shift]
    } else {
        // Three real roots (two may coincide): the trigonometric form.
        let m = 2.0 * (-p / 3.0).sqrt();
        let arg = (3.0 * q / (p * m)).clamp(-1.0, 1.0);
        let theta = arg.acos() / 3.0;
        (0..3)
            .map(|k| m * (theta - 2.0 * std::f64::consts::PI * k as f64 / 3.0).cos() + shift)
            .collect()
    };
    // One Newton step each against the cubic's rounding.
    for r in &mut roots {
        let f = ((c3 * *r + c2) * *r + c1) * *r + c0;
        let df = (3.0 * c3 * *r + 2.0 * c2) * *r + c1;
        if df != 0.0 {
            *r -= f / df;
        }
    }
    roots
}

#[cfg(test)]
mod tests {
    use super::cubic_roots;

    #[test]
    fn cubic_roots_are_roots() {
        // (a - 1)(a + 2)(a - 3) = a^3 - 2a^2 - 5a + 6.
        let mut r = cubic_roots(1.0, -2.0, -5.0, 6.0);
        r.sort_by(f64::total_cmp);
        assert_eq!(r.len(), 3);
        for (got, want) in r.iter().zip([-2.0, 1.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{got} for {want}");
        }
        // One real root: (a - 2)(a^2 + 1) = a^3 - 2a^2 + a - 2.
        let r = cubic_roots(1.0, -2.0, 1.0, -2.0);
        assert_eq!(r.len(), 1);
        assert!((r[0] - 2.0).abs() < 1e-12);
        // A quadratic: 2(a - 1)(a - 4) with no cubic term.
        let mut r = cubic_roots(0.0, 2.0, -10.0, 8.0);
        r.sort_by(f64::total_cmp);
        assert!(
            (r[0] - 1.0).abs() < 1e-12 && (r[1] - 4.0).abs() < 1e-12,
            "{r:?}"
        );
    }
}
