//! Essential matrices of calibrated views, as `cv2.findEssentialMat` and `cv2.recoverPose`:
//! the 5-point algorithm (Nistér's constraints, solved by a hidden variable) inside RANSAC,
//! with OpenCV's Sampson error, and the decomposition into a rotation and a translation
//! direction by the points' cheirality. On the host in f64; [`Gpu::find_essential_ransac`]
//! (crate::Gpu::find_essential_ransac) scores the same models on the GPU.
//!
//! The 5-point solver: the five equations `q2^T E q1 = 0` (normalised points) leave
//! `E = x X + y Y + z Z + W`; `det E = 0` and `2 E E^T E - tr(E E^T) E = 0` are ten cubics in
//! (x, y, z). With z hidden they are `M(z) m = 0` for the ten monomials m of (x, y) up to
//! degree 3, so the solutions are the real roots of `det M(z)`, a polynomial of degree 10.
//! Homogenised along the half circle z = tan(theta) (no root is lost to a large z), the
//! determinant is a trigonometric polynomial of the even frequencies up to 10: 11 samples
//! give it exactly, and its roots are found as sign changes on it, refined by bisection; x
//! and y follow from M(z)'s null vector (elimination with complete pivoting). Roots closer than the sampling step (pi / 360) may merge: RANSAC then
//! misses one of a sample's up to ten models, not the answer.

use glam::{DMat3, DVec3};

use super::homography::{jacobi, null_space, sampler, Ransac, Stopping};
use super::lo::{Best, Pairs, Scored};
use super::magsac::{Dof, Magsac, Offer, Search, MAX_THRESHOLD_E};
use super::{mat3, rows};
use crate::error::{Error, Result};

/// An essential matrix, row-major.
pub type Essential = [[f64; 3]; 3];

/// Steps of the half circle searched for sign changes.
const STEPS: usize = 360;

impl Ransac {
    /// `cv2.findEssentialMat`'s defaults: 1 px (Sampson), confidence 0.999, 1,000 samples.
    pub fn essential() -> Ransac {
        Ransac {
            threshold: 1.0,
            max_iters: 1000,
            confidence: 0.999,
            ..Ransac::default()
        }
    }
}

/// A relative pose: x2 = R x1 + t for a point's coordinates in both cameras (t of unit
/// length: the scale is not known), as `cv2.recoverPose` returns it.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// The rotation, row-major.
    pub r: [[f64; 3]; 3],
    /// The translation direction.
    pub t: [f64; 3],
    /// Inliers of the input mask in front of both cameras.
    pub in_front: Vec<bool>,
}

/// The essential matrices of five pairs of normalised points (K^-1 applied; up to ten).
pub fn essential_5point(q1: &[[f64; 2]], q2: &[[f64; 2]]) -> Result<Vec<Essential>> {
    check_five(q1, q2)?;
    Ok(five_point(q1, q2).iter().map(rows).collect())
}

/// Five pairs of finite points, or an error that says what is wrong.
pub(super) fn check_five(q1: &[[f64; 2]], q2: &[[f64; 2]]) -> Result<()> {
    if q1.len() != 5 || q2.len() != 5 {
        return Err(Error::param(
            "points",
            format!(
                "the 5-point algorithm takes exactly five pairs, got {} and {}",
                q1.len(),
                q2.len()
            ),
        ));
    }
    if q1.iter().chain(q2).flatten().any(|v| !v.is_finite()) {
        return Err(Error::param("points", "a point is not a number"));
    }
    Ok(())
}

