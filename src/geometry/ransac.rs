//! RANSAC on the GPU, for homographies ([`Gpu::find_homography_ransac`]) and fundamental
//! matrices ([`Gpu::find_fundamental_ransac`]): the hypotheses of a batch of samples solved
//! and scored in parallel (`geometry/ransac_hypotheses` or `geometry/fundamental_hypotheses`,
//! then `geometry/ransac_score` or `geometry/fundamental_score` with a workgroup per
//! hypothesis), one submission per batch. Essential matrices
//! ([`Gpu::find_essential_ransac`]) likewise on GPUs (`geometry/essential_hypotheses`: an
//! invocation per sample runs the 5-point algorithm's degree-10 root search in f32, then
//! `geometry/essential_score`); on CPU adapters the host solves the samples (in f64, faster
//! there than the kernel) and the GPU scores every model. The host draws the samples as the CPU twins
//! ([`find_homography_ransac`](super::find_homography_ransac),
//! [`find_fundamental_ransac`](super::find_fundamental_ransac)) do, rejects the degenerate
//! ones, replays the adaptive stopping over the scores in drawing order (so the best is the
//! one the sequential RANSAC would keep, up to f32 against f64 at the threshold), and refits
//! it on its inliers in f64. With MAGSAC++ (`Ransac::magsac`) the score kernels also sum each
//! model's loss (a table read a pair, a workgroup reduction), the replay picks the samples by
//! those sums and the host polishes them as the twins do (the same models up to the f32 sums).

use glam::DMat3;

use super::essential::{self, Essential};
use super::fundamental::{self, Fundamental};
use super::homography::{
    self, all_degenerate, check_ransac, local_optimisation, refit, sampler, usable_sample, Ransac,
    Stopping,
};
use super::lo::Best;
use super::magsac::{Offer, Search};
use std::sync::Arc;

