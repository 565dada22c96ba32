//! Homographies from point correspondences: the normalised DLT (Hartley: both point sets
//! moved to their centroid and scaled to a mean distance of sqrt 2, the 2n x 9 system solved
//! for its least singular vector) and RANSAC over noisy matches (`cv2.findHomography(...,
//! RANSAC)`), on the host in f64: a homography is a 9x9 eigenproblem, too small for a GPU.

use glam::{DMat3, DVec3};

use super::lo::{Best, Pairs, Scored};
use super::magsac::{Dof, Magsac, Offer, Search, MAX_THRESHOLD_H};
use super::{mat3, rows};
use crate::error::{Error, Result};

/// RANSAC settings, with `cv2.findHomography`'s defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ransac {
    /// A pair is an inlier when its reprojection error is at most this, pixels.
    pub threshold: f64,
    /// Samples drawn at most.
    pub max_iters: u32,
    /// Stop when a sample of inliers only has been drawn with this probability.
    pub confidence: f64,
    /// Seed of the sampler (results are reproducible).
    pub seed: u64,
    /// LO-RANSAC (OpenCV's `USAC_DEFAULT`): every new best model locally optimised (an inner
    /// RANSAC of non-minimal samples of its inliers, each refined by iterated least squares,
    /// see `geometry/lo.rs`) before the search goes on. Off (the default): plain RANSAC, as
    /// `cv2.RANSAC`. Homographies, fundamental and essential matrices.
    pub local_optimization: bool,
    /// MAGSAC++ (OpenCV's `USAC_MAGSAC`, see `geometry/magsac.rs`): models ranked by a loss
    /// marginalised over noise scales up to the larger of four times `threshold` and OpenCV's
    /// maximum threshold (pixels: 7.5 for homographies, 2.5 for F, 2 for E; the threshold
    /// itself only counts inliers), each new best polished by sigma-consensus++ (weighted
    /// least squares, after LO-RANSAC's inner samples and iterated least squares). Takes
    /// precedence over `local_optimization`. The [`Gpu`](crate::Gpu) RANSACs sum the losses
    /// in their score kernels and polish on the host, as the twins do.
    pub magsac: bool,
}

impl Default for Ransac {
    fn default() -> Self {
        Ransac {
            threshold: 3.0,
            max_iters: 2000,
            confidence: 0.995,
            seed: 0x9e37_79b9_7f4a_7c15,
            local_optimization: false,
            magsac: false,
        }
    }
}

