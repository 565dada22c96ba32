//! Clustering and segmentation with OpenCV's semantics: `cv2.kmeans`, connected components
//! (`cv2.connectedComponentsWithStats`, [`Gpu::connected_components`]), and mean-shift
//! filtering and segmentation (`cv2.pyrMeanShiftFiltering`, [`Recorder::mean_shift`],
//! [`Gpu::mean_shift_segments`]).
//!
//! [`Gpu::kmeans`] runs OpenCV's algorithm: the attempts draw their initial centres from
//! OpenCV's generator (`cv::RNG`, seeded as `cv2.setRNGSeed(seed)` seeds it) by k-means++
//! (3 trials a centre) or uniformly in the data's bounding box; then Lloyd steps, each one
//! submission on the GPU (`cluster/kmeans_assign`: every sample's nearest centre and the
//! per-invocation sums of the clusters, `cluster/kmeans_reduce`: the sums added up), the host
//! dividing the sums into centres, refilling an empty cluster with the farthest sample of the
//! largest one, and stopping at the criteria; the last step measures the distances without
//! moving samples, and the attempt with the smallest compactness wins.
//!
//! The k-means++ draws scan the samples' distances in OpenCV's order on the host (a
//! cumulative search in f64 over every sample, once a trial), with the distances computed
//! there too.

mod components;
mod meanshift;

pub use components::{ComponentStats, Components};
pub use meanshift::MeanShift;

use crate::cv_rng::CvRng;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// How [`Gpu::kmeans`] picks each attempt's first centres (`cv2.KMEANS_*_CENTERS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KMeansInit {
    /// k-means++ (Arthur and Vassilvitskii 2007) with OpenCV's 3 trials a centre.
    PlusPlus,
    /// Uniformly in the data's bounding box, widened by 1 / dims on each side.
    Random,
}

/// Parameters of [`Gpu::kmeans`], as `cv2.kmeans(data, K, None, criteria, attempts, flags)`
/// after `cv2.setRNGSeed(seed)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KMeans {
    /// Clusters (at least 1, at most the samples).
    pub k: u32,
    /// Most Lloyd steps an attempt takes (`TERM_CRITERIA_MAX_ITER`; OpenCV keeps it within
    /// 2..=100), or `None` for 100.
    pub max_iter: Option<u32>,
    /// Stop when no centre moves farther than this (`TERM_CRITERIA_EPS`), or `None` for
    /// f32's epsilon.
    pub epsilon: Option<f64>,
    /// Attempts from different initial centres; the most compact wins.
    pub attempts: u32,
    /// Initial centres.
    pub init: KMeansInit,
    /// The generator's seed (`cv2.setRNGSeed`; 0 is OpenCV's default state), or the
    /// [`Clusters::rng_state`] of a previous run to continue its stream.
    pub seed: u64,
}

impl KMeans {
    /// `k` clusters, at most 10 steps or a centre shift of 1.0, 3 attempts, k-means++, seed
    /// 0.
    pub fn new(k: u32) -> KMeans {
        KMeans {
            k,
            max_iter: Some(10),
            epsilon: Some(1.0),
            attempts: 3,
            init: KMeansInit::PlusPlus,
            seed: 0,
        }
    }
}

/// What [`Gpu::kmeans`] returns, as cv2.kmeans's `(compactness, labels, centers)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Clusters {
    /// Sum over the samples of the squared distance to their centre.
    pub compactness: f64,
    /// Each sample's cluster.
    pub labels: Vec<u32>,
    /// The centres, `k` rows of `dims` values.
    pub centres: Vec<f32>,
    /// The generator's state after the run: as the seed of the next run, it continues
    /// OpenCV's stream (as consecutive cv2.kmeans calls draw from one `theRNG()`).
    pub rng_state: u64,
}

/// OpenCV's `normL2Sqr` of two short float vectors (in order, in f32).
fn dist2(a: &[f32], b: &[f32]) -> f32 {
    let mut d = 0.0f32;
    for (x, y) in a.iter().zip(b) {
        let t = x - y;
        d += t * t;
    }
    d
}

