//! MAGSAC++ (Barath, Noskova, Ivashechkin and Matas 2020), OpenCV's `USAC_MAGSAC`: models
//! are ranked by a loss marginalised over the noise scale instead of an inlier count at one
//! threshold, and each new best is polished by sigma-consensus++, iteratively reweighted least
//! squares with weights from the same marginalisation, after LO-RANSAC's inner samples and
//! shrinking-threshold least squares have brought a rough sample's model into its basin.
//!
//! The residuals of a pair are taken as chi-distributed with n degrees of freedom (as OpenCV:
//! 2 for a homography's transfer error in one image, 4 for F's and E's errors, which involve
//! both points), the noise scale uniform in (0, sigma_max] with sigma_max the largest
//! threshold divided by k, the 0.99 quantile of that distribution. With a = (n - 1) / 2,
//! x = r^2 / (2 sigma_max^2) and x_k = k^2 / 2, a pair's loss is
//!
//!   rho(r) = sigma_max^2 / 2 gamma(a, x) + r^2 / 4 (Gamma(a, x) - Gamma(a, x_k))   (r < k sigma_max)
//!
//! (lower and upper incomplete gamma functions, constants dropped), normalised by its largest
//! value so that a pair beyond the largest threshold costs 1, as any pair near it almost does;
//! its IRLS weight is Gamma(a, x) - Gamma(a, x_k), 0 beyond. Both are tabulated at
//! [`TABLE`] points over [0, r_max^2] and read with linear interpolation. The threshold of
//! the caller only counts inliers (the mask and the adaptive stop), as in OpenCV.

use glam::DMat3;

use super::homography::Stopping;
use super::lo::{Family, Pairs, Rank, Scored};

/// The degrees of freedom of a family's residual.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Dof {
    /// A point's transfer error in one image (homographies).
    Two,
    /// An error of both points (F and E).
    Four,
}

impl Dof {
    fn n(self) -> f64 {
        match self {
            Dof::Two => 2.0,
            Dof::Four => 4.0,
        }
    }

    /// sqrt of the chi-squared distribution's 0.99 quantile (2: -2 ln 0.01 exactly).
    fn k(self) -> f64 {
        match self {
            Dof::Two => (-2.0 * 0.01f64.ln()).sqrt(),
            Dof::Four => 3.643_721_2,
        }
    }
}
/// Table points over [0, r_max^2].
const TABLE: usize = 2048;
/// IRLS rounds of sigma-consensus++ at most.
const IRLS: usize = 10;
/// The largest threshold that the loss marginalises over is at least this many times the
/// caller's. OpenCV takes the larger of the caller's and a fixed maximum (below); on the
/// synthetic pairs of `benches/ransac_accuracy.py` the noise scales up to four times the
/// threshold rank and weigh best (three and five were each worse in some settings).
const SCALES: f64 = 4.0;
/// The largest threshold that the loss marginalises over, pixels, at least: OpenCV's maximum
/// thresholds for homographies, fundamental and essential matrices.
pub(crate) const MAX_THRESHOLD_H: f64 = 7.5;
pub(crate) const MAX_THRESHOLD_F: f64 = 2.5;
pub(crate) const MAX_THRESHOLD_E: f64 = 2.0;

/// The regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a): the
/// series of P for x < a + 1, Legendre's continued fraction (modified Lentz) otherwise.
fn upper_regularised(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefix = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..500 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * log_prefix.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        log_prefix.exp() * h
    }
}

/// ln Gamma(a) for a > 0 (Lanczos, g = 7, nine terms).
fn ln_gamma(a: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if a < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * a).sin()).ln() - ln_gamma(1.0 - a);
    }
    let a = a - 1.0;
    let mut s = G[0];
    for (i, g) in G.iter().enumerate().skip(1) {
        s += g / (a + i as f64);
    }
    let t = a + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (a + 0.5) * t.ln() - t + s.ln()
}