/// The homography H (row-major, H[2][2] = 1) with dst ~ H src, by the normalised DLT over all
/// pairs (least squares for more than four). Errors: fewer than four pairs, lengths that
/// differ, non-finite points, or points that are (nearly) collinear.
pub fn find_homography(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<[[f64; 3]; 3]> {
    check_pairs(src, dst)?;
    if collinear(src) || collinear(dst) {
        return Err(Error::param(
            "points",
            "the points are collinear (or nearly): they do not determine a homography",
        ));
    }
    let h = dlt(src, dst).ok_or_else(|| Error::param("points", "the points are degenerate"))?;
    Ok(rows(&h))
}

/// RANSAC: the homography with the most inliers among 4-pair samples (each new best locally
/// optimised where `params.local_optimization` asks), refitted by the DLT on its inliers;
/// returns it and which pairs are inliers. The CPU twin of
/// [`Gpu::find_homography_ransac`](crate::Gpu::find_homography_ransac).
pub fn find_homography_ransac(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    params: &Ransac,
) -> Result<([[f64; 3]; 3], Vec<bool>)> {
    check_ransac(src, dst, params)?;
    let n = src.len();
    let t2 = params.threshold * params.threshold;
    let count_of = |h: &DMat3| {
        (0..n)
            .filter(|&i| reproj_err2(h, src[i], dst[i]) <= t2)
            .count()
    };
    let mut draw = sampler::<4>(n, params.seed);
    let mut stop = Stopping::new(n, 4, params);
    let mut best = Best::new();
    let mut magsac = params.magsac.then(|| magsac_search(params));
    let mut drawn = 0u64;
    while stop.goes_on() {
        let idx = draw();
        drawn += 1;
        let Some((s, d)) = usable_sample(src, dst, &idx) else {
            continue;
        };
        let Some(h) = dlt(&s, &d) else { continue };
        if let Some(search) = &mut magsac {
            magsac_offer(
                src,
                dst,
                h,
                &mut stop,
                search,
                Offer {
                    seed: params.seed,
                    drawn,
                    cost: None,
                },
            );
        } else if stop.better(count_of(&h)) {
            best.found(h, &mut stop, params.local_optimization, |h| {
                local_optimisation(src, dst, h, t2, params.seed, drawn)
            });
        }
    }
    if let Some(search) = &magsac {
        return magsac_finish(src, dst, search);
    }
    let h = best.model.ok_or_else(all_degenerate)?;
    Ok(refit(src, dst, h, t2))
}

/// A MAGSAC++ search for homographies: transfer errors of two degrees of freedom, OpenCV's
/// largest threshold for them.
pub(crate) fn magsac_search(params: &Ransac) -> Search<DMat3> {
    Search::new(Magsac::new(params.threshold, MAX_THRESHOLD_H, Dof::Two))
}

/// The end of a MAGSAC++ search: its model refined by [`support_lm`], and the pairs within
/// the threshold.
pub(crate) fn magsac_finish(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    search: &Search<DMat3>,
) -> Result<([[f64; 3]; 3], Vec<bool>)> {
    let g = search.tables();
    let h = support_lm(src, dst, search.model().ok_or_else(all_degenerate)?, g);
    let mask = (0..src.len())
        .map(|i| reproj_err2(&h, src[i], dst[i]) <= g.t2)
        .collect();
    Ok((rows(&h), mask))
}

/// MAGSAC++'s last step: `h` refined by Levenberg-Marquardt on the reprojection errors of
/// its support, every pair whose loss is below the maximum (past it every pair costs the same,
/// an outlier's cost; a little inside the largest threshold), unweighted: the search has
/// found the model and its support, and for Gaussian noise the least-squares fit of the
/// geometric error over that support is the likelihood's optimum, where the marginalised
/// weights would discount the true pairs far from the model (on the noisy pairs of
/// `benches/ransac_accuracy.py` 0.46 against 0.57 px at 2 px of noise; kept only where it
/// lost no inlier at the threshold, 0.51 px: the count at one threshold is the noisy measure
/// MAGSAC++ avoids). `h` where it does not converge.
fn support_lm(src: &[[f64; 2]], dst: &[[f64; 2]], h: DMat3, g: &Magsac) -> DMat3 {
    let n = src.len();
    let idx: Vec<usize> = (0..n)
        .filter(|&i| g.loss(reproj_err2(&h, src[i], dst[i])) < 1.0)
        .collect();
    let z = h.z_axis.z;
    if idx.len() <= 4 || !z.is_finite() || z.abs() < 1e-300 {
        return h;
    }
    let h = h * (1.0 / z);
    reprojection_lm(src, dst, &idx, h).unwrap_or(h)
}

/// `h` (h22 = 1) refined by Levenberg-Marquardt on the reprojection errors |H src - dst| of
/// pairs `idx` (ten iterations), as `cv2.findHomography` refines; `None` where it does not
/// converge to a finite matrix.
fn reprojection_lm(src: &[[f64; 2]], dst: &[[f64; 2]], idx: &[usize], h: DMat3) -> Option<DMat3> {
    let x0: Vec<f64> = rows(&h).iter().flatten().take(8).copied().collect();
    let matrix = |x: &[f64]| mat3(&[[x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], 1.0]]);
    let residuals = |x: &[f64]| -> Vec<f64> {
        let m = matrix(x);
        idx.iter()
            .flat_map(|&i| {
                let v = m * DVec3::new(src[i][0], src[i][1], 1.0);
                let w = if v.z == 0.0 { f64::MIN_POSITIVE } else { v.z };
                [v.x / w - dst[i][0], v.y / w - dst[i][1]]
            })
            .collect()
    };
    let x = super::levenberg_marquardt(x0, residuals, 10)?;
    x.iter().all(|v| v.is_finite()).then(|| matrix(&x))
}