/// `cv2.findEssentialMat(p1, p2, K, RANSAC, confidence, threshold, maxIters)`: pixel points
/// of two views taken by one camera of intrinsic matrix `k` (row-major; undistorted points),
/// the essential matrix with the most inliers among the 5-point models of 5-pair samples
/// (each new best locally optimised where `params.local_optimization` asks: LO-RANSAC)
/// and which pairs are inliers (Sampson error, `params.threshold` in pixels,
/// divided by the mean focal length as OpenCV does). The best model is then refined on its
/// inliers (its pose adjusted by Levenberg-Marquardt on their Sampson errors), which OpenCV
/// does not do.
pub fn find_essential_ransac(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    k: &[[f64; 3]; 3],
    params: &Ransac,
) -> Result<(Essential, Vec<bool>)> {
    let (q1, q2, t2) = prepare(p1, p2, k, params)?;
    let n = p1.len();
    let mut draw = sampler::<5>(n, params.seed);
    let mut stop = Stopping::new(n, 5, params);
    let mut best = Best::new();
    let mut magsac = params.magsac.then(|| magsac_search(k, params));
    let mut drawn = 0u64;
    while stop.goes_on() {
        let idx = draw();
        drawn += 1;
        let s: Vec<[f64; 2]> = idx.iter().map(|&i| q1[i]).collect();
        let d: Vec<[f64; 2]> = idx.iter().map(|&i| q2[i]).collect();
        for e in five_point(&s, &d) {
            if let Some(search) = &mut magsac {
                magsac_offer(
                    &q1,
                    &q2,
                    e,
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
            let count = (0..n).filter(|&i| sampson2(&e, q1[i], q2[i]) <= t2).count();
            if stop.better(count) {
                best.found(e, &mut stop, params.local_optimization, |e| {
                    local_optimisation(&q1, &q2, e, t2, params.seed, drawn)
                });
            }
        }
    }
    let model = match &magsac {
        Some(search) => search.model(),
        None => best.model,
    };
    finish(model, &q1, &q2, t2)
}

/// A MAGSAC++ search for E: the thresholds divided by the mean focal length (OpenCV's largest
/// threshold for E, 2 px, capped at ten times the caller's). Its model is then refined as
/// RANSAC's is.
pub(super) fn magsac_search(k: &[[f64; 3]; 3], params: &Ransac) -> Search<DMat3> {
    let f = (k[0][0] + k[1][1]) / 2.0;
    let t = params.threshold / f;
    let max = (MAX_THRESHOLD_E.max(params.threshold) / f).min(10.0 * t);
    Search::new(Magsac::new(t, max, Dof::Four))
}

/// MAGSAC++'s step for a sample's E: scored by its loss and, where it is the cheapest sample
/// yet, polished by sigma-consensus++ with the weighted 8-point fit made essential.
pub(super) fn magsac_offer(
    q1: &[[f64; 2]],
    q2: &[[f64; 2]],
    e: DMat3,
    stop: &mut Stopping,
    search: &mut Search<DMat3>,
    offer: Offer,
) {
    let pairs = Pairs {
        p1: q1,
        p2: q2,
        least: 8,
        minimal: 5,
    };
    let fit = |a: &[[f64; 2]], b: &[[f64; 2]], w: &[f64]| {
        nearest_essential(super::fundamental::weighted_eight_point(a, b, w)?)
    };
    pairs.offer(search, e, stop, fit, sampson2, offer);
}

fn no_model() -> Error {
    Error::param(
        "points",
        "no sample of five pairs gave an essential matrix (degenerate points)",
    )
}

/// LO-RANSAC's local optimisation of the best E so far, `e`, found by the `drawn`-th sample
/// (points through K^-1): the 8-point fit of the pairs made essential (the nearest matrix
/// with two equal singular values and a zero one) as the least-squares fit, the squared
/// Sampson error. The cheapest model by MSAC (`e` where none is cheaper), with its inliers.
pub(super) fn local_optimisation(
    q1: &[[f64; 2]],
    q2: &[[f64; 2]],
    e: DMat3,
    t2: f64,
    seed: u64,
    drawn: u64,
) -> Scored<DMat3> {
    let pairs = Pairs {
        p1: q1,
        p2: q2,
        least: 8,
        minimal: 5,
    };
    let fit =
        |a: &[[f64; 2]], b: &[[f64; 2]]| nearest_essential(super::fundamental::eight_point(a, b)?);
    pairs.optimise(fit, sampson2, e, t2, (seed, drawn))
}

/// The essential matrix nearest `m` up to scale: with m = U diag(s1, s2, s3) V^T, U diag(1,
/// 1, 0) V^T, which is m (v1 v1^T / s1 + v2 v2^T / s2) (v the eigenvectors of m^T m).
fn nearest_essential(m: DMat3) -> Option<DMat3> {
    let mtm = m.transpose() * m;
    let (values, v) = jacobi(std::array::from_fn(|r| mtm.row(r).to_array()));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    let mut p = DMat3::ZERO;
    for &c in &order[..2] {
        let s = values[c].max(0.0).sqrt();
        if s.is_nan() || s <= 0.0 {
            return None;
        }
        let vc = DVec3::new(v[0][c], v[1][c], v[2][c]);
        p += DMat3::from_cols(vc * vc.x, vc * vc.y, vc * vc.z) * (1.0 / s);
    }
    let e = m * p;
    e.to_cols_array().iter().all(|x| x.is_finite()).then_some(e)
}

/// The points of both views through K^-1, and the threshold squared in those units.
pub(super) type Normalised = (Vec<[f64; 2]>, Vec<[f64; 2]>, f64);

/// What both RANSACs for E start from: the pairs and parameters checked, the points through
/// K^-1 and the threshold squared in those units (divided by the mean focal length, as
/// OpenCV does).
pub(super) fn prepare(
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    k: &[[f64; 3]; 3],
    params: &Ransac,
) -> Result<Normalised> {
    check_pairs(p1, p2)?;
    let ok = params.threshold > 0.0 && params.confidence > 0.0 && params.confidence < 1.0;
    if !ok {
        return Err(Error::param(
            "ransac",
            "the threshold must be positive and the confidence in (0, 1)",
        ));
    }
    let (q1, q2) = (normalised(p1, k)?, normalised(p2, k)?);
    let t = params.threshold / ((k[0][0] + k[1][1]) / 2.0);
    Ok((q1, q2, t * t))
}

/// Both RANSACs' end: the best model refined on its inliers, and the inliers.
pub(super) fn finish(
    best: Option<DMat3>,
    q1: &[[f64; 2]],
    q2: &[[f64; 2]],
    t2: f64,
) -> Result<(Essential, Vec<bool>)> {
    let e = best.ok_or_else(no_model)?;
    let e = refine(&e, q1, q2, t2).unwrap_or(e);
    let mask = (0..q1.len())
        .map(|i| sampson2(&e, q1[i], q2[i]) <= t2)
        .collect();
    Ok((rows(&e), mask))
}

/// The best model refined on its inliers: its pose (the decomposition that puts most of them
/// in front) adjusted by Levenberg-Marquardt on their Sampson errors, E = [t]x R with R
/// turned by a rotation vector and t moved in its tangent plane; kept where no inlier is lost.
fn refine(e: &DMat3, q1: &[[f64; 2]], q2: &[[f64; 2]], t2: f64) -> Option<DMat3> {
    let inl: Vec<usize> = (0..q1.len())
        .filter(|&i| sampson2(e, q1[i], q2[i]) <= t2)
        .collect();
    if inl.len() < 6 {
        return None;
    }
    let (ra, rb, t) = decompose(e).ok()?;
    let (r0, t0) = [(ra, t), (ra, -t), (rb, t), (rb, -t)]
        .into_iter()
        .max_by_key(|(r, t)| {
            inl.iter()
                .filter(|&&i| in_front(r, *t, q1[i], q2[i]))
                .count()
        })?;
    // Two directions orthogonal to t0.
    let helper = if t0.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let (b1, b2) = {
        let b1 = t0.cross(helper).normalize();
        (b1, t0.cross(b1))
    };
    let model = |x: &[f64]| -> DMat3 {
        let w = DVec3::new(x[0], x[1], x[2]);
        let angle = w.length();
        let r = if angle > 0.0 {
            DMat3::from_axis_angle(w / angle, angle) * r0
        } else {
            r0
        };
        let t = (t0 + b1 * x[3] + b2 * x[4]).normalize();
        let tx = DMat3::from_cols(
            DVec3::new(0.0, t.z, -t.y),
            DVec3::new(-t.z, 0.0, t.x),
            DVec3::new(t.y, -t.x, 0.0),
        );
        tx * r
    };
    let residuals = |x: &[f64]| -> Vec<f64> {
        let m = model(x);
        inl.iter()
            .map(|&i| {
                let d = sampson2(&m, q1[i], q2[i]);
                if d.is_finite() {
                    d.sqrt()
                } else {
                    1e3
                }
            })
            .collect()
    };
    let x = super::levenberg_marquardt(vec![0.0; 5], residuals, 20)?;
    let refined = model(&x);
    let kept = (0..q1.len())
        .filter(|&i| sampson2(&refined, q1[i], q2[i]) <= t2)
        .count();
    (kept >= inl.len()).then_some(refined)
}

/// `cv2.recoverPose(E, p1, p2, K, mask)`: of E's four decompositions (R, +-t), the one that
/// puts the most of the masked pairs in front of both cameras (triangulated, nearer than 50
/// units of the baseline, as OpenCV's distance threshold), with those pairs marked.
pub fn recover_pose(
    e: &Essential,
    p1: &[[f64; 2]],
    p2: &[[f64; 2]],
    k: &[[f64; 3]; 3],
    mask: Option<&[bool]>,
) -> Result<Pose> {
    check_pairs(p1, p2)?;
    if mask.is_some_and(|m| m.len() != p1.len()) {
        return Err(Error::param(
            "mask",
            "the mask needs one value per pair of points",
        ));
    }
    let (q1, q2) = (normalised(p1, k)?, normalised(p2, k)?);
    let (ra, rb, t) = decompose(&mat3(e))?;
    let mut best: Option<(usize, DMat3, DVec3, Vec<bool>)> = None;
    for (r, t) in [(ra, t), (ra, -t), (rb, t), (rb, -t)] {
        let front: Vec<bool> = (0..p1.len())
            .map(|i| mask.is_none_or(|m| m[i]) && in_front(&r, t, q1[i], q2[i]))
            .collect();
        let count = front.iter().filter(|&&b| b).count();
        if best.as_ref().is_none_or(|b| count > b.0) {
            best = Some((count, r, t, front));
        }
    }
    let (_, r, t, in_front) = best.expect("four candidates");
    Ok(Pose {
        r: rows(&r),
        t: t.to_array(),
        in_front,
    })
}

fn check_pairs(p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Result<()> {
    super::fundamental::check_point_pairs(p1, p2, 5, "an essential matrix")
}

/// The points through K^-1.
fn normalised(p: &[[f64; 2]], k: &[[f64; 3]; 3]) -> Result<Vec<[f64; 2]>> {
    let m = mat3(k);
    let det = m.determinant();
    if !det.is_finite() || det.abs() < 1e-12 || m.row(2) != DVec3::Z {
        return Err(Error::param(
            "cameraMatrix",
            "the camera matrix must be invertible with a last row of 0 0 1",
        ));
    }
    let inv = m.inverse();
    Ok(p.iter()
        .map(|q| {
            let v = inv * DVec3::new(q[0], q[1], 1.0);
            [v.x / v.z, v.y / v.z]
        })
        .collect())
}

/// OpenCV's error of a pair under E (`EMEstimatorCallback::computeError`): the squared
/// Sampson distance, in normalised coordinates.
fn sampson2(e: &DMat3, q1: [f64; 2], q2: [f64; 2]) -> f64 {
    let a = DVec3::new(q1[0], q1[1], 1.0);
    let b = DVec3::new(q2[0], q2[1], 1.0);
    let ea = *e * a;
    let eb = e.transpose() * b;
    let r = b.dot(ea);
    let d = ea.x * ea.x + ea.y * ea.y + eb.x * eb.x + eb.y * eb.y;
    if d == 0.0 {
        f64::INFINITY
    } else {
        r * r / d
    }
}

/// A polynomial of degree 3 at most in (x, y, z): coefficients by monomial index.
type Poly = [f64; 20];

/// The exponents of each monomial index, and the index of each exponent triple.
fn monomials() -> ([[usize; 3]; 20], [[[usize; 4]; 4]; 4]) {
    let mut exps = [[0usize; 3]; 20];
    let mut index = [[[usize::MAX; 4]; 4]; 4];
    let mut k = 0;
    for deg in 0..=3usize {
        for a in (0..=deg).rev() {
            for b in (0..=deg - a).rev() {
                let c = deg - a - b;
                exps[k] = [a, b, c];
                index[a][b][c] = k;
                k += 1;
            }
        }
    }
    (exps, index)
}

fn mul(p: &Poly, q: &Poly, exps: &[[usize; 3]; 20], index: &[[[usize; 4]; 4]; 4]) -> Poly {
    let mut out = [0.0; 20];
    for (i, &a) in p.iter().enumerate() {
        if a == 0.0 {
            continue;
        }
        for (j, &b) in q.iter().enumerate() {
            if b == 0.0 {
                continue;
            }
            let (ei, ej) = (exps[i], exps[j]);
            let e = [ei[0] + ej[0], ei[1] + ej[1], ei[2] + ej[2]];
            if e.iter().sum::<usize>() <= 3 {
                out[index[e[0]][e[1]][e[2]]] += a * b;
            }
        }
    }
    out
}

fn add(p: &Poly, q: &Poly, s: f64) -> Poly {
    std::array::from_fn(|i| p[i] + s * q[i])
}

/// The 5-point models of a sample (normalised points).
pub(super) fn five_point(q1: &[[f64; 2]], q2: &[[f64; 2]]) -> Vec<DMat3> {
    let rows: Vec<[f64; 9]> = q1
        .iter()
        .zip(q2)
        .map(|(a, b)| {
            [
                b[0] * a[0],
                b[0] * a[1],
                b[0],
                b[1] * a[0],
                b[1] * a[1],
                b[1],
                a[0],
                a[1],
                1.0,
            ]
        })
        .collect();
    // The four-dimensional null space of the five equations (orthonormal).
    let basis = null_space(&rows);
    if basis.len() != 4 {
        return Vec::new();
    }
    let (exps, index) = monomials();
    // E's entries as polynomials: x X + y Y + z Z + W.
    let entry = |k: usize| -> Poly {
        let mut p = [0.0; 20];
        p[index[1][0][0]] = basis[0][k];
        p[index[0][1][0]] = basis[1][k];
        p[index[0][0][1]] = basis[2][k];
        p[index[0][0][0]] = basis[3][k];
        p
    };
    let e: Vec<Poly> = (0..9).map(entry).collect();
    let at = |r: usize, c: usize| &e[3 * r + c];
    let m = |p: &Poly, q: &Poly| mul(p, q, &exps, &index);
    let mut eqs: Vec<Poly> = Vec::with_capacity(10);
    let minor = |a: (usize, usize), b: (usize, usize), c: (usize, usize), d: (usize, usize)| {
        add(
            &m(at(a.0, a.1), at(b.0, b.1)),
            &m(at(c.0, c.1), at(d.0, d.1)),
            -1.0,
        )
    };
    let det = add(
        &add(
            &m(at(0, 0), &minor((1, 1), (2, 2), (1, 2), (2, 1))),
            &m(at(0, 1), &minor((1, 0), (2, 2), (1, 2), (2, 0))),
            -1.0,
        ),
        &m(at(0, 2), &minor((1, 0), (2, 1), (1, 1), (2, 0))),
        1.0,
    );
    eqs.push(det);
    // E E^T, its trace, and 2 E E^T E - tr E.
    let mut eet = vec![[0.0; 20]; 9];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = [0.0; 20];
            for k in 0..3 {
                s = add(&s, &m(at(i, k), at(j, k)), 1.0);
            }
            eet[3 * i + j] = s;
        }
    }
    let tr = add(&add(&eet[0], &eet[4], 1.0), &eet[8], 1.0);
    for i in 0..3 {
        for j in 0..3 {
            let mut s = [0.0; 20];
            for k in 0..3 {
                s = add(&s, &m(&eet[3 * i + k], at(k, j)), 2.0);
            }
            eqs.push(add(&s, &m(&tr, at(i, j)), -1.0));
        }
    }
    // The hidden-variable matrix: columns the monomials of (x, y), entries polynomials in z,
    // homogenised with (s, c) = (sin, cos): column j scaled by c^(3 - its degree).
    let cols: [(usize, usize); 10] = [
        (3, 0),
        (2, 1),
        (1, 2),
        (0, 3),
        (2, 0),
        (1, 1),
        (0, 2),
        (1, 0),
        (0, 1),
        (0, 0),
    ];
    let hidden = |theta: f64| -> [[f64; 10]; 10] {
        let (s, c) = theta.sin_cos();
        std::array::from_fn(|r| {
            std::array::from_fn(|j| {
                let (a, b) = cols[j];
                let d = 3 - a - b;
                (0..=d)
                    .map(|k| eqs[r][index[a][b][k]] * s.powi(k as i32) * c.powi((d - k) as i32))
                    .sum()
            })
        })
    };
    // det(hidden(theta)) is homogeneous of degree 10 in (sin, cos) (the columns' degrees add
    // up to 10), so a trigonometric polynomial of the even frequencies 0, 2, .., 10: its 11
    // coefficients come exactly from 11 samples a period (pi) apart by a discrete Fourier
    // transform, and the roots are searched on it (a few dozen flops a value instead of a
    // 10x10 determinant).
    let samples: [f64; 11] =
        std::array::from_fn(|i| det10(hidden(i as f64 * std::f64::consts::PI / 11.0)));
    let mut cos_k = [0.0f64; 6];
    let mut sin_k = [0.0f64; 6];
    for (i, v) in samples.iter().enumerate() {
        for k in 0..6 {
            let (sn, cs) = (2.0 * k as f64 * i as f64 * std::f64::consts::PI / 11.0).sin_cos();
            cos_k[k] += v * cs;
            sin_k[k] += v * sn;
        }
    }
    let scale = |k: usize| if k == 0 { 1.0 / 11.0 } else { 2.0 / 11.0 };
    let det_at = |theta: f64| -> f64 {
        let (s2, c2) = (2.0 * theta).sin_cos();
        let (mut c, mut s) = (1.0, 0.0);
        let mut v = cos_k[0] * scale(0);
        for k in 1..6 {
            (c, s) = (c * c2 - s * s2, s * c2 + c * s2);
            v += scale(k) * (cos_k[k] * c + sin_k[k] * s);
        }
        v
    };
    let mut roots = Vec::new();
    let step = std::f64::consts::PI / STEPS as f64;
    let mut prev = (0.0, det_at(0.0));
    for k in 1..=STEPS {
        let th = k as f64 * step;
        let v = det_at(th);
        if prev.1 == 0.0 {
            roots.push(prev.0);
        } else if prev.1.signum() != v.signum() && v != 0.0 {
            let (mut lo, mut hi, mut flo) = (prev.0, th, prev.1);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let fm = det_at(mid);
                if fm.signum() == flo.signum() {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        prev = (th, v);
    }
    let mut models = Vec::new();
    for theta in roots {
        let (s, c) = theta.sin_cos();
        if c.abs() < 1e-9 {
            continue;
        }
        let Some(v) = null10(hidden(theta)) else {
            continue;
        };
        // v = D v~: x = v~_x / (c v~_1), y likewise, z = s / c.
        let (vx, vy, v1) = (v[7], v[8], v[9]);
        if v1.abs() < 1e-12 {
            continue;
        }
        let (x, y, z) = (vx / (c * v1), vy / (c * v1), s / c);
        let ev: [f64; 9] = std::array::from_fn(|i| {
            x * basis[0][i] + y * basis[1][i] + z * basis[2][i] + basis[3][i]
        });
        let em = mat3(&[
            [ev[0], ev[1], ev[2]],
            [ev[3], ev[4], ev[5]],
            [ev[6], ev[7], ev[8]],
        ]);
        let norm = ev.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm.is_finite() && norm > 0.0 {
            models.push(em * (1.0 / norm));
        }
    }
    models
}

/// The determinant of a 10x10 matrix (Gaussian elimination, partial pivoting).
fn det10(mut a: [[f64; 10]; 10]) -> f64 {
    let mut det = 1.0;
    for c in 0..10 {
        let p = (c..10)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("rows");
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            det = -det;
        }
        det *= a[c][c];
        let pivot = a[c];
        for row in a.iter_mut().skip(c + 1) {
            let f = row[c] / pivot[c];
            for (v, q) in row.iter_mut().zip(&pivot).skip(c) {
                *v -= f * q;
            }
        }
    }
    det
}

/// The null vector of a 10x10 matrix of rank 9 (Gaussian elimination with complete pivoting:
/// the last pivot is the one that vanishes; back substitution from it), unit length; `None`
/// where the matrix is of lower rank.
fn null10(mut a: [[f64; 10]; 10]) -> Option<[f64; 10]> {
    let mut col: [usize; 10] = std::array::from_fn(|i| i);
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    for k in 0..9 {
        let (mut pr, mut pc, mut best) = (k, k, -1.0);
        for (r, row) in a.iter().enumerate().skip(k) {
            for (c, v) in row.iter().enumerate().skip(k) {
                if v.abs() > best {
                    (pr, pc, best) = (r, c, v.abs());
                }
            }
        }
        if best <= 1e-14 * scale {
            return None;
        }
        a.swap(pr, k);
        if pc != k {
            for row in a.iter_mut() {
                row.swap(pc, k);
            }
            col.swap(pc, k);
        }
        let pivot = a[k];
        for row in a.iter_mut().skip(k + 1) {
            let f = row[k] / pivot[k];
            if f != 0.0 {
                for (x, p) in row[k..].iter_mut().zip(&pivot[k..]) {
                    *x -= f * p;
                }
            }
        }
    }
    // Unknown 9 (in pivot order) is free: 1; the others from the upper triangle.
    let mut y = [0.0f64; 10];
    y[9] = 1.0;
    for k in (0..9).rev() {
        let s: f64 = (k + 1..10).map(|c| a[k][c] * y[c]).sum();
        y[k] = -s / a[k][k];
    }
    let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut v = [0.0f64; 10];
    for (k, &c) in col.iter().enumerate() {
        v[c] = y[k] / norm;
    }
    Some(v)
}

/// E's two rotations and its translation direction (E = [t]x R up to scale): from the
/// eigenvectors of E^T E and E E^T, as the SVD E = U diag(1, 1, 0) V^T.
fn decompose(e: &DMat3) -> Result<(DMat3, DMat3, DVec3)> {
    let sym = |m: DMat3| -> [[f64; 3]; 3] { std::array::from_fn(|r| m.row(r).to_array()) };
    let (vals, vv) = jacobi(sym(e.transpose() * *e));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
    let col = |m: &[[f64; 3]; 3], k: usize| DVec3::new(m[0][k], m[1][k], m[2][k]);
    let (v0, v1) = (col(&vv, order[0]), col(&vv, order[1]));
    if vals[order[1]] <= 1e-12 * vals[order[0]] {
        return Err(Error::param(
            "E",
            "the matrix is not essential (its two larger singular values are not both positive)",
        ));
    }
    let v2 = v0.cross(v1);
    // U's columns: E v_i / sigma_i for the two larger, their cross product third.
    let u0 = (*e * v0).normalize();
    let u1 = (*e * v1).normalize();
    let u2 = u0.cross(u1);
    let u = DMat3::from_cols(u0, u1, u2);
    let v = DMat3::from_cols(v0, v1, v2);
    let w = DMat3::from_cols(DVec3::Y, -DVec3::X, DVec3::Z);
    let ra = u * w * v.transpose();
    let rb = u * w.transpose() * v.transpose();
    let fix = |r: DMat3| if r.determinant() < 0.0 { -r } else { r };
    Ok((fix(ra), fix(rb), u2))
}

/// Whether the pair triangulates in front of both cameras (camera 1 at the origin, camera 2
/// at x2 = R x1 + t), nearer than 50 baselines.
fn in_front(r: &DMat3, t: DVec3, q1: [f64; 2], q2: [f64; 2]) -> bool {
    // Midpoint triangulation: depths d1, d2 with d2 b = d1 R a + t in least squares.
    let a = *r * DVec3::new(q1[0], q1[1], 1.0);
    let b = DVec3::new(q2[0], q2[1], 1.0);
    // Solve [a, -b] [d1, d2]^T = -t.
    let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
    let (at, bt) = (a.dot(t), b.dot(t));
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-15 {
        return false;
    }
    let d1 = (-at * bb + ab * bt) / det;
    let d2 = (aa * bt - ab * at) / det;
    let far = 50.0;
    d1 > 0.0 && d2 > 0.0 && d1 < far && d2 < far
}