/// OpenCV's `generateCentersPP`: the first centre a uniformly drawn sample, each next the
/// best of 3 samples drawn with probability proportional to the squared distance to the
/// nearest centre so far.
fn centres_pp(data: &[f32], dims: usize, k: usize, rng: &mut CvRng) -> Vec<f32> {
    let n = data.len() / dims;
    let row = |i: usize| &data[i * dims..(i + 1) * dims];
    let mut picked = vec![(rng.next() as usize) % n];
    let mut dist: Vec<f32> = (0..n).map(|i| dist2(row(i), row(picked[0]))).collect();
    let mut sum0: f64 = dist.iter().map(|&d| f64::from(d)).sum();
    let mut trial = vec![0.0f32; n];
    for _ in 1..k {
        let (mut best_sum, mut best, mut best_dist) = (f64::MAX, None, Vec::new());
        for _ in 0..3 {
            let mut p = rng.unit_f64() * sum0;
            let mut ci = 0;
            while ci < n - 1 {
                p -= f64::from(dist[ci]);
                if p <= 0.0 {
                    break;
                }
                ci += 1;
            }
            let c = row(ci);
            // The distances over the host's cores, their sum in OpenCV's order.
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(8));
            let per = n.div_ceil(threads).max(1);
            std::thread::scope(|scope| {
                for (part, (t, d)) in trial.chunks_mut(per).zip(dist.chunks(per)).enumerate() {
                    scope.spawn(move || {
                        for (k, (t, &d)) in t.iter_mut().zip(d).enumerate() {
                            let i = part * per + k;
                            *t = dist2(&data[i * dims..(i + 1) * dims], c).min(d);
                        }
                    });
                }
            });
            let s: f64 = trial.iter().map(|&t| f64::from(t)).sum();
            if s < best_sum {
                best_sum = s;
                best = Some(ci);
                std::mem::swap(&mut best_dist, &mut trial);
                if trial.len() != n {
                    trial = vec![0.0; n];
                }
            }
        }
        picked.push(best.expect("a finite sum"));
        sum0 = best_sum;
        dist = best_dist;
    }
    picked.iter().flat_map(|&i| row(i).to_vec()).collect()
}

/// OpenCV's `generateRandomCenter` for every centre.
fn centres_random(data: &[f32], dims: usize, k: usize, rng: &mut CvRng) -> Vec<f32> {
    let mut lo = data[..dims].to_vec();
    let mut hi = lo.clone();
    for s in data.chunks(dims) {
        for j in 0..dims {
            lo[j] = lo[j].min(s[j]);
            hi[j] = hi[j].max(s[j]);
        }
    }
    let margin = 1.0 / dims as f32;
    let mut out = Vec::with_capacity(k * dims);
    for _ in 0..k {
        for j in 0..dims {
            let u = rng.unit_f32();
            out.push((u * (1.0 + margin * 2.0) - margin) * (hi[j] - lo[j]) + lo[j]);
        }
    }
    out
}

/// Samples an invocation of `cluster/kmeans_assign` takes, and the rows one reduction pass
/// adds up.
const CHUNK: u32 = 64;
const GROUP: u32 = 64;
/// Words of an invocation's sums the kernel has room for (its `ROOM`).
const ROOM: usize = 328;

/// The GPU's state of one k-means run: the samples, the labels, the partial sums.
struct Lloyd<'g> {
    gpu: &'g Gpu,
    n: u32,
    dims: u32,
    k: u32,
    data: GpuImage<Gray>,
    labels: GpuImage<Gray>,
}

/// A buffer of at least `n` words (rows of 4096).
fn words(gpu: &Gpu, n: u32) -> Result<GpuImage<Gray>> {
    GpuImage::<Gray>::new(gpu, n.clamp(1, 4096), n.div_ceil(4096).max(1))
}

/// A recording's scratch buffer of at least `n` words.
fn scratch(rec: &mut Recorder<'_>, n: u32) -> Result<GpuImage<Gray>> {
    rec.output::<Gray>(n.clamp(1, 4096), n.div_ceil(4096).max(1))
}

fn upload(gpu: &Gpu, values: &[f32]) -> Result<GpuImage<Gray>> {
    let n = values.len() as u32;
    let (w, h) = (n.clamp(1, 4096), n.div_ceil(4096).max(1));
    let mut padded = values.to_vec();
    padded.resize((w * h) as usize, 0.0);
    GpuImage::<Gray>::from_slice(gpu, w, h, &padded)
}