/// MAGSAC++'s step for a sample's homography `h`: scored by its loss and, where it is the
/// cheapest sample yet, polished by sigma-consensus++ with the weighted normalised DLT.
pub(crate) fn magsac_offer(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    h: DMat3,
    stop: &mut Stopping,
    search: &mut Search<DMat3>,
    offer: Offer,
) {
    let pairs = Pairs {
        p1: src,
        p2: dst,
        least: 4,
        minimal: 4,
    };
    let fit = |s: &[[f64; 2]], d: &[[f64; 2]], w: &[f64]| {
        if collinear(s) || collinear(d) {
            return None;
        }
        weighted_dlt(s, d, w)
    };
    pairs.offer(search, h, stop, fit, reproj_err2, offer);
}

/// LO-RANSAC's local optimisation of the best homography so far, `h`, found by the
/// `drawn`-th sample: the normalised DLT as the least-squares fit, the squared reprojection
/// error. The cheapest model by MSAC (`h` where none is cheaper), with its inliers.
pub(crate) fn local_optimisation(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    h: DMat3,
    t2: f64,
    seed: u64,
    drawn: u64,
) -> Scored<DMat3> {
    let pairs = Pairs {
        p1: src,
        p2: dst,
        least: 4,
        minimal: 4,
    };
    let fit = |s: &[[f64; 2]], d: &[[f64; 2]]| {
        if collinear(s) || collinear(d) {
            return None;
        }
        dlt(s, d)
    };
    pairs.optimise(fit, reproj_err2, h, t2, (seed, drawn))
}

/// The checks of both RANSACs: the pairs, the settings, and points that determine a homography.
pub(crate) fn check_ransac(src: &[[f64; 2]], dst: &[[f64; 2]], params: &Ransac) -> Result<()> {
    check_pairs(src, dst)?;
    let ok = params.threshold > 0.0 && params.confidence > 0.0 && params.confidence < 1.0;
    if !ok {
        return Err(Error::param(
            "ransac",
            "the threshold must be positive and the confidence in (0, 1)",
        ));
    }
    if collinear(src) || collinear(dst) {
        return Err(Error::param(
            "points",
            "the points are collinear (or nearly): they do not determine a homography",
        ));
    }
    Ok(())
}

pub(crate) fn all_degenerate() -> Error {
    Error::param(
        "points",
        "every sample of four pairs was degenerate (collinear points)",
    )
}

/// RANSAC's samples in drawing order: `K` distinct pair indices each (four for a homography,
/// seven for a fundamental matrix), from the seed (xorshift), so that a RANSAC and its twin
/// draw the same ones.
pub(crate) fn sampler<const K: usize>(n: usize, seed: u64) -> impl FnMut() -> [usize; K] {
    let mut rng = seed | 1;
    move || {
        let mut idx = [0usize; K];
        let mut k = 0;
        while k < K {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let c = (rng % n as u64) as usize;
            if !idx[..k].contains(&c) {
                idx[k] = c;
                k += 1;
            }
        }
        idx
    }
}

/// Points of a sample or a fit.
pub(crate) type Points = Vec<[f64; 2]>;

/// A sample's points, or `None` when three of them (source or destination) are collinear,
/// as OpenCV's `checkSubset` of both RANSACs.
pub(crate) fn usable_sample(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    idx: &[usize],
) -> Option<(Points, Points)> {
    let s: Vec<[f64; 2]> = idx.iter().map(|&i| src[i]).collect();
    let d: Vec<[f64; 2]> = idx.iter().map(|&i| dst[i]).collect();
    (!any_three_collinear(&s) && !any_three_collinear(&d)).then_some((s, d))
}

/// RANSAC's adaptive stopping, as OpenCV's: at most `max_iters` samples, fewer once the best
/// inlier share w makes a sample of inliers only likely (1 - w^m over the draws falls under
/// 1 - confidence, m the sample's size). The best is the first model with the most inliers.
pub(crate) struct Stopping {
    n: usize,
    sample: i32,
    confidence: f64,
    max_iters: u32,
    needed: f64,
    drawn: u32,
    best: Option<usize>,
}

impl Stopping {
    /// The stop of a RANSAC over `n` pairs whose samples have `sample` pairs.
    pub(crate) fn new(n: usize, sample: i32, params: &Ransac) -> Stopping {
        Stopping {
            n,
            sample,
            confidence: params.confidence,
            max_iters: params.max_iters,
            needed: f64::from(params.max_iters),
            drawn: 0,
            best: None,
        }
    }