/// MAGSAC++'s loss and weights for one RANSAC: the caller's threshold (inliers) and the
/// largest threshold (the noise scales marginalised over), both squared, in the units of the
/// family's squared error.
pub(crate) struct Magsac {
    /// Squared threshold of an inlier.
    pub t2: f64,
    /// Squared largest threshold: beyond it a pair costs 1 and weighs 0.
    max2: f64,
    loss: Vec<f64>,
    weight: Vec<f64>,
}

impl Magsac {
    /// The tables for inliers within `threshold` and noise scales up to the largest threshold
    /// (the larger of `max_threshold` and [`SCALES`] x `threshold`) over k.
    pub(crate) fn new(threshold: f64, max_threshold: f64, dof: Dof) -> Magsac {
        let max_threshold = max_threshold.max(threshold * SCALES);
        let k = dof.k();
        let sigma = max_threshold / k;
        let (s2, a) = (sigma * sigma, (dof.n() - 1.0) / 2.0);
        let gamma_a = ln_gamma(a).exp();
        let upper = |x: f64| upper_regularised(a, x) * gamma_a;
        let upper_k = upper(k * k / 2.0);
        let max2 = max_threshold * max_threshold;
        let mut loss = Vec::with_capacity(TABLE + 1);
        let mut weight = Vec::with_capacity(TABLE + 1);
        for i in 0..=TABLE {
            let r2 = max2 * i as f64 / TABLE as f64;
            let x = r2 / (2.0 * s2);
            let up = upper(x);
            let lower = gamma_a - up;
            loss.push(s2 / 2.0 * lower + r2 / 4.0 * (up - upper_k));
            weight.push((up - upper_k).max(0.0));
        }
        // The loss rises to a maximum a little inside r_max and then falls slightly (as
        // OpenCV notes): normalised by that maximum and kept at 1 from there on.
        let top = loss.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        let mut reached = false;
        for l in &mut loss {
            reached |= *l >= top;
            *l = if reached { 1.0 } else { *l / top };
        }
        Magsac {
            t2: threshold * threshold,
            max2,
            loss,
            weight,
        }
    }

    fn lookup(&self, table: &[f64], r2: f64, beyond: f64) -> f64 {
        if r2.is_nan() || r2 >= self.max2 {
            return beyond;
        }
        let p = r2.max(0.0) / self.max2 * TABLE as f64;
        let i = (p as usize).min(TABLE - 1);
        let f = p - i as f64;
        table[i] + (table[i + 1] - table[i]) * f
    }

    /// The loss table in f32 (TABLE + 1 values over [0, max2]), for the GPU's score kernels.
    pub(crate) fn loss_table(&self) -> Vec<f32> {
        self.loss.iter().map(|&l| l as f32).collect()
    }

    /// The largest threshold squared.
    pub(crate) fn max2(&self) -> f64 {
        self.max2
    }

    /// A pair's loss at squared error `r2`, in [0, 1].
    pub(crate) fn loss(&self, r2: f64) -> f64 {
        self.lookup(&self.loss, r2, 1.0)
    }

    /// A pair's IRLS weight at squared error `r2` (0 beyond the largest threshold).
    pub(crate) fn weight(&self, r2: f64) -> f64 {
        self.lookup(&self.weight, r2, 0.0)
    }
}

/// A weighted least-squares fit to the given pairs with the given weights (`None` where they
/// are degenerate).
pub(crate) type WeightedFit<'a, M> = &'a dyn Fn(&[usize], &[f64]) -> Option<M>;

/// A model family's part in MAGSAC++: its weighted least-squares fit and its squared error on
/// pair `i`.
pub(crate) struct Weighted<'a, M> {
    pub pairs: usize,
    /// The least pairs a least-squares fit takes.
    pub least: usize,
    /// The RANSAC's minimal sample.
    pub minimal: usize,
    pub fit: WeightedFit<'a, M>,
    pub err2: &'a dyn Fn(&M, usize) -> f64,
}