impl Lloyd<'_> {
    /// One step with `centres`: the labels assigned (or kept), then the clusters' sums, the
    /// counts and the sum of the distances.
    fn step(&self, centres: &[f32], keep: bool) -> Result<(Vec<f32>, Vec<f32>, f64)> {
        let gpu = self.gpu;
        let (n, dims, k) = (self.n, self.dims, self.k);
        let stride = k * (dims + 1) + 1;
        let rows = n.div_ceil(CHUNK);
        let c = upload(gpu, centres)?;
        let mut rec = gpu.recorder();
        let partial = scratch(&mut rec, rows * stride)?;
        let pipe = gpu.pipeline(Kernel::KmeansAssign, &assign_spec(dims))?;
        let words: [u32; 8] = [n, dims, k, u32::from(keep), CHUNK, stride, 0, 0];
        let u = rec.uniform(bytemuck::cast_slice(&words));
        let bind = rec.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                self.data.binding(),
                c.binding(),
                self.labels.binding(),
                partial.binding(),
            ],
        );
        rec.run_looped(
            "kmeans_assign",
            &[(pipe, bind, [rows.div_ceil(64), 1, 1])],
            u64::from(CHUNK * k * dims),
            None,
        );
        let pipe = gpu.pipeline(Kernel::KmeansReduce, &Spec::plain())?;
        let (mut from, mut left) = (partial, rows);
        while left > 1 {
            let out_rows = left.div_ceil(GROUP);
            let to = scratch(&mut rec, out_rows * stride)?;
            let u = rec.uniform(bytemuck::cast_slice(&[left, stride, GROUP, 0]));
            let bind = rec.bind_group(
                &pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    from.binding(),
                    to.binding(),
                ],
            );
            rec.run(
                "kmeans_reduce",
                &[(pipe.clone(), bind, [stride.div_ceil(64), out_rows, 1])],
            );
            from = to;
            left = out_rows;
        }
        rec.submit()?;
        let total = from.download_prefix(gpu, u64::from(stride))?;
        let kd = (k * dims) as usize;
        Ok((
            total[..kd].to_vec(),
            total[kd..kd + k as usize].to_vec(),
            f64::from(total[kd + k as usize]),
        ))
    }
}

impl Gpu {
    /// k-means of `data` (samples of `dims` values, row after row), as `cv2.setRNGSeed(seed);
    /// cv2.kmeans(data, k, None, criteria, attempts, flags)`: the most compact attempt's
    /// compactness, labels and centres.
    pub fn kmeans(&self, data: &[f32], dims: usize, params: &KMeans) -> Result<Clusters> {
        if dims == 0 || data.is_empty() || !data.len().is_multiple_of(dims) {
            return Err(Error::param(
                "samples",
                format!(
                    "k-means needs samples of {dims} values: got {} values",
                    data.len()
                ),
            ));
        }
        if dims > 16 {
            return Err(Error::param(
                "samples",
                format!("k-means takes samples of up to 16 values, got {dims}"),
            ));
        }
        let n = data.len() / dims;
        let k = params.k as usize;
        if k == 0 || k > n {
            return Err(Error::param(
                "k",
                format!("k-means of {n} samples takes 1 to {n} clusters, got {k}"),
            ));
        }
        if k * (dims + 1) + 1 > ROOM {
            return Err(Error::param(
                "k",
                format!(
                    "k-means takes k x (dims + 1) up to {}, got {k} clusters of {dims} values",
                    ROOM - 1
                ),
            ));
        }
        if n > 1 << 24 {
            return Err(Error::param(
                "samples",
                format!("k-means takes up to 16,777,216 samples, got {n}"),
            ));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::param(
                "samples",
                "k-means samples must be finite numbers",
            ));
        }
        // OpenCV's criteria.
        let eps = params
            .epsilon
            .map_or(f64::from(f32::EPSILON), |e| e.max(0.0));
        let eps2 = eps * eps;
        let mut max_iter = params.max_iter.map_or(100, |m| m.clamp(2, 100));
        let mut attempts = params.attempts.max(1);
        if k == 1 {
            attempts = 1;
            max_iter = 2;
        }
        let lloyd = Lloyd {
            gpu: self,
            n: n as u32,
            dims: dims as u32,
            k: k as u32,
            data: upload(self, data)?,
            labels: words(self, n as u32)?,
        };
        let mut rng = CvRng::new(params.seed);
        let mut best: Option<Clusters> = None;
        for _ in 0..attempts {
            let mut centres = match params.init {
                KMeansInit::PlusPlus => centres_pp(data, dims, k, &mut rng),
                KMeansInit::Random => centres_random(data, dims, k, &mut rng),
            };
            // OpenCV's step 0 assigns the labels to the initial centres; each later step
            // moves the centres to their clusters' means, then stops or assigns again.
            let (mut sums, mut counts, _) = lloyd.step(&centres, false)?;
            let mut iter = 1;
            let compactness = loop {
                let old = centres.clone();
                refill_empty(&lloyd, data, dims, &mut sums, &mut counts)?;
                let mut shift = 0.0f64;
                for c in 0..k {
                    let scale = 1.0 / counts[c];
                    for j in 0..dims {
                        centres[c * dims + j] = sums[c * dims + j] * scale;
                    }
                    let mut d = 0.0f64;
                    for j in 0..dims {
                        let t = f64::from(centres[c * dims + j] - old[c * dims + j]);
                        d += t * t;
                    }
                    shift = shift.max(d);
                }
                iter += 1;
                if iter == max_iter || shift <= eps2 {
                    // The last pass keeps the labels (no empty clusters made).
                    break lloyd.step(&centres, true)?.2;
                }
                let next = lloyd.step(&centres, false)?;
                sums = next.0;
                counts = next.1;
            };
            if best.as_ref().is_none_or(|b| compactness < b.compactness) {
                let labels = lloyd
                    .labels
                    .download(self)?
                    .into_iter()
                    .take(n)
                    .map(f32::to_bits)
                    .collect();
                best = Some(Clusters {
                    compactness,
                    labels,
                    centres: centres.clone(),
                    rng_state: 0,
                });
            }
        }
        let mut best = best.expect("at least one attempt");
        best.rng_state = rng.0;
        Ok(best)
    }
}

