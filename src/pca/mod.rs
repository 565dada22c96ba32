//! Principal component analysis with OpenCV's semantics (`cv2.PCACompute2`,
//! `cv2.PCAProject`, `cv2.PCABackProject`): samples are rows of `dims` values.
//!
//! [`Gpu::pca`] follows `cv::PCA`: the mean of the samples (or the caller's), then the
//! covariance scaled by 1 / N — the `dims x dims` covariance where there are at least as many
//! samples as dimensions, otherwise the `N x N` Gram matrix of the centred samples (OpenCV's
//! "scrambled" covariance, whose eigenvectors `u` give the components as `u' (X - mean)`,
//! normalised) — then its eigenvectors in descending order of eigenvalue, `min(N, dims)` of
//! them, cut to the number asked for or to the retained variance.
//!
//! The products (covariance or Gram matrix, the scrambled components, projection and
//! back-projection) run on the GPU as one tiled kernel (`pca/gemm`) in f32, each tile's terms
//! summed apart before they join the total; the mean is summed on the host in f64; the eigenproblem
//! of the `count x count` matrix is solved on the host in f64 (Householder and QL,
//! O(count^3), a few seconds at 1,000). The eigenvectors' signs are arbitrary, as OpenCV's
//! are.

mod eigen;

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// How many components [`Gpu::pca`] keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Keep {
    /// At most this many (`maxComponents`; 0 keeps all `min(N, dims)`).
    Max(u32),
    /// The fewest whose variance exceeds this fraction of the total, with OpenCV's
    /// `computeCumulativeEnergy` rule: `L` is the first index whose cumulative energy exceeds
    /// the fraction, and `max(2, L)` components are kept (`retainedVariance`, in (0, 1]).
    RetainedVariance(f64),
}

/// A subspace as `cv2.PCACompute2` returns it.
#[derive(Clone, Debug, PartialEq)]
pub struct Pca {
    /// Values a sample has.
    pub dims: usize,
    /// The mean sample (`dims` values).
    pub mean: Vec<f32>,
    /// The components, one row of `dims` values each (unit length), strongest first.
    pub eigenvectors: Vec<f32>,
    /// The variance along each component (the covariance's eigenvalues, scaled by 1 / N).
    pub eigenvalues: Vec<f32>,
}

impl Pca {
    /// Components kept.
    pub fn components(&self) -> usize {
        self.eigenvalues.len()
    }
}

/// A flat f32 buffer of at least `n` words (rows of 4096).
fn upload(gpu: &Gpu, values: &[f32]) -> Result<GpuImage<Gray>> {
    let bytes = 4 * values.len() as u64;
    if bytes > gpu.binding_limit() {
        return Err(Error::param(
            "samples",
            format!(
                "{} values ({bytes} bytes) exceed the adapter's binding size of {} bytes",
                values.len(),
                gpu.binding_limit()
            ),
        ));
    }
    let n = values.len().max(1) as u32;
    let (w, h) = (n.clamp(1, 4096), n.div_ceil(4096).max(1));
    let mut padded = values.to_vec();
    padded.resize((w * h) as usize, 0.0);
    GpuImage::<Gray>::from_slice(gpu, w, h, &padded)
}

fn scratch(rec: &mut Recorder<'_>, n: u32) -> Result<GpuImage<Gray>> {
    rec.output::<Gray>(n.clamp(1, 4096), n.div_ceil(4096).max(1))
}

/// One operand of [`gemm`]: a stored matrix of `cols` values a row, read transposed or not,
/// with a vector subtracted from each stored row.
struct Operand<'a> {
    buf: &'a GpuImage<Gray>,
    cols: u32,
    transposed: bool,
    offset: Option<&'a GpuImage<Gray>>,
}

const TILE: u32 = 16;
/// The side of the block of C a workgroup makes.
const BLOCK: u32 = 64;