use crate::error::Result;
use crate::gpu::{Gpu, KernelShape, Pipeline};
use crate::image::{GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// Marks a degenerate sample for the hypothesis kernel.
const SKIP: u32 = u32::MAX;
/// Workgroups per dispatch row.
const ROW_GROUPS: u32 = 65535;
/// Samples of the first batch; each later batch doubles.
const FIRST_BATCH: usize = 64;
/// Model slots per sample of `geometry/essential_hypotheses` (the 5-point algorithm's most).
const ESSENTIAL_MODELS: usize = 10;
/// The 5-point models' kernels.
const ESSENTIAL: ModelKind = ModelKind {
    solve: Kernel::EssentialHypotheses,
    score: Kernel::EssentialScore,
    per_sample: ESSENTIAL_MODELS as u32,
    values: 3,
    label: "ransac_essential",
};

impl Gpu {
    /// `cv2.findHomography(src, dst, RANSAC, threshold)` with the samples' hypotheses solved
    /// and scored on the GPU, in batches of 64, 128, 256... samples (one submission each)
    /// until the adaptive stop is reached: the homography (row-major, H[2][2] = 1) and which
    /// pairs are its inliers. With `params.local_optimization` (LO-RANSAC) each new best is
    /// locally optimised on the host as the twin does it. The same errors as the CPU twin.
    pub fn find_homography_ransac(
        &self,
        src: &[[f64; 2]],
        dst: &[[f64; 2]],
        params: &Ransac,
    ) -> Result<([[f64; 3]; 3], Vec<bool>)> {
        check_ransac(src, dst, params)?;
        let n = src.len();
        let mut draw = sampler::<4>(n, params.seed);
        let samples: Vec<[u32; 4]> = (0..params.max_iters.max(1))
            .map(|_| {
                let idx = draw();
                match usable_sample(src, dst, &idx) {
                    Some(_) => idx.map(|i| i as u32),
                    None => [SKIP; 4],
                }
            })
            .collect();
        let pairs_img = pairs_image(self, src, dst)?;
        let t2 = (params.threshold * params.threshold) as f32;
        // Batches of samples, each solved and scored in one submission, with the sequential
        // RANSAC's stop replayed over each batch's scores in drawing order: the first batch
        // is small (a few dozen samples often suffice), the later ones double.
        let mut stop = Stopping::new(n, 4, params);
        let t2d = params.threshold * params.threshold;
        let mut best = Best::new();
        let mut magsac = params.magsac.then(|| homography::magsac_search(params));
        let losses = LossTable::new(self, magsac.as_ref())?;
        let (mut start, mut batch) = (0usize, FIRST_BATCH);
        while start < samples.len() && stop.wants_more() {
            let end = (start + batch).min(samples.len());
            let words: Vec<[f32; 4]> = samples[start..end]
                .iter()
                .map(|s| s.map(f32::from_bits))
                .collect();
            let samples_img = GpuImage::<Rgba>::from_slice(self, words.len() as u32, 1, &words)?;
            let mut rec = self.recorder();
            let (hyp, counts, costs) =
                rec.ransac_homography_scores(&pairs_img, &samples_img, t2, &losses)?;
            rec.submit()?;
            let hyp = hyp.download(self)?;
            let counts = counts.download(self)?;
            // The losses are read back only where MAGSAC++ ranks by them.
            let costs = if magsac.is_some() {
                costs.download(self)?
            } else {
                Vec::new()
            };
            for k in 0..end - start {
                if !stop.goes_on() {
                    break;
                }
                if hyp[3 * k + 2][3] == 0.0 {
                    continue;
                }
                if let Some(search) = &mut magsac {
                    // The GPU's summed loss picks the samples; the host polishes them.
                    let h = hypothesis(hyp[3 * k], hyp[3 * k + 1], hyp[3 * k + 2]);
                    let offer = Offer {
                        seed: params.seed,
                        drawn: (start + k + 1) as u64,
                        cost: Some(f64::from(costs[k])),
                    };
                    homography::magsac_offer(src, dst, h, &mut stop, search, offer);
                } else if stop.better(counts[k].to_bits() as usize) {
                    let h = hypothesis(hyp[3 * k], hyp[3 * k + 1], hyp[3 * k + 2]);
                    // Locally optimised on the host, as the twin: the sample's place in
                    // drawing order seeds the inner samples.
                    let drawn = (start + k + 1) as u64;
                    best.found(h, &mut stop, params.local_optimization, |h| {
                        local_optimisation(src, dst, h, t2d, params.seed, drawn)
                    });
                }
            }
            start = end;
            batch *= 2;
        }
        if let Some(search) = &magsac {
            return homography::magsac_finish(src, dst, search);
        }
        let h = best.model.ok_or_else(all_degenerate)?;
        Ok(refit(src, dst, h, t2d))
    }
}

/// A model of the hypothesis kernels (three vec4s, row-major: m00 m01 m02 m10, m11 m12 m20
/// m21, m22 and its flag), as a matrix.
fn hypothesis(a: [f32; 4], b: [f32; 4], c: [f32; 4]) -> DMat3 {
    DMat3::from_cols_array(&[
        f64::from(a[0]),
        f64::from(a[3]),
        f64::from(b[2]),
        f64::from(a[1]),
        f64::from(b[0]),
        f64::from(b[3]),
        f64::from(a[2]),
        f64::from(b[1]),
        f64::from(c[0]),
    ])
}

impl Gpu {
    /// `cv2.findFundamentalMat(p1, p2, FM_RANSAC, threshold, confidence, maxIters)` with the
    /// samples' 7-point models solved and scored on the GPU, in batches of 64, 128, 256...
    /// samples (one submission each) until the adaptive stop is reached, then refitted on the
    /// host as the CPU twin [`find_fundamental_ransac`](super::find_fundamental_ransac) does
    /// (with `params.local_optimization`, each new best locally optimised on the host as the
    /// twin does it): F (row-major) and which pairs are its inliers. The same errors as the
    /// twin.
    pub fn find_fundamental_ransac(
        &self,
        p1: &[[f64; 2]],
        p2: &[[f64; 2]],
        params: &Ransac,
    ) -> Result<(Fundamental, Vec<bool>)> {
        fundamental::check_ransac(p1, p2, params)?;
        let n = p1.len();
        let mut draw = sampler::<7>(n, params.seed);
        let samples: Vec<[u32; 8]> = (0..params.max_iters.max(1))
            .map(|_| {
                let idx = draw();
                match usable_sample(p1, p2, &idx) {
                    Some(_) => std::array::from_fn(|k| idx.get(k).map_or(0, |&i| i as u32)),
                    None => [SKIP; 8],
                }
            })
            .collect();
        let pairs_img = pairs_image(self, p1, p2)?;
        let t2d = params.threshold * params.threshold;
        let t2 = t2d as f32;
        let mut stop = Stopping::new(n, 7, params);
        let mut best = Best::new();
        let mut magsac = params.magsac.then(|| fundamental::magsac_search(params));
        let losses = LossTable::new(self, magsac.as_ref())?;
        let (mut start, mut batch) = (0usize, FIRST_BATCH);
        while start < samples.len() && stop.wants_more() {
            let end = (start + batch).min(samples.len());
            let words: Vec<[f32; 4]> = samples[start..end]
                .iter()
                .flat_map(|s| [[s[0], s[1], s[2], s[3]], [s[4], s[5], s[6], s[7]]])
                .map(|w| w.map(f32::from_bits))
                .collect();
            let samples_img = GpuImage::<Rgba>::from_slice(self, words.len() as u32, 1, &words)?;
            let mut rec = self.recorder();
            let (hyp, counts, costs) =
                rec.ransac_fundamental_scores(&pairs_img, &samples_img, t2, &losses)?;
            rec.submit()?;
            let hyp = hyp.download(self)?;
            let counts = counts.download(self)?;
            // The losses are read back only where MAGSAC++ ranks by them.
            let costs = if magsac.is_some() {
                costs.download(self)?
            } else {
                Vec::new()
            };
            for k in 0..end - start {
                if !stop.goes_on() {
                    break;
                }
                for m in 3 * k..3 * k + 3 {
                    if hyp[3 * m + 2][3] == 0.0 {
                        continue;
                    }
                    let f = hypothesis(hyp[3 * m], hyp[3 * m + 1], hyp[3 * m + 2]);
                    let drawn = (start + k + 1) as u64;
                    if let Some(search) = &mut magsac {
                        let cost = Some(f64::from(costs[m]));
                        let offer = Offer {
                            seed: params.seed,
                            drawn,
                            cost,
                        };
                        fundamental::magsac_offer(p1, p2, f, &mut stop, search, offer);
                    } else if stop.better(counts[m].to_bits() as usize) {
                        best.found(f, &mut stop, params.local_optimization, |f| {
                            fundamental::local_optimisation(p1, p2, f, t2d, params.seed, drawn)
                        });
                    }
                }
            }
            start = end;
            batch *= 2;
        }
        if let Some(search) = &magsac {
            return fundamental::magsac_finish(p1, p2, search);
        }
        let f = best.model.ok_or_else(fundamental::all_degenerate)?;
        Ok(fundamental::refit(p1, p2, f, t2d))
    }
}

impl Gpu {
    /// [`essential_5point`](super::essential_5point) on the GPU (in f32, as
    /// [`Gpu::find_essential_ransac`] solves its samples): the essential matrices (row-major,
    /// unit Frobenius norm, up to ten) of five pairs of normalised points.
    pub fn essential_5point(&self, q1: &[[f64; 2]], q2: &[[f64; 2]]) -> Result<Vec<Essential>> {
        essential::check_five(q1, q2)?;
        let pairs_img = pairs_image(self, q1, q2)?;
        let words = [[0u32, 1, 2, 3], [4, 0, 0, 0]].map(|w| w.map(f32::from_bits));
        let samples_img = GpuImage::<Rgba>::from_slice(self, 2, 1, &words)?;
        let mut rec = self.recorder();
        let (hyp, solve) = rec.ransac_solve(&ESSENTIAL, &pairs_img, &samples_img, 1)?;
        rec.run(ESSENTIAL.label, &[solve]);
        rec.submit()?;
        let hyp = hyp.download(self)?;
        Ok(hyp
            .chunks(3)
            .filter(|m| m[2][3] != 0.0)
            .map(|m| super::rows(&hypothesis(m[0], m[1], m[2])))
            .collect())
    }

    /// `cv2.findEssentialMat(p1, p2, K, RANSAC, confidence, threshold, maxIters)` on the GPU:
    /// the host draws the samples as the CPU twin
    /// [`find_essential_ransac`](super::find_essential_ransac) does; in batches of 64, 128,
    /// 256... samples, the sample's up to ten 5-point models are solved and a workgroup per
    /// model counts its inliers (squared Sampson distance in coordinates through K^-1), one
    /// submission a batch; the adaptive stop is replayed over the counts in drawing order and
    /// the best model refined on its inliers on the host, as the twin does. On GPUs an
    /// invocation per sample solves (in f32, `geometry/essential_hypotheses`); on CPU adapters
    /// (lavapipe), where the whole RANSAC runs 12x slower with that kernel, the host solves as
    /// the twin and uploads the models. E (row-major) and which pairs are its inliers: the twin's
    /// up to f32 (solved on the GPU: the same samples' models to about 1e-4, and after the
    /// refinement the same E wherever the inliers are the same).
    pub fn find_essential_ransac(
        &self,
        p1: &[[f64; 2]],
        p2: &[[f64; 2]],
        k: &[[f64; 3]; 3],
        params: &Ransac,
    ) -> Result<(Essential, Vec<bool>)> {
        let (q1, q2, t2) = essential::prepare(p1, p2, k, params)?;
        let n = p1.len();
        let mut draw = sampler::<5>(n, params.seed);
        let pairs_img = pairs_image(self, &q1, &q2)?;
        let mut stop = Stopping::new(n, 5, params);
        let mut best = Best::new();
        let mut magsac = params.magsac.then(|| essential::magsac_search(k, params));
        let losses = LossTable::new(self, magsac.as_ref())?;
        let on_gpu = self.shape() != KernelShape::Cpu;
        let (mut drawn, mut batch) = (0usize, FIRST_BATCH);
        let max = params.max_iters.max(1) as usize;
        while drawn < max && stop.wants_more() {
            let take = batch.min(max - drawn);
            let samples: Vec<[usize; 5]> = (0..take).map(|_| draw()).collect();
            let per_sample = if on_gpu {
                self.essential_batch_on_gpu(&pairs_img, &samples, t2, &losses)?
            } else {
                self.essential_batch_on_host(&pairs_img, &q1, &q2, &samples, t2, &losses)?
            };
            for (s, models) in per_sample.iter().enumerate() {
                if !stop.goes_on() {
                    break;
                }
                let replayed = (drawn + s + 1) as u64;
                for &(model, count, cost) in models {
                    if let Some(search) = &mut magsac {
                        let offer = Offer {
                            seed: params.seed,
                            drawn: replayed,
                            cost: Some(f64::from(cost)),
                        };
                        essential::magsac_offer(&q1, &q2, model, &mut stop, search, offer);
                    } else if stop.better(count as usize) {
                        best.found(model, &mut stop, params.local_optimization, |e| {
                            essential::local_optimisation(&q1, &q2, e, t2, params.seed, replayed)
                        });
                    }
                }
            }
            drawn += take;
            batch *= 2;
        }
        let model = match &magsac {
            Some(search) => search.model(),
            None => best.model,
        };
        essential::finish(model, &q1, &q2, t2)
    }

    /// A batch of essential-matrix samples solved and scored on the GPU: per sample its
    /// models with their inlier counts and MAGSAC++ costs (0 without MAGSAC++).
    fn essential_batch_on_gpu(
        &self,
        pairs_img: &GpuImage<Rgba>,
        samples: &[[usize; 5]],
        t2: f64,
        losses: &LossTable,
    ) -> Result<Vec<Vec<(DMat3, u32, f32)>>> {
        let words: Vec<[f32; 4]> = samples
            .iter()
            .flat_map(|idx| {
                let w = |k: usize| idx[k] as u32;
                [[w(0), w(1), w(2), w(3)], [w(4), 0, 0, 0]]
            })
            .map(|w| w.map(f32::from_bits))
            .collect();
        let samples_img = GpuImage::<Rgba>::from_slice(self, words.len() as u32, 1, &words)?;
        let mut rec = self.recorder();
        let (hyp, counts, costs) =
            rec.ransac_essential_scores(pairs_img, &samples_img, t2 as f32, losses)?;
        rec.submit()?;
        let hyp = hyp.download(self)?;
        let counts = counts.download(self)?;
        let costs = losses.read(self, &costs)?;
        Ok((0..samples.len())
            .map(|s| {
                (ESSENTIAL_MODELS * s..ESSENTIAL_MODELS * (s + 1))
                    .filter(|&m| hyp[3 * m + 2][3] != 0.0)
                    .map(|m| {
                        let model = hypothesis(hyp[3 * m], hyp[3 * m + 1], hyp[3 * m + 2]);
                        (
                            model,
                            counts[m].to_bits(),
                            costs.get(m).copied().unwrap_or(0.0),
                        )
                    })
                    .collect()
            })
            .collect())
    }

    /// A batch of essential-matrix samples solved on the host (the twin's f64 models) and
    /// scored on the GPU, as [`Gpu::essential_batch_on_gpu`] returns them.
    fn essential_batch_on_host(
        &self,
        pairs_img: &GpuImage<Rgba>,
        q1: &[[f64; 2]],
        q2: &[[f64; 2]],
        samples: &[[usize; 5]],
        t2: f64,
        losses: &LossTable,
    ) -> Result<Vec<Vec<(DMat3, u32, f32)>>> {
        let solved: Vec<Vec<DMat3>> = samples
            .iter()
            .map(|idx| {
                let s: Vec<[f64; 2]> = idx.iter().map(|&i| q1[i]).collect();
                let d: Vec<[f64; 2]> = idx.iter().map(|&i| q2[i]).collect();
                essential::five_point(&s, &d)
            })
            .collect();
        let hyp: Vec<[f32; 4]> = solved
            .iter()
            .flatten()
            .flat_map(|m| {
                let e = m.transpose().to_cols_array().map(|v| v as f32);
                [
                    [e[0], e[1], e[2], e[3]],
                    [e[4], e[5], e[6], e[7]],
                    [e[8], 0.0, 0.0, 1.0],
                ]
            })
            .collect();
        let (counts, costs) = if hyp.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            let hyp = GpuImage::<Rgba>::from_slice(self, hyp.len() as u32, 1, &hyp)?;
            let mut rec = self.recorder();
            let (counts, costs) = rec.ransac_model_scores(
                Kernel::EssentialScore,
                "ransac_essential",
                pairs_img,
                &hyp,
                t2 as f32,
                losses,
            )?;
            rec.submit()?;
            (counts.download(self)?, losses.read(self, &costs)?)
        };
        let mut m = 0;
        Ok(solved
            .into_iter()
            .map(|models| {
                models
                    .into_iter()
                    .map(|model| {
                        let scored = (
                            model,
                            counts[m].to_bits(),
                            costs.get(m).copied().unwrap_or(0.0),
                        );
                        m += 1;
                        scored
                    })
                    .collect()
            })
            .collect())
    }
}