    /// Whether another sample would be drawn.
    pub(crate) fn wants_more(&self) -> bool {
        f64::from(self.drawn) < self.needed && self.drawn < self.max_iters
    }

    /// Whether another sample is drawn (and counts it).
    pub(crate) fn goes_on(&mut self) -> bool {
        if self.wants_more() {
            self.drawn += 1;
            true
        } else {
            false
        }
    }

    /// Whether a sample with `count` inliers is the new best (and updates the stop).
    pub(crate) fn better(&mut self, count: usize) -> bool {
        if self.best.is_some_and(|b| count <= b) {
            return false;
        }
        self.best = Some(count);
        self.need_for(count);
        true
    }

    /// The samples needed where the best model has `count` inliers, without making `count`
    /// the bar that later samples must pass: LO-RANSAC stops on its optimised models'
    /// inliers, but keeps comparing samples with samples (an optimised model counts more
    /// inliers than any raw sample's, and were it the bar, no later sample would be
    /// optimised).
    pub(crate) fn need_for(&mut self, count: usize) {
        let w = count as f64 / self.n as f64;
        let p_fail = 1.0 - w.powi(self.sample);
        let needed = if p_fail <= 0.0 {
            0.0
        } else {
            ((1.0 - self.confidence).ln() / p_fail.ln()).ceil()
        };
        self.needed = self.needed.min(needed);
    }
}

/// The best sample's homography refitted by the DLT on its inliers (twice: the refit may
/// gain a few), then refined by Levenberg-Marquardt on the inliers' reprojection error
/// |H src - dst| (as `cv2.findHomography` refines), with the final inlier mask. Each step is
/// kept only where it loses no inlier.
pub(crate) fn refit(
    src: &[[f64; 2]],
    dst: &[[f64; 2]],
    mut h: DMat3,
    t2: f64,
) -> ([[f64; 3]; 3], Vec<bool>) {
    let n = src.len();
    let inliers_of = |h: &DMat3| -> Vec<bool> {
        (0..n)
            .map(|i| reproj_err2(h, src[i], dst[i]) <= t2)
            .collect()
    };
    let mut mask = inliers_of(&h);
    for _ in 0..2 {
        let s: Vec<[f64; 2]> = (0..n).filter(|&i| mask[i]).map(|i| src[i]).collect();
        let d: Vec<[f64; 2]> = (0..n).filter(|&i| mask[i]).map(|i| dst[i]).collect();
        if s.len() < 4 || collinear(&s) || collinear(&d) {
            break;
        }
        match dlt(&s, &d) {
            Some(r) => {
                let m = inliers_of(&r);
                if m.iter().filter(|&&b| b).count() < s.len() {
                    break;
                }
                h = r;
                mask = m;
            }
            None => break,
        }
    }
    let inl: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
    if inl.len() > 4 {
        if let Some(refined) = reprojection_lm(src, dst, &inl, h) {
            let m = inliers_of(&refined);
            if m.iter().filter(|&&b| b).count() >= inl.len() {
                h = refined;
                mask = m;
            }
        }
    }
    (rows(&h), mask)
}

/// Maps a point through a homography (row-major).
pub fn apply_homography(h: &[[f64; 3]; 3], p: [f64; 2]) -> [f64; 2] {
    let v = mat3(h) * DVec3::new(p[0], p[1], 1.0);
    [v.x / v.z, v.y / v.z]
}

fn reproj_err2(h: &DMat3, s: [f64; 2], d: [f64; 2]) -> f64 {
    let v = *h * DVec3::new(s[0], s[1], 1.0);
    if v.z == 0.0 {
        return f64::INFINITY;
    }
    let (x, y) = (v.x / v.z - d[0], v.y / v.z - d[1]);
    x * x + y * y
}