/// OpenCV's rule for a cluster left empty: the farthest sample of the largest cluster (from
/// that cluster's mean) moves to it; the labels on the GPU are updated.
fn refill_empty(
    lloyd: &Lloyd<'_>,
    data: &[f32],
    dims: usize,
    sums: &mut [f32],
    counts: &mut [f32],
) -> Result<()> {
    if counts.iter().all(|&c| c != 0.0) {
        return Ok(());
    }
    let gpu = lloyd.gpu;
    let n = lloyd.n as usize;
    let mut labels: Vec<u32> = lloyd
        .labels
        .download(gpu)?
        .into_iter()
        .take(n)
        .map(f32::to_bits)
        .collect();
    let k = counts.len();
    for empty in 0..k {
        if counts[empty] != 0.0 {
            continue;
        }
        let mut big = 0;
        for c in 1..k {
            if counts[big] < counts[c] {
                big = c;
            }
        }
        let scale = 1.0 / counts[big];
        let mean: Vec<f32> = (0..dims).map(|j| sums[big * dims + j] * scale).collect();
        let (mut far, mut far_d) = (None, 0.0f64);
        for (i, &l) in labels.iter().enumerate() {
            if l as usize != big {
                continue;
            }
            let d = f64::from(dist2(&data[i * dims..(i + 1) * dims], &mean));
            if far_d <= d {
                far_d = d;
                far = Some(i);
            }
        }
        let Some(i) = far else {
            return Err(Error::Gpu(
                "k-means: the largest cluster has no sample".into(),
            ));
        };
        counts[big] -= 1.0;
        counts[empty] += 1.0;
        labels[i] = empty as u32;
        for j in 0..dims {
            sums[big * dims + j] -= data[i * dims + j];
            sums[empty * dims + j] += data[i * dims + j];
        }
    }
    let bits: Vec<f32> = labels.iter().map(|&l| f32::from_bits(l)).collect();
    gpu.queue
        .write_buffer(lloyd.labels.buffer(), 0, bytemuck::cast_slice(&bits));
    Ok(())
}

/// The assignment's specialisation for samples of `dims` values.
fn assign_spec(dims: u32) -> Spec {
    Spec::plain().with("DIMS", crate::kernels::SpecValue::U32(dims))
}

/// The family's kernels, for naga validation (the assignment at every dimension up to 16).
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    (1..=16)
        .map(|d| (Kernel::KmeansAssign, assign_spec(d)))
        .chain([(Kernel::KmeansReduce, Spec::plain())])
        .chain(components::kernel_specs())
        .chain(meanshift::kernel_specs())
        .collect()
}