impl<M: Copy> Weighted<'_, M> {
    /// `m` with its MAGSAC++ cost (the pairs' summed loss) and its inliers at the threshold.
    pub(crate) fn score(&self, m: M, g: &Magsac) -> Scored<M> {
        let (mut cost, mut count) = (0.0, 0);
        for i in 0..self.pairs {
            let e = (self.err2)(&m, i);
            cost += g.loss(e);
            count += usize::from(e <= g.t2);
        }
        Scored {
            model: m,
            cost,
            count,
        }
    }

    /// The pairs that `m` weighs (within the largest threshold) and their weights.
    fn weights(&self, m: &M, g: &Magsac) -> (Vec<usize>, Vec<f64>) {
        let (mut idx, mut w) = (Vec::new(), Vec::new());
        for i in 0..self.pairs {
            let wi = g.weight((self.err2)(m, i));
            if wi > 0.0 {
                idx.push(i);
                w.push(wi);
            }
        }
        (idx, w)
    }

    /// Iteratively reweighted least squares from `m`: each round refits with the weights of
    /// the last fit's residuals, while the cost falls. The cheapest model met.
    fn irls(&self, m: M, g: &Magsac) -> Scored<M> {
        let mut best = self.score(m, g);
        for _ in 0..IRLS {
            let (idx, w) = self.weights(&best.model, g);
            if idx.len() < self.least {
                break;
            }
            let Some(next) = (self.fit)(&idx, &w) else {
                break;
            };
            let s = self.score(next, g);
            if s.cost >= best.cost {
                break;
            }
            best = s;
        }
        best
    }

    /// sigma-consensus++ of `m`, the `drawn`-th sample's model, with LO-RANSAC's search
    /// around it (`lo.rs`: unweighted fits of inner samples of its inliers and rounds at a
    /// threshold shrinking to the caller's, which reach the model's basin from a rough
    /// sample), every model ranked by the MAGSAC++ cost and the best of each run of rounds
    /// settled by IRLS. The cheapest model met (`m` where none is cheaper).
    pub(crate) fn consensus(&self, m: M, g: &Magsac, seed: (u64, u64)) -> Scored<M> {
        let unweighted = |idx: &[usize]| (self.fit)(idx, &vec![1.0; idx.len()]);
        let family = Family {
            pairs: self.pairs,
            least: self.least,
            minimal: self.minimal,
            fit: &unweighted,
            err2: self.err2,
        };
        let rank = Rank {
            cost: &|m| self.score(m, g),
            polish: &|s: Scored<M>| self.irls(s.model, g),
        };
        family.optimise_by(m, g.t2, seed, &rank)
    }
}

/// A sample model offered to a [`Search`]: the RANSAC's seed and the sample's place in
/// drawing order (they drive the inner samples), and its cost where the GPU has summed it
/// (else the host does).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Offer {
    pub seed: u64,
    pub drawn: u64,
    pub cost: Option<f64>,
}

/// The search of a MAGSAC++ RANSAC: each sample model cheaper than every earlier sample's is
/// polished by sigma-consensus++, and the cheapest polished model is kept; the adaptive stop
/// follows its inliers at the caller's threshold.
pub(crate) struct Search<M> {
    tables: Magsac,
    sample_cost: f64,
    pub best: Option<Scored<M>>,
}

impl<M: Copy> Search<M> {
    pub(crate) fn new(tables: Magsac) -> Search<M> {
        Search {
            tables,
            sample_cost: f64::INFINITY,
            best: None,
        }
    }

    /// The loss and weights it ranks by.
    pub(crate) fn tables(&self) -> &Magsac {
        &self.tables
    }

    /// Offers a sample's model.
    pub(crate) fn offer(&mut self, m: M, stop: &mut Stopping, w: &Weighted<'_, M>, offer: Offer) {
        let g = &self.tables;
        let cost = offer.cost.unwrap_or_else(|| w.score(m, g).cost);
        if cost >= self.sample_cost {
            return;
        }
        self.sample_cost = cost;
        let p = w.consensus(m, g, (offer.seed, offer.drawn));
        if self.best.is_none_or(|b| p.cost < b.cost) {
            stop.need_for(p.count);
            self.best = Some(p);
        }
    }