fn check_pairs(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<()> {
    if src.len() != dst.len() {
        return Err(Error::param(
            "points",
            format!(
                "{} source points but {} destination points",
                src.len(),
                dst.len()
            ),
        ));
    }
    if src.len() < 4 {
        return Err(Error::param(
            "points",
            format!(
                "a homography needs at least four point pairs, got {}",
                src.len()
            ),
        ));
    }
    if src.iter().chain(dst).flatten().any(|v| !v.is_finite()) {
        return Err(Error::param("points", "a point is not a finite number"));
    }
    Ok(())
}

/// Whether the points lie (nearly) on one line: the smaller principal axis of their spread
/// below 1e-6 of the larger.
pub(crate) fn collinear(p: &[[f64; 2]]) -> bool {
    let n = p.len() as f64;
    let (mx, my) = p
        .iter()
        .fold((0.0, 0.0), |a, q| (a.0 + q[0] / n, a.1 + q[1] / n));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for q in p {
        let (x, y) = (q[0] - mx, q[1] - my);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    let tr = sxx + syy;
    let disc = ((sxx - syy) * (sxx - syy) + 4.0 * sxy * sxy).sqrt();
    let (hi, lo) = ((tr + disc) / 2.0, (tr - disc) / 2.0);
    hi.is_nan() || hi <= 0.0 || lo <= 1e-12 * hi
}

pub(crate) fn any_three_collinear(p: &[[f64; 2]]) -> bool {
    let scale = p
        .iter()
        .flat_map(|q| p.iter().map(move |r| (q[0] - r[0]).hypot(q[1] - r[1])))
        .fold(0.0f64, f64::max);
    for a in 0..p.len() {
        for b in a + 1..p.len() {
            for c in b + 1..p.len() {
                let cross = (p[b][0] - p[a][0]) * (p[c][1] - p[a][1])
                    - (p[b][1] - p[a][1]) * (p[c][0] - p[a][0]);
                if cross.abs() <= 1e-9 * scale * scale {
                    return true;
                }
            }
        }
    }
    false
}

/// Hartley's normalisation: the similarity taking the points to centroid 0 and mean distance
/// sqrt 2.
pub(crate) fn normalizer(p: &[[f64; 2]]) -> DMat3 {
    let n = p.len() as f64;
    let (mx, my) = p
        .iter()
        .fold((0.0, 0.0), |a, q| (a.0 + q[0] / n, a.1 + q[1] / n));
    let mean = p
        .iter()
        .map(|q| ((q[0] - mx) * (q[0] - mx) + (q[1] - my) * (q[1] - my)).sqrt())
        .sum::<f64>()
        / n;
    let s = if mean > 0.0 {
        std::f64::consts::SQRT_2 / mean
    } else {
        1.0
    };
    mat3(&[[s, 0.0, -s * mx], [0.0, s, -s * my], [0.0, 0.0, 1.0]])
}

fn dlt(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Option<DMat3> {
    weighted_dlt(src, dst, &vec![1.0; src.len()])
}

/// The normalised DLT with each pair's two equations weighted by `w` (least squares of the
/// weighted residuals, MAGSAC++'s fit).
fn weighted_dlt(src: &[[f64; 2]], dst: &[[f64; 2]], w: &[f64]) -> Option<DMat3> {
    let (ts, td) = (normalizer(src), normalizer(dst));
    // A^T W A of the 2n x 9 system. A pair's rows are (-q, 0, u q) and (0, -q, v q) with
    // q = (x, y, 1), so its share is w [qq^T, 0, -u qq^T; 0, qq^T, -v qq^T; -u qq^T, -v qq^T,
    // (u^2 + v^2) qq^T]: four sums of the six distinct entries of qq^T, by 1, u, v and
    // u^2 + v^2, instead of 162 products a pair.
    let mut sums = [[0.0f64; 6]; 4];
    for ((s, d), &wi) in src.iter().zip(dst).zip(w) {
        let a = ts * DVec3::new(s[0], s[1], 1.0);
        let b = td * DVec3::new(d[0], d[1], 1.0);
        let (x, y, u, v) = (a.x, a.y, b.x, b.y);
        let qq = [x * x, x * y, x, y * y, y, 1.0];
        for (sum, f) in sums
            .iter_mut()
            .zip([wi, wi * u, wi * v, wi * (u * u + v * v)])
        {
            for (acc, e) in sum.iter_mut().zip(qq) {
                *acc += f * e;
            }
        }
    }
    let block = |k: usize, i: usize, j: usize| {
        const AT: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        sums[k][AT[i][j]]
    };
    let ata: [[f64; 9]; 9] = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let (br, bc, i, j) = (r / 3, c / 3, r % 3, c % 3);
            match (br, bc) {
                (0, 0) | (1, 1) => block(0, i, j),
                (0, 2) | (2, 0) => -block(1, i, j),
                (1, 2) | (2, 1) => -block(2, i, j),
                (2, 2) => block(3, i, j),
                _ => 0.0,
            }
        })
    });
    let h = smallest_eigenvector(ata);
    let hn = mat3(&[[h[0], h[1], h[2]], [h[3], h[4], h[5]], [h[6], h[7], h[8]]]);
    let m = td.inverse() * hn * ts;
    let z = m.z_axis.z;
    if !z.is_finite() || z.abs() < 1e-300 {
        return None;
    }
    let m = m * (1.0 / z);
    m.to_cols_array().iter().all(|v| v.is_finite()).then_some(m)
}