/// MAGSAC++'s loss table for the score kernels (two zeros and no losses without MAGSAC++).
pub(crate) struct LossTable {
    table: GpuImage<Gray>,
    max2: f32,
}

impl LossTable {
    /// The MAGSAC++ costs of `costs`, read back only where MAGSAC++ ranks by them (empty
    /// otherwise).
    fn read(&self, gpu: &Gpu, costs: &GpuImage<Gray>) -> Result<Vec<f32>> {
        if self.max2 > 0.0 {
            costs.download(gpu)
        } else {
            Ok(Vec::new())
        }
    }

    /// The table of a homography RANSAC with `params` (none unless `params.magsac`).
    pub(crate) fn homographies(gpu: &Gpu, params: &Ransac) -> Result<LossTable> {
        let search = params.magsac.then(|| homography::magsac_search(params));
        LossTable::new(gpu, search.as_ref())
    }

    fn new(gpu: &Gpu, search: Option<&Search<DMat3>>) -> Result<LossTable> {
        let (values, max2) = match search.map(Search::tables) {
            Some(g) => (g.loss_table(), g.max2() as f32),
            None => (vec![0.0; 2], 0.0),
        };
        let table = GpuImage::<Gray>::from_slice(gpu, values.len() as u32, 1, &values)?;
        Ok(LossTable { table, max2 })
    }
}

