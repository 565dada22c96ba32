//! LO-RANSAC's local optimisation (Chum, Matas and Kittler 2003; the LO+ of Lebeda, Matas and
//! Chum 2012), which OpenCV's `USAC_DEFAULT` also runs: each new best model of a RANSAC is
//! improved before the search goes on, by an inner RANSAC over its inliers with non-minimal
//! samples, each fit followed by iterated least squares at a threshold shrinking from
//! [`WIDEN`] times the RANSAC's down to it. Models are ranked by the truncated quadratic cost
//! (MSAC: each pair's squared error, at most the threshold's square), not the inlier count:
//! with noisy pairs the count favours models that take in outliers at the threshold's edge.
//! The improved model usually counts more inliers too, so the adaptive stop comes sooner. A
//! model family supplies its least-squares fit and its error; everything else is here.

use glam::DMat3;

use super::homography::Stopping;

/// Samples of the inner RANSAC.
const INNER_SAMPLES: usize = 10;
/// Least-squares rounds of one iterated fit, the threshold shrinking linearly.
const ROUNDS: usize = 4;
/// The first round's threshold, times the RANSAC's.
const WIDEN: f64 = 3.0;

/// A model family's part: its least-squares fit to pairs (`None` where they are degenerate)
/// and its squared error on pair `i`.
pub(crate) struct Family<'a, M> {
    pub pairs: usize,
    /// The least pairs a least-squares fit takes.
    pub least: usize,
    /// The RANSAC's minimal sample.
    pub minimal: usize,
    pub fit: &'a dyn Fn(&[usize]) -> Option<M>,
    pub err2: &'a dyn Fn(&M, usize) -> f64,
}

/// A model with its MSAC cost and inlier count at the RANSAC's threshold.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Scored<M> {
    pub model: M,
    pub cost: f64,
    pub count: usize,
}

impl<M: Copy> Family<'_, M> {
    fn inliers(&self, m: &M, t2: f64) -> Vec<usize> {
        (0..self.pairs)
            .filter(|&i| (self.err2)(m, i) <= t2)
            .collect()
    }

    /// `m` with its MSAC cost and inliers at `t2`.
    pub(crate) fn score(&self, m: M, t2: f64) -> Scored<M> {
        let (mut cost, mut count) = (0.0, 0);
        for i in 0..self.pairs {
            let e = (self.err2)(&m, i);
            if e <= t2 {
                cost += e;
                count += 1;
            } else {
                cost += t2;
            }
        }
        Scored {
            model: m,
            cost,
            count,
        }
    }

    /// Iterated least squares from `m`: each round refits on the pairs within the round's
    /// threshold of the last fit. The cheapest of them by `rank`, then `polish`ed.
    fn iterate(&self, m: M, t2: f64, rank: &Rank<'_, M>) -> Scored<M> {
        let mut best = (rank.cost)(m);
        let mut cur = m;
        for r in 0..ROUNDS {
            let k = WIDEN - (WIDEN - 1.0) * r as f64 / (ROUNDS - 1) as f64;
            let within = self.inliers(&cur, t2 * k * k);
            if within.len() < self.least {
                break;
            }
            let Some(next) = (self.fit)(&within) else {
                break;
            };
            cur = next;
            let s = (rank.cost)(cur);
            if s.cost < best.cost {
                best = s;
            }
        }
        (rank.polish)(best)
    }

    /// The local optimisation of `model`, the RANSAC's new best found by its `drawn`-th
    /// sample: the cheapest model found by MSAC at `t2` (`model` itself where nothing beats
    /// it). The seed and `drawn` drive the inner samples (the same pair, the same result).
    pub(crate) fn optimise(&self, model: M, t2: f64, seed: u64, drawn: u64) -> Scored<M> {
        let rank = Rank {
            cost: &|m| self.score(m, t2),
            polish: &|s| s,
        };
        self.optimise_by(model, t2, (seed, drawn), &rank)
    }

    /// [`Self::optimise`] with the models ranked and each round's best polished by `rank`
    /// (MAGSAC++ ranks by its loss and polishes by reweighted least squares); `t2` still picks
    /// the inliers that the inner samples and the rounds draw from.
    pub(crate) fn optimise_by(
        &self,
        model: M,
        t2: f64,
        (seed, drawn): (u64, u64),
        rank: &Rank<'_, M>,
    ) -> Scored<M> {
        let mut best = self.iterate(model, t2, rank);
        let inl = self.inliers(&model, t2);
        let size = (inl.len() / 2).min(7 * self.minimal);
        if size < self.least {
            return best;
        }
        let mut inner = InnerSamples::new(seed, drawn);
        for _ in 0..INNER_SAMPLES {
            let pick: Vec<usize> = inner.draw(inl.len(), size).map(|j| inl[j]).collect();
            let Some(fit) = (self.fit)(&pick) else {
                continue;
            };
            let s = self.iterate(fit, t2, rank);
            if s.cost < best.cost {
                best = s;
            }
        }
        best
    }
}