/// The eigenvector of the least eigenvalue of a symmetric positive semi-definite 9x9 matrix
/// (a normal-equations matrix): by inverse iteration on its Cholesky factor where that
/// converges (a clear gap below the second eigenvalue: a few solves, a tenth of Jacobi's
/// work), else by Jacobi rotations.
fn smallest_eigenvector(a: [[f64; 9]; 9]) -> [f64; 9] {
    if let Some(v) = inverse_iteration(&a) {
        return v;
    }
    let (values, v) = jacobi(a);
    let k = (0..9)
        .min_by(|&i, &j| values[i].total_cmp(&values[j]))
        .expect("nine eigenvalues");
    std::array::from_fn(|i| v[i][k])
}

/// Inverse iteration for the least eigenvector of a symmetric positive semi-definite 9x9
/// matrix, shifted by a trace's 1e-13 so that an exactly singular one factors; `None` where
/// it does not factor, converge in a few steps, or leave a residual above 1e-11 of the
/// trace (then the caller falls back to Jacobi).
pub(crate) fn inverse_iteration(a: &[[f64; 9]; 9]) -> Option<[f64; 9]> {
    let trace: f64 = (0..9).map(|i| a[i][i]).sum();
    if !(trace.is_finite() && trace > 0.0) {
        return None;
    }
    let shift = 1e-13 * trace;
    let mut l = [[0.0f64; 9]; 9];
    for i in 0..9 {
        for j in 0..=i {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(p, q)| p * q).sum();
            let s = a[i][j] + if i == j { shift } else { 0.0 } - dot;
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // A start with no symmetry that the eigenvector could be orthogonal to by design.
    let mut x: [f64; 9] = std::array::from_fn(|i| 1.0 + 0.1 * i as f64);
    let mut converged = false;
    for _ in 0..12 {
        let mut y = [0.0f64; 9];
        for i in 0..9 {
            let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
            y[i] = (x[i] - s) / l[i][i];
        }
        let mut z = [0.0f64; 9];
        for i in (0..9).rev() {
            let s: f64 = (i + 1..9).map(|k| l[k][i] * z[k]).sum();
            z[i] = (y[i] - s) / l[i][i];
        }
        let norm = z.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let z = z.map(|v| v / norm);
        let dot: f64 = z.iter().zip(&x).map(|(p, q)| p * q).sum();
        let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x = z;
        if (1.0 - dot.abs() / xn).abs() < 1e-15 {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let ax: [f64; 9] = std::array::from_fn(|i| (0..9).map(|k| a[i][k] * x[k]).sum());
    let lambda: f64 = ax.iter().zip(&x).map(|(p, q)| p * q).sum();
    let residual = ax
        .iter()
        .zip(&x)
        .map(|(p, q)| (p - lambda * q) * (p - lambda * q))
        .sum::<f64>()
        .sqrt();
    (residual <= 1e-11 * trace).then_some(x)
}

/// An orthonormal basis of the null space of `rows` (m < 9 equations in 9 unknowns, of full
/// rank m), 9 - m vectors: by Householder QR of the 9 x m transpose, the last columns of Q.
/// The minimal solvers' (7- and 5-point) null spaces, exact where the normal equations'
/// eigenvectors square the condition number, in a fiftieth of Jacobi's work.
pub(crate) fn null_space(rows: &[[f64; 9]]) -> Vec<[f64; 9]> {
    let m = rows.len().min(9);
    // Columns of the 9 x m matrix being reduced, and the reflections' unit vectors.
    let mut cols: Vec<[f64; 9]> = rows[..m].to_vec();
    let mut reflections: Vec<[f64; 9]> = Vec::with_capacity(m);
    for k in 0..m {
        let norm = cols[k][k..].iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut v = [0.0f64; 9];
        v[k..].copy_from_slice(&cols[k][k..]);
        v[k] += if cols[k][k] < 0.0 { -norm } else { norm };
        let vn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if vn == 0.0 || !vn.is_finite() {
            reflections.push([0.0; 9]);
            continue;
        }
        let v = v.map(|x| x / vn);
        for col in cols.iter_mut().skip(k) {
            let d: f64 = col.iter().zip(&v).map(|(a, b)| a * b).sum();
            for (c, vi) in col.iter_mut().zip(&v) {
                *c -= 2.0 * d * vi;
            }
        }
        reflections.push(v);
    }
    (m..9)
        .map(|j| {
            let mut e = [0.0f64; 9];
            e[j] = 1.0;
            for v in reflections.iter().rev() {
                let d: f64 = e.iter().zip(v).map(|(a, b)| a * b).sum();
                for (c, vi) in e.iter_mut().zip(v) {
                    *c -= 2.0 * d * vi;
                }
            }
            e
        })
        .collect()
}

/// The eigenvalues of a symmetric N x N matrix and its eigenvectors (as columns), by cyclic
/// Jacobi rotations.
pub(crate) fn jacobi<const N: usize>(mut a: [[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut v = [[0.0f64; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..100 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..N).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (rp, rq) = (a[p], a[q]);
                a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
                a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    (std::array::from_fn(|i| a[i][i]), v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A^T A of a 14 x 9 matrix of pseudo-random rows, its last column made `dependence` times
    /// the sum of the others plus `noise` (so the least eigenvalue is small or zero).
    fn normal_matrix(seed: u64, noise: f64) -> [[f64; 9]; 9] {
        let mut s = seed;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut ata = [[0.0; 9]; 9];
        for _ in 0..14 {
            let mut r: [f64; 9] = std::array::from_fn(|_| rnd());
            r[8] = r[..8].iter().sum::<f64>() * 0.3 + noise * rnd();
            for i in 0..9 {
                for j in 0..9 {
                    ata[i][j] += r[i] * r[j];
                }
            }
        }
        ata
    }

    #[test]
    fn null_space_is_orthonormal_and_annihilated() {
        let mut s = 9u64;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for m in [5, 7, 8] {
            let rows: Vec<[f64; 9]> = (0..m).map(|_| std::array::from_fn(|_| rnd())).collect();
            let basis = null_space(&rows);
            assert_eq!(basis.len(), 9 - m);
            for (i, v) in basis.iter().enumerate() {
                for r in &rows {
                    let d: f64 = r.iter().zip(v).map(|(a, b)| a * b).sum();
                    assert!(d.abs() < 1e-14, "m {m}: row . v = {d}");
                }
                for (j, w) in basis.iter().enumerate() {
                    let d: f64 = v.iter().zip(w).map(|(a, b)| a * b).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((d - want).abs() < 1e-14, "m {m}: v{i} . v{j} = {d}");
                }
            }
        }
    }

    #[test]
    fn inverse_iteration_finds_jacobis_least_eigenvector() {
        for (seed, noise) in [(1, 1e-3), (2, 1e-6), (3, 0.0), (4, 0.5)] {
            let a = normal_matrix(seed, noise);
            // With a clear gap the inverse iteration itself answers (not the fallback).
            assert!(
                noise > 0.1 || inverse_iteration(&a).is_some(),
                "seed {seed}"
            );
            let fast = smallest_eigenvector(a);
            let (values, v) = jacobi(a);
            let k = (0..9)
                .min_by(|&i, &j| values[i].total_cmp(&values[j]))
                .unwrap();
            let slow: [f64; 9] = std::array::from_fn(|i| v[i][k]);
            let dot: f64 = fast.iter().zip(&slow).map(|(p, q)| p * q).sum();
            // Unit vectors, equal up to sign: |dot| = 1 to 1e-10.
            assert!((dot.abs() - 1.0).abs() < 1e-10, "seed {seed}: {dot}");
            if noise == 0.0 {
                // Exactly singular: the null vector (0.3, .., 0.3, -1) up to scale.
                let r = fast[0] / 0.3;
                assert!((fast[8] + r).abs() < 1e-9, "{fast:?}");
            }
        }
    }
}