    /// The model found (`None` where every sample was degenerate).
    pub(crate) fn model(&self) -> Option<M> {
        self.best.map(|b| b.model)
    }
}

impl Pairs<'_> {
    /// [`Search::offer`] of a sample's `model` with `fit` (weighted least squares over the
    /// given pairs) and `err2` (a pair's squared error).
    pub(crate) fn offer(
        &self,
        search: &mut Search<DMat3>,
        model: DMat3,
        stop: &mut Stopping,
        fit: impl Fn(&[[f64; 2]], &[[f64; 2]], &[f64]) -> Option<DMat3>,
        err2: impl Fn(&DMat3, [f64; 2], [f64; 2]) -> f64,
        offer: Offer,
    ) {
        let subset = |idx: &[usize], w: &[f64]| -> Option<DMat3> {
            let a: Vec<[f64; 2]> = idx.iter().map(|&i| self.p1[i]).collect();
            let b: Vec<[f64; 2]> = idx.iter().map(|&i| self.p2[i]).collect();
            fit(&a, &b, w)
        };
        let error = |m: &DMat3, i: usize| err2(m, self.p1[i], self.p2[i]);
        let family = Weighted {
            pairs: self.p1.len(),
            least: self.least,
            minimal: self.minimal,
            fit: &subset,
            err2: &error,
        };
        search.offer(model, stop, &family, offer);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn incomplete_gamma_matches_closed_forms() {
        // Q(1, x) = e^-x; Q(1/2, x) = erfc(sqrt x); Gamma(3/2, x) = sqrt(x) e^-x + sqrt(pi)/2
        // erfc(sqrt x), checked through Q(3/2, x) - Q(1/2, x) = sqrt(x) e^-x / Gamma(3/2).
        for &x in &[0.01, 0.3, 1.0, 2.5, 6.6, 15.0] {
            assert!(
                (upper_regularised(1.0, x) - (-x).exp()).abs() < 1e-12,
                "x {x}"
            );
            let gamma_15 = std::f64::consts::PI.sqrt() / 2.0;
            let d = upper_regularised(1.5, x) - upper_regularised(0.5, x);
            assert!(
                (d - x.sqrt() * (-x).exp() / gamma_15).abs() < 1e-12,
                "x {x}"
            );
        }
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn loss_rises_to_one_and_weights_fall_to_zero() {
        for (dof, max) in [(Dof::Two, MAX_THRESHOLD_H), (Dof::Four, MAX_THRESHOLD_F)] {
            let g = Magsac::new(0.5, max, dof);
            let max2 = max * max;
            assert_eq!(g.loss(0.0), 0.0);
            assert_eq!(g.loss(max2 * 1.01), 1.0);
            assert_eq!(g.weight(max2 * 1.01), 0.0);
            let mut last = (0.0, f64::INFINITY);
            for i in 1..100 {
                let r2 = max2 * 0.995 * f64::from(i) / 100.0;
                let (l, w) = (g.loss(r2), g.weight(r2));
                assert!(l >= last.0 && l <= 1.0, "{dof:?} loss at {r2}: {l}");
                assert!(w <= last.1 && w >= 0.0, "{dof:?} weight at {r2}: {w}");
                last = (l, w);
            }
            // Near 0 the loss grows as r^(n - 1) (gamma(a, x) ~ x^a / a dominates for n = 2:
            // like |r|; for n = 4 the r^2 terms do): twice the residual, 2 or 4 times the loss.
            let small = max2 / 1000.0;
            let ratio = g.loss(4.0 * small) / g.loss(small);
            let expect = if dof == Dof::Two { 2.0 } else { 4.0 };
            assert!((ratio - expect).abs() < 0.3, "{dof:?} ratio {ratio}");
        }
    }
}