/// How a local optimisation ranks models (lower cost is better) and polishes the best of
/// each run of rounds.
pub(crate) struct Rank<'a, M> {
    pub cost: &'a dyn Fn(M) -> Scored<M>,
    pub polish: &'a dyn Fn(Scored<M>) -> Scored<M>,
}

/// The inner samples of a local optimisation: `size` distinct positions of `len` at a time,
/// uniformly (a partial Fisher-Yates shuffle), from the RANSAC's seed and the place in
/// drawing order of the sample being optimised (xorshift).
struct InnerSamples {
    rng: u64,
}

impl InnerSamples {
    fn new(seed: u64, drawn: u64) -> InnerSamples {
        InnerSamples {
            rng: (seed ^ drawn.wrapping_mul(0x9e37_79b9_7f4a_7c15)) | 1,
        }
    }

    /// `size` distinct positions in 0..len (`size <= len`).
    fn draw(&mut self, len: usize, size: usize) -> impl Iterator<Item = usize> {
        let mut pool: Vec<usize> = (0..len).collect();
        for j in 0..size {
            self.rng ^= self.rng << 13;
            self.rng ^= self.rng >> 7;
            self.rng ^= self.rng << 17;
            let k = j + (self.rng % (len - j) as u64) as usize;
            pool.swap(j, k);
        }
        pool.truncate(size);
        pool.into_iter()
    }
}

/// A model of point pairs (a homography, F, E): the pairs and the sizes its fits take.
pub(crate) struct Pairs<'a> {
    pub p1: &'a [[f64; 2]],
    pub p2: &'a [[f64; 2]],
    /// The least pairs a least-squares fit takes.
    pub least: usize,
    /// The RANSAC's minimal sample.
    pub minimal: usize,
}

impl Pairs<'_> {
    /// [`Family::optimise`] of `model` with `fit` (least squares over the given pairs) and
    /// `err2` (a pair's squared error).
    pub(crate) fn optimise(
        &self,
        fit: impl Fn(&[[f64; 2]], &[[f64; 2]]) -> Option<DMat3>,
        err2: impl Fn(&DMat3, [f64; 2], [f64; 2]) -> f64,
        model: DMat3,
        t2: f64,
        (seed, drawn): (u64, u64),
    ) -> Scored<DMat3> {
        let subset = |idx: &[usize]| -> Option<DMat3> {
            let a: Vec<[f64; 2]> = idx.iter().map(|&i| self.p1[i]).collect();
            let b: Vec<[f64; 2]> = idx.iter().map(|&i| self.p2[i]).collect();
            fit(&a, &b)
        };
        let error = |m: &DMat3, i: usize| err2(m, self.p1[i], self.p2[i]);
        let family = Family {
            pairs: self.p1.len(),
            least: self.least,
            minimal: self.minimal,
            fit: &subset,
            err2: &error,
        };
        family.optimise(model, t2, seed, drawn)
    }
}

/// The best model of a RANSAC so far: as plain RANSAC keeps it (the last sample model that
/// raised the inlier count) or as LO-RANSAC does (the locally optimised model of least MSAC
/// cost).
pub(crate) struct Best<M> {
    pub model: Option<M>,
    cost: f64,
}

impl<M: Copy> Best<M> {
    pub(crate) fn new() -> Best<M> {
        Best {
            model: None,
            cost: f64::INFINITY,
        }
    }

    /// `model` raised the samples' inlier count (`stop.better` said so): kept, or with `lo`
    /// its local optimisation (`optimise`) where that is cheaper than the best so far; the
    /// stop then comes as soon as the best optimised model's inliers allow.
    pub(crate) fn found(
        &mut self,
        model: M,
        stop: &mut Stopping,
        lo: bool,
        optimise: impl FnOnce(M) -> Scored<M>,
    ) {
        if !lo {
            self.model = Some(model);
            return;
        }
        let s = optimise(model);
        if s.cost < self.cost {
            self.cost = s.cost;
            self.model = Some(s.model);
            stop.need_for(s.count);
        }
    }
}