/// The pairs as one RGBA value each: (first x, y, second x, y).
fn pairs_image(gpu: &Gpu, p1: &[[f64; 2]], p2: &[[f64; 2]]) -> Result<GpuImage<Rgba>> {
    let pairs: Vec<[f32; 4]> = p1
        .iter()
        .zip(p2)
        .map(|(s, d)| [s[0] as f32, s[1] as f32, d[0] as f32, d[1] as f32])
        .collect();
    GpuImage::<Rgba>::from_slice(gpu, pairs.len() as u32, 1, &pairs)
}

/// A batch's models, their inlier counts (u32 bits) and their MAGSAC++ costs.
pub(crate) type Scores = (GpuImage<Rgba>, GpuImage<Gray>, GpuImage<Gray>);

/// What one RANSAC's kernels need: the solving and scoring kernels, the models a sample
/// gives and the RGBA values a model takes, and the label of the recorded operation.
/// One recorded dispatch: pipeline, bind group, workgroups.
type Dispatch = (Arc<Pipeline>, wgpu::BindGroup, [u32; 3]);

struct ModelKind {
    solve: Kernel,
    score: Kernel,
    per_sample: u32,
    values: u32,
    label: &'static str,
}

impl Recorder<'_> {
    /// The hypotheses and inlier counts of RANSAC samples: `pairs` holds (source x, y,
    /// destination x, y) per pair, `samples` four pair indices per sample (`u32::MAX` in the
    /// first: degenerate), as bits; `t2` is the threshold squared. Returns three RGBA values
    /// per sample (H row-major, h22 = 1, validity last), a count per sample (u32 bits) and
    /// its MAGSAC++ cost (0 where `losses` has none).
    pub(crate) fn ransac_homography_scores(
        &mut self,
        pairs: &GpuImage<Rgba>,
        samples: &GpuImage<Rgba>,
        t2: f32,
        losses: &LossTable,
    ) -> Result<Scores> {
        let kind = ModelKind {
            solve: Kernel::RansacHypotheses,
            score: Kernel::RansacScore,
            per_sample: 1,
            values: 3,
            label: "ransac_homography",
        };
        self.ransac_scores(&kind, pairs, samples, samples.width(), t2, losses)
    }

    /// The 7-point models and inlier counts of fundamental-matrix RANSAC samples: `pairs` as
    /// for homographies, `samples` seven pair indices per sample in two RGBA values
    /// (`u32::MAX` first: degenerate), as bits; `t2` is the threshold squared. Returns nine
    /// RGBA values per sample (three models of three: F row-major, validity last), a count
    /// per model (u32 bits) and its MAGSAC++ cost.
    pub(crate) fn ransac_fundamental_scores(
        &mut self,
        pairs: &GpuImage<Rgba>,
        samples: &GpuImage<Rgba>,
        t2: f32,
        losses: &LossTable,
    ) -> Result<Scores> {
        let kind = ModelKind {
            solve: Kernel::FundamentalHypotheses,
            score: Kernel::FundamentalScore,
            per_sample: 3,
            values: 3,
            label: "ransac_fundamental",
        };
        self.ransac_scores(&kind, pairs, samples, samples.width() / 2, t2, losses)
    }

    /// The 5-point models of essential matrices and their inlier counts: `pairs` holds (first
    /// x, y, second x, y) per pair through K^-1, `samples` two RGBA values (u32 bits) per
    /// sample of five pair indices, `t2` the threshold squared in those units. Returns
    /// [`ESSENTIAL_MODELS`] models of three RGBA values per sample (E row-major, then 0, 0,
    /// valid), a count per model (u32 bits) and its MAGSAC++ cost.
    fn ransac_essential_scores(
        &mut self,
        pairs: &GpuImage<Rgba>,
        samples: &GpuImage<Rgba>,
        t2: f32,
        losses: &LossTable,
    ) -> Result<Scores> {
        self.ransac_scores(&ESSENTIAL, pairs, samples, samples.width() / 2, t2, losses)
    }

    /// The inlier counts and MAGSAC++ costs of given models: `hyp` three RGBA values per
    /// model (row-major, then 0, 0, 1), scored by `kernel` (`geometry/*_score`).
    fn ransac_model_scores(
        &mut self,
        kernel: Kernel,
        label: &str,
        pairs: &GpuImage<Rgba>,
        hyp: &GpuImage<Rgba>,
        t2: f32,
        losses: &LossTable,
    ) -> Result<(GpuImage<Gray>, GpuImage<Gray>)> {
        let models = hyp.width() / 3;
        let counts = self.output::<Gray>(models, 1)?;
        let costs = self.output::<Gray>(models, 1)?;
        let score = (pairs, hyp, &counts, &costs);
        let score = self.score_dispatch(kernel, score, t2, losses)?;
        self.run(label, &[score]);
        Ok((counts, costs))
    }

    /// The dispatch of a scoring kernel (`geometry/*_score`, whose shared part is
    /// `shared/ransac_count.wgsl`): a workgroup per model of `hyp` (three RGBA values each),
    /// in rows of at most 65,535.
    fn score_dispatch(
        &mut self,
        kernel: Kernel,
        (pairs, hyp, counts, costs): (
            &GpuImage<Rgba>,
            &GpuImage<Rgba>,
            &GpuImage<Gray>,
            &GpuImage<Gray>,
        ),
        t2: f32,
        losses: &LossTable,
    ) -> Result<Dispatch> {
        let (n, models) = (pairs.width(), hyp.width() / 3);
        let score = self.gpu().pipeline(kernel, &Spec::plain())?;
        let row_groups = models.min(ROW_GROUPS);
        let intervals = losses.table.width() - 1;
        let words = [
            models,
            n,
            row_groups,
            t2.to_bits(),
            losses.max2.to_bits(),
            intervals,
            0,
            0,
        ];
        let uniform = self.uniform(bytemuck::cast_slice(&words));
        let bind = self.bind_group(
            &score,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                pairs.binding(),
                hyp.binding(),
                counts.binding(),
                losses.table.binding(),
                costs.binding(),
            ],
        );
        Ok((score, bind, [row_groups, models.div_ceil(row_groups), 1]))
    }

    /// Both RANSACs' recording: an invocation per sample solves its models, a workgroup per
    /// model counts its inliers.
    fn ransac_scores(
        &mut self,
        kind: &ModelKind,
        pairs: &GpuImage<Rgba>,
        samples: &GpuImage<Rgba>,
        count: u32,
        t2: f32,
        losses: &LossTable,
    ) -> Result<Scores> {
        let models = kind.per_sample * count;
        let (hyp, solve) = self.ransac_solve(kind, pairs, samples, count)?;
        let counts = self.output::<Gray>(models, 1)?;
        let costs = self.output::<Gray>(models, 1)?;
        let score = (pairs, &hyp, &counts, &costs);
        let score = self.score_dispatch(kind.score, score, t2, losses)?;
        self.run(kind.label, &[solve, score]);
        Ok((hyp, counts, costs))
    }

    /// The models buffer of `count` samples and the dispatch that solves them (an invocation
    /// per sample), for the caller to record.
    fn ransac_solve(
        &mut self,
        kind: &ModelKind,
        pairs: &GpuImage<Rgba>,
        samples: &GpuImage<Rgba>,
        count: u32,
    ) -> Result<(GpuImage<Rgba>, Dispatch)> {
        let hyp = self.output::<Rgba>(kind.values * kind.per_sample * count, 1)?;
        let solve = self.gpu().pipeline(kind.solve, &Spec::plain())?;
        let uniform = self.uniform(bytemuck::cast_slice(&[count, pairs.width(), 0, 0]));
        let bind = self.bind_group(
            &solve,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                pairs.binding(),
                samples.binding(),
                hyp.binding(),
            ],
        );
        Ok((hyp, (solve, bind, [count.div_ceil(64), 1, 1])))
    }
}