/// The product `scale * op(A) op(B) + add` (an `m x n` result, inner dimension `k`) recorded
/// as passes of `pca/gemm`, split along `k` where the driver ends long loops and along the
/// rows where a dispatch would be too tall. With `upper`, only the tiles on or above the
/// diagonal (a symmetric result; see [`mirror`]).
#[allow(clippy::too_many_arguments)]
fn gemm(
    rec: &mut Recorder<'_>,
    gpu: &Gpu,
    (m, n, k): (u32, u32, u32),
    a: &Operand<'_>,
    b: &Operand<'_>,
    add: Option<&GpuImage<Gray>>,
    scale: f32,
    upper: bool,
) -> Result<GpuImage<Gray>> {
    let out = scratch(rec, m * n)?;
    let pipe = gpu.pipeline(Kernel::PcaGemm, &Spec::plain())?;
    let dummy = rec.output::<Gray>(1, 1)?;
    // A pass's loop steps: k / 16 steps, each with an inner loop of 16 (all loops count).
    let per_pass = gpu
        .loop_budget()
        .map_or(u32::MAX, |budget| budget / (TILE + 1) * TILE)
        .max(TILE);
    let out_bytes = 4 * u64::from(m) * u64::from(n);
    if out_bytes > gpu.binding_limit() {
        return Err(Error::param(
            "samples",
            format!(
                "a {m} x {n} product ({out_bytes} bytes) exceeds the adapter's binding size of {} bytes",
                gpu.binding_limit()
            ),
        ));
    }
    if n.div_ceil(BLOCK) > gpu.limits().max_compute_workgroups_per_dimension {
        return Err(Error::param(
            "samples",
            format!("a product {n} columns wide is wider than this adapter's dispatches allow"),
        ));
    }
    let tiles_x = n.div_ceil(BLOCK);
    let tiles_y = m.div_ceil(BLOCK);
    let max_y = gpu.limits().max_compute_workgroups_per_dimension.max(1);
    let offsets = u32::from(a.offset.is_some())
        | (u32::from(b.offset.is_some()) << 1)
        | (u32::from(add.is_some()) << 2);
    let mut k_begin = 0u32;
    loop {
        let k_end = k.min(k_begin.saturating_add(per_pass));
        let mut row0 = 0;
        while row0 < tiles_y {
            let rows = (tiles_y - row0).min(max_y);
            let words: [u32; 16] = [
                m,
                n,
                u32::from(a.transposed),
                u32::from(b.transposed),
                a.cols,
                b.cols,
                k_begin,
                k_end,
                u32::from(k_begin == 0),
                u32::from(upper),
                offsets,
                row0,
                scale.to_bits(),
                0,
                0,
                0,
            ];
            let u = rec.uniform(bytemuck::cast_slice(&words));
            let bind = rec.bind_group(
                &pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    a.buf.binding(),
                    b.buf.binding(),
                    a.offset.unwrap_or(&dummy).binding(),
                    b.offset.unwrap_or(&dummy).binding(),
                    add.unwrap_or(&dummy).binding(),
                    out.binding(),
                ],
            );
            rec.run_looped(
                "pca_gemm",
                &[(pipe.clone(), bind, [tiles_x, rows, 1])],
                u64::from((k_end - k_begin).div_ceil(TILE)),
                None,
            );
            row0 += rows;
        }
        if k_end >= k {
            break;
        }
        k_begin = k_end;
    }
    Ok(out)
}

/// [`gemm`] in a submission of its own, the `m x n` result read back.
fn product(
    gpu: &Gpu,
    (m, n, k): (u32, u32, u32),
    a: &Operand<'_>,
    b: &Operand<'_>,
    add: Option<&GpuImage<Gray>>,
) -> Result<Vec<f32>> {
    let mut rec = gpu.recorder();
    let out = gemm(&mut rec, gpu, (m, n, k), a, b, add, 1.0, false)?;
    rec.submit()?;
    out.download_prefix(gpu, u64::from(m) * u64::from(n))
}

/// The lower triangle of a symmetric `n x n` result of [`gemm`] with `upper`, from its upper
/// one, in f64.
fn mirror(upper: &[f32], n: usize) -> Vec<f64> {
    let mut full = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let v = f64::from(upper[i * n + j]);
            full[i * n + j] = v;
            full[j * n + i] = v;
        }
    }
    full
}

/// Checks samples of `dims` values and returns their count.
fn samples(data: &[f32], dims: usize, what: &'static str) -> Result<usize> {
    if dims == 0 || data.is_empty() || !data.len().is_multiple_of(dims) {
        return Err(Error::param(
            what,
            format!("PCA needs rows of {dims} values: got {} values", data.len()),
        ));
    }
    if data.iter().any(|v| !v.is_finite()) {
        return Err(Error::param(what, "PCA samples must be finite numbers"));
    }
    let n = data.len() / dims;
    if n > u32::MAX as usize / 2 || dims > u32::MAX as usize / 2 {
        return Err(Error::param(
            what,
            "PCA takes fewer than 2^31 rows and values",
        ));
    }
    Ok(n)
}

impl Gpu {
    /// The principal components of `data` (`N` samples of `dims` values, row after row), as
    /// `cv2.PCACompute2(data, mean, maxComponents)` or `(data, mean, retainedVariance)`:
    /// `mean` is the caller's mean sample or `None` to compute it.
    pub fn pca(&self, data: &[f32], dims: usize, mean: Option<&[f32]>, keep: Keep) -> Result<Pca> {
        let n = samples(data, dims, "samples")?;
        if let Some(m) = mean {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(Error::param("mean", "the mean must be finite numbers"));
            }
            if m.len() != dims {
                return Err(Error::param(
                    "mean",
                    format!("the mean has {} values, the samples {dims}", m.len()),
                ));
            }
        }
        if let Keep::RetainedVariance(v) = keep {
            if !(v > 0.0 && v <= 1.0) {
                return Err(Error::param(
                    "retained variance",
                    format!("the retained variance is a fraction in (0, 1], got {v}"),
                ));
            }
        }
        let count = n.min(dims);
        let normal = dims <= n;
        if count > 8192 {
            return Err(Error::param(
                "samples",
                format!(
                    "PCA solves a {count} x {count} eigenproblem on the host; it takes at most \
                     8192 (fewer samples or fewer values)"
                ),
            ));
        }
        let (nu, du, cu) = (n as u32, dims as u32, count as u32);
        let x = upload(self, data)?;
        // The mean in f64 on the host (one pass over the samples, as cv2 sums it): the
        // products below are the work.
        let mean_v = match mean {
            Some(m) => m.to_vec(),
            None => {
                let mut sum = vec![0.0f64; dims];
                for row in data.chunks(dims) {
                    for (s, &v) in sum.iter_mut().zip(row) {
                        *s += f64::from(v);
                    }
                }
                sum.iter().map(|&s| (s / n as f64) as f32).collect()
            }
        };
        let mean_buf = upload(self, &mean_v)?;
        // The scaled covariance or Gram matrix.
        let mut rec = self.recorder();
        let centred = |transposed| Operand {
            buf: &x,
            cols: du,
            transposed,
            offset: Some(&mean_buf),
        };
        let cov = if normal {
            gemm(
                &mut rec,
                self,
                (du, du, nu),
                &centred(true),
                &centred(false),
                None,
                1.0 / n as f32,
                true,
            )?
        } else {
            gemm(
                &mut rec,
                self,
                (nu, nu, du),
                &centred(false),
                &centred(true),
                None,
                1.0 / n as f32,
                true,
            )?
        };
        rec.submit()?;
        let cov = mirror(
            &cov.download_prefix(self, u64::from(cu) * u64::from(cu))?,
            count,
        );
        let (values, vectors) = eigen::symmetric_eigen(&cov, count)
            .ok_or_else(|| Error::Gpu("PCA: the eigenproblem did not converge".into()))?;
        let kept = match keep {
            Keep::Max(0) => count,
            Keep::Max(k) => count.min(k as usize),
            Keep::RetainedVariance(fraction) => {
                let total: f64 = values.iter().sum();
                let mut cumulative = 0.0;
                let mut l = count;
                for (i, v) in values.iter().enumerate() {
                    cumulative += v;
                    if cumulative / total > fraction {
                        l = i;
                        break;
                    }
                }
                l.max(2).min(count)
            }
        };
        let eigenvalues: Vec<f32> = values[..kept].iter().map(|&v| v as f32).collect();
        let vectors: Vec<f32> = vectors[..kept * count].iter().map(|&v| v as f32).collect();
        let eigenvectors = if normal {
            vectors
        } else {
            // Components u' (X - mean), normalised.
            let u = upload(self, &vectors)?;
            let us = Operand {
                buf: &u,
                cols: nu,
                transposed: false,
                offset: None,
            };
            let mut v = product(self, (kept as u32, du, nu), &us, &centred(false), None)?;
            for row in v.chunks_mut(dims) {
                let norm = row
                    .iter()
                    .map(|&t| f64::from(t) * f64::from(t))
                    .sum::<f64>()
                    .sqrt();
                if norm > 0.0 {
                    for t in row {
                        *t = (f64::from(*t) / norm) as f32;
                    }
                }
            }
            v
        };
        Ok(Pca {
            dims,
            mean: mean_v,
            eigenvectors,
            eigenvalues,
        })
    }

    /// The coordinates of `data` (samples of `pca.dims` values) in the subspace, `components`
    /// values a sample, as `cv2.PCAProject`: `(data - mean) eigenvectors'`.
    pub fn pca_project(&self, data: &[f32], pca: &Pca) -> Result<Vec<f32>> {
        let n = samples(data, pca.dims, "samples")?;
        let k = pca.components();
        check_subspace(pca)?;
        let (x, e, mean) = (
            upload(self, data)?,
            upload(self, &pca.eigenvectors)?,
            upload(self, &pca.mean)?,
        );
        product(
            self,
            (n as u32, k as u32, pca.dims as u32),
            &Operand {
                buf: &x,
                cols: pca.dims as u32,
                transposed: false,
                offset: Some(&mean),
            },
            &Operand {
                buf: &e,
                cols: pca.dims as u32,
                transposed: true,
                offset: None,
            },
            None,
        )
    }

    /// Samples rebuilt from their subspace coordinates (`pca.components()` values each), as
    /// `cv2.PCABackProject`: `coords eigenvectors + mean`.
    pub fn pca_back_project(&self, coords: &[f32], pca: &Pca) -> Result<Vec<f32>> {
        check_subspace(pca)?;
        let k = pca.components();
        let n = samples(coords, k, "coordinates")?;
        let (y, e, mean) = (
            upload(self, coords)?,
            upload(self, &pca.eigenvectors)?,
            upload(self, &pca.mean)?,
        );
        product(
            self,
            (n as u32, pca.dims as u32, k as u32),
            &Operand {
                buf: &y,
                cols: k as u32,
                transposed: false,
                offset: None,
            },
            &Operand {
                buf: &e,
                cols: pca.dims as u32,
                transposed: false,
                offset: None,
            },
            Some(&mean),
        )
    }
}

fn check_subspace(pca: &Pca) -> Result<()> {
    let k = pca.eigenvalues.len();
    if pca
        .mean
        .iter()
        .chain(&pca.eigenvectors)
        .any(|v| !v.is_finite())
    {
        return Err(Error::param(
            "subspace",
            "the mean and eigenvectors must be finite numbers",
        ));
    }
    if pca.dims == 0
        || pca.mean.len() != pca.dims
        || pca.eigenvectors.len() != k * pca.dims
        || k == 0
    {
        return Err(Error::param(
            "subspace",
            format!(
                "a subspace needs a mean of {d} values and rows of {d} eigenvectors: got {} and {} values for {k} components",
                pca.mean.len(),
                pca.eigenvectors.len(),
                d = pca.dims,
            ),
        ));
    }
    Ok(())
}

/// The family's kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    vec![(Kernel::PcaGemm, Spec::plain())]
}
