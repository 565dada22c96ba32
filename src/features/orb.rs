//! ORB keypoints and descriptors with `cv2.ORB_create`'s defaults and selection (Rublee et al.
//! 2011 as OpenCV's `orb.cpp` runs it):
//!
//! 1. A pyramid of `nlevels` levels, each `scale_factor` smaller than the one before (sizes
//!    rounded as OpenCV's, bilinear, on 8-bit grey levels).
//! 2. Per level, FAST-9 corners with their scores (`shaders/features/orb_fast.wgsl`) and the
//!    strict 3x3 non-maximum suppression, at least `edge_threshold` pixels from the edges,
//!    each with its Harris response (`orb_candidates.wgsl`), appended on the GPU.
//! 3. On the host, OpenCV's selection: a level's share of `nfeatures` (a geometric series in
//!    the scale), the `2 x share` best by FAST score, of those the `share` best by Harris
//!    response (ties kept, as `KeyPointsFilter::retainBest`).
//! 4. Orientation by the intensity centroid of the radius-15 patch and the 256-bit rotated
//!    BRIEF descriptor on the level blurred by a 7x7 Gaussian of sigma 2
//!    (`orb_describe.wgsl`), positions and sizes scaled back to the input.
//!
//! The sampling pattern is gpucv's own: 256 pairs drawn once from an isotropic Gaussian of
//! sigma 31 / 5 (BRIEF's G II, from which ORB's pattern was learned) with a fixed seed,
//! clipped to +-13 pixels. Descriptors therefore compare with gpucv's ORB descriptors (under
//! Hamming distance), not with cv2's, whose learned table gpucv does not copy; keypoints,
//! angles and responses follow cv2's.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::geometry::Interp;
use crate::gpu::{Gpu, KernelShape};
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::matching::descriptors::Descriptors;
use crate::recording::OpTiming;

use super::KeyPoint;

/// Bytes per ORB descriptor.
pub const ORB_BYTES: usize = 32;
/// The patch side (cv2's default patchSize; the pattern and the centroid patch assume it).
const PATCH: u32 = 31;
/// Words per candidate of `features/orb_candidates`.
const CANDIDATE_WORDS: u32 = 4;
/// Most workgroups of `features/orb_harris` on GPUs (a grid-stride loop covers the rest; on
/// CPU adapters, where each workgroup launched costs time, 32).
const HARRIS_GROUPS: u32 = 1024;
/// Rows an invocation of `features/orb_fast_stream` and `features/orb_candidates_stream`
/// takes (their BH).
const FAST_STREAM_ROWS: u32 = 32;

/// Parameters of [`Gpu::orb`], as `cv2.ORB_create`'s (same defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orb {
    /// Keypoints kept at most (shared among the levels).
    pub nfeatures: usize,
    /// Scale between pyramid levels (> 1).
    pub scale_factor: f32,
    /// Pyramid levels.
    pub nlevels: u32,
    /// No keypoint closer than this to a level's edges (at least the patch's half, 15).
    pub edge_threshold: u32,
    /// FAST's threshold on grey-level differences.
    pub fast_threshold: u32,
}

impl Default for Orb {
    fn default() -> Self {
        Orb {
            nfeatures: 500,
            scale_factor: 1.2,
            nlevels: 8,
            edge_threshold: 31,
            fast_threshold: 20,
        }
    }
}

/// Keypoints and their 32-byte descriptors.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OrbFeatures {
    /// The keypoints, as `cv2.KeyPoint` (`octave` is the pyramid level).
    pub keypoints: Vec<KeyPoint>,
    /// Row-major descriptors, `keypoints.len() x 32` bytes.
    pub descriptors: Vec<u8>,
}

impl OrbFeatures {
    /// Descriptor `i`.
    pub fn descriptor(&self, i: usize) -> &[u8] {
        &self.descriptors[i * ORB_BYTES..(i + 1) * ORB_BYTES]
    }

    /// The descriptors uploaded for matching under [`Norm::Hamming`](crate::matching::descriptors::Norm).
    pub fn upload(&self, gpu: &Gpu) -> Result<Descriptors> {
        Descriptors::from_bytes(gpu, self.keypoints.len(), ORB_BYTES, &self.descriptors)
    }
}

/// The row half-widths of the circular patch of radius 15 (OpenCV's `umax`, made symmetric),
/// then the sampling pattern's 256 pairs (x1, y1, x2, y2).
fn tables() -> Vec<i32> {
    let half = (PATCH / 2) as i32;
    let mut umax = vec![0i32; half as usize + 2];
    let vmax = (f64::from(half) * 2f64.sqrt() / 2.0 + 1.0).floor() as i32;
    let vmin = (f64::from(half) * 2f64.sqrt() / 2.0).ceil() as i32;
    for v in 0..=vmax {
        umax[v as usize] = (f64::from(half * half - v * v)).sqrt().round() as i32;
    }
    let mut v0 = 0usize;
    let mut v = half;
    while v >= vmin {
        while umax[v0] == umax[v0 + 1] {
            v0 += 1;
        }
        umax[v as usize] = v0 as i32;
        v0 += 1;
        v -= 1;
    }
    let mut out: Vec<i32> = umax[..=half as usize].to_vec();
    // Gaussian pairs (Box-Muller on a 64-bit LCG), sigma 31/5, clipped to +-13.
    let mut s = 0x0b5e_55ed_2011_u64;
    let mut uniform = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let sigma = f64::from(PATCH) / 5.0;
    for _ in 0..256 {
        for _ in 0..2 {
            let (u1, u2) = (uniform(), uniform());
            let r = (-2.0 * u1.ln()).sqrt() * sigma;
            let t = std::f64::consts::TAU * u2;
            out.push((r * t.cos()).round().clamp(-13.0, 13.0) as i32);
            out.push((r * t.sin()).round().clamp(-13.0, 13.0) as i32);
        }
    }
    out
}

/// A level's share of `n` keypoints, as OpenCV divides them (a geometric series in the scale,
/// the last level taking the rest).
fn level_shares(n: usize, scale: f32, levels: u32) -> Vec<usize> {
    let factor = 1.0 / f64::from(scale);
    let mut desired = n as f64 * (1.0 - factor) / (1.0 - factor.powi(levels as i32));
    let mut shares = Vec::with_capacity(levels as usize);
    let mut sum = 0usize;
    for _ in 0..levels.saturating_sub(1) {
        let share = desired.round() as usize;
        shares.push(share);
        sum += share;
        desired *= factor;
    }
    shares.push(n.saturating_sub(sum));
    shares
}

/// The `n` highest by `key`, and those tied with the n-th, as `KeyPointsFilter::retainBest`.
/// Each level's mask (true: keypoints kept) from the image's: level 0 where it is non-zero;
/// each later level the one before resized bilinearly (OpenCV's pixel-centre mapping, values
/// rounded to 8 bits) and kept only where it is 255, as OpenCV thresholds it.
fn level_masks(mask: &[u8], (w0, h0): (u32, u32), sizes: &[(u32, u32)]) -> Vec<Vec<bool>> {
    let mut out = Vec::with_capacity(sizes.len());
    let mut prev: Vec<f32> = mask.iter().map(|&v| f32::from(v)).collect();
    let (mut pw, mut ph) = (w0 as usize, h0 as usize);
    for (l, &(w, h)) in sizes.iter().enumerate() {
        let (w, h) = (w as usize, h as usize);
        if l > 0 {
            let (sx, sy) = (pw as f32 / w as f32, ph as f32 / h as f32);
            let mut next = vec![0f32; w * h];
            for y in 0..h {
                let fy = ((y as f32 + 0.5) * sy - 0.5).max(0.0);
                let y0 = (fy as usize).min(ph - 1);
                let (y1, ty) = ((y0 + 1).min(ph - 1), fy - y0 as f32);
                for x in 0..w {
                    let fx = ((x as f32 + 0.5) * sx - 0.5).max(0.0);
                    let x0 = (fx as usize).min(pw - 1);
                    let (x1, tx) = ((x0 + 1).min(pw - 1), fx - x0 as f32);
                    let at = |xx: usize, yy: usize| prev[yy * pw + xx];
                    let v = (at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx) * (1.0 - ty)
                        + (at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx) * ty;
                    let v = v.round();
                    next[y * w + x] = if v > 254.0 { v } else { 0.0 };
                }
            }
            prev = next;
            (pw, ph) = (w, h);
        }
        out.push(prev.iter().map(|&v| v != 0.0).collect());
    }
    out
}

fn retain_best<T>(items: &mut Vec<T>, n: usize, key: impl Fn(&T) -> f32) {
    if n == 0 {
        items.clear();
        return;
    }
    if items.len() <= n {
        return;
    }
    let mut keys: Vec<f32> = items.iter().map(&key).collect();
    keys.sort_by(|a, b| b.total_cmp(a));
    let cut = keys[n - 1];
    items.retain(|i| key(i) >= cut);
}

fn check_params(p: &Orb) -> Result<()> {
    if !(p.scale_factor > 1.0 && p.scale_factor.is_finite()) {
        return Err(Error::param(
            "scaleFactor",
            format!("must be above 1, got {}", p.scale_factor),
        ));
    }
    if !(1..=32).contains(&p.nlevels) {
        return Err(Error::param(
            "nlevels",
            format!("ORB takes 1 to 32 levels, got {}", p.nlevels),
        ));
    }
    if p.edge_threshold < PATCH / 2 + 3 {
        return Err(Error::param(
            "edgeThreshold",
            format!(
                "must be at least {} (the patch's half and the blur's reach), got {}",
                PATCH / 2 + 3,
                p.edge_threshold
            ),
        ));
    }
    if p.fast_threshold > 255 {
        return Err(Error::param(
            "fastThreshold",
            format!(
                "grey levels differ by at most 255, got {}",
                p.fast_threshold
            ),
        ));
    }
    Ok(())
}

impl Gpu {
    /// `cv2.ORB_create(...).detectAndCompute(img, None)` on a grey image of 0..255 values
    /// (see the module's doc for what differs): keypoints strongest first by level, and their
    /// descriptors. Two submissions: detection, then description of the keypoints kept.
    pub fn orb(&self, img: &GpuImage<Gray>, params: &Orb) -> Result<OrbFeatures> {
        self.orb_timed(img, params, None, &mut Vec::new())
    }

    /// As [`Gpu::orb`] with cv2's mask (`detectAndCompute(img, mask)`): one value per pixel,
    /// row-major; keypoints are kept where it is non-zero. As OpenCV's, each level's mask is
    /// the previous level's resized bilinearly, and above level 0 only its full (255) pixels
    /// count; a level's candidates are filtered before its strongest are chosen.
    pub fn orb_masked(
        &self,
        img: &GpuImage<Gray>,
        params: &Orb,
        mask: &[u8],
    ) -> Result<OrbFeatures> {
        super::check_mask(mask, img)?;
        self.orb_timed(img, params, Some(mask), &mut Vec::new())
    }

    /// As [`Gpu::orb`] (with [`Gpu::orb_masked`]'s mask where one is given), adding the GPU
    /// time of each recorded operation to `timings`: for profiling (`examples/stages.rs`) and
    /// `gpucv bench`.
    pub fn orb_timed(
        &self,
        img: &GpuImage<Gray>,
        params: &Orb,
        mask: Option<&[u8]>,
        timings: &mut Vec<OpTiming>,
    ) -> Result<OrbFeatures> {
        check_params(params)?;
        let shares = level_shares(params.nfeatures, params.scale_factor, params.nlevels);
        let border = params.edge_threshold as i32;
        // The levels: sizes as OpenCV rounds them; those too small for a keypoint are left out.
        let mut sizes = Vec::new();
        for l in 0..params.nlevels {
            let scale = f64::from(params.scale_factor).powi(l as i32);
            let (w, h) = (
                (f64::from(img.width()) / scale).round() as u32,
                (f64::from(img.height()) / scale).round() as u32,
            );
            if w as i32 <= 2 * border || h as i32 <= 2 * border {
                break;
            }
            sizes.push((w, h));
        }
        if sizes.is_empty() {
            return Ok(OrbFeatures::default());
        }
        // FAST scores and the candidates among them: on CPU adapters four columns an
        // invocation streamed down (each pixel read a few times instead of 17 or 9, and a
        // 64th of the workgroups), on GPUs a pixel an invocation.
        let stream = self.shape() == KernelShape::Cpu;
        let fast_kernel = if stream {
            Kernel::OrbFastStream
        } else {
            Kernel::OrbFast
        };
        let fast_pipe = self.pipeline(fast_kernel, &Spec::plain())?;
        let cand_kernel = if stream {
            Kernel::OrbCandidatesStream
        } else {
            Kernel::OrbCandidates
        };
        let cand_pipe = self.pipeline(cand_kernel, &Spec::plain())?;
        let harris_pipe = self.pipeline(Kernel::OrbHarris, &Spec::plain())?;
        let mut capacities: Vec<u32> = sizes.iter().map(|&(w, h)| (w * h / 16).max(256)).collect();
        let (levels, blurred, found) = loop {
            let mut rec = self.recorder();
            // Level 0 is the input itself; the others are owned here.
            let mut levels: Vec<GpuImage<Gray>> = Vec::new();
            let mut blurred = Vec::new();
            let mut lists = Vec::new();
            for (l, &(w, h)) in sizes.iter().enumerate() {
                if l > 0 {
                    // From the level before, as OpenCV (whose levels are 8-bit: the kernels
                    // read them rounded).
                    let prev = if l == 1 { img } else { &levels[l - 2] };
                    let next = rec.resize(prev, w, h, Interp::Bilinear)?;
                    levels.push(next);
                }
                let level = if l == 0 { img } else { &levels[l - 1] };
                let score = rec.output::<Gray>(w, h)?;
                let uniform = rec.uniform(bytemuck::cast_slice(&[w, h, params.fast_threshold, 0]));
                let bind = rec.bind_group(
                    &fast_pipe,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        level.binding(),
                        score.binding(),
                    ],
                );
                let fast_groups = if stream {
                    [
                        w.div_ceil(4).div_ceil(16),
                        h.div_ceil(FAST_STREAM_ROWS).div_ceil(4),
                        1,
                    ]
                } else {
                    [w.div_ceil(16), h.div_ceil(16), 1]
                };
                rec.run("orb_fast", &[(fast_pipe.clone(), bind, fast_groups)]);
                let cap = capacities[l];
                let list = rec.output::<Gray>(4096, (1 + CANDIDATE_WORDS * cap).div_ceil(4096))?;
                rec.encoder().clear_buffer(list.buffer(), 0, Some(16));
                let uniform = rec.uniform(bytemuck::cast_slice(&[w, h, border as u32, cap]));
                let bind = rec.bind_group(
                    &cand_pipe,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        score.binding(),
                        list.binding(),
                    ],
                );
                let uniform = rec.uniform(bytemuck::cast_slice(&[w, h, cap, 0.04f32.to_bits()]));
                let harris_bind = rec.bind_group(
                    &harris_pipe,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        level.binding(),
                        list.binding(),
                    ],
                );
                // The candidates' Harris responses, an invocation a candidate (a grid-stride
                // loop over a list the GPU counts).
                let most = if stream { 32 } else { HARRIS_GROUPS };
                let harris_groups = [cap.div_ceil(64).min(most), 1, 1];
                rec.run("orb_candidates", &[(cand_pipe.clone(), bind, fast_groups)]);
                rec.run(
                    "orb_harris",
                    &[(harris_pipe.clone(), harris_bind, harris_groups)],
                );
                blurred.push(rec.gaussian_blur(level, 7, 2.0, Border::Reflect101)?);
                lists.push(list);
            }
            timings.extend(rec.submit()?.ops);
            let mut found = Vec::new();
            let mut overflow = false;
            for (l, list) in lists.iter().enumerate() {
                let n = list.download_prefix(self, 1)?[0].to_bits();
                if n > capacities[l] {
                    capacities[l] = n + n / 4;
                    overflow = true;
                    continue;
                }
                let words = list.download_prefix(self, 1 + u64::from(n * CANDIDATE_WORDS))?;
                let cands: Vec<[f32; 4]> = words[1..]
                    .chunks(4)
                    .map(|c| [c[0].to_bits() as f32, c[1].to_bits() as f32, c[2], c[3]])
                    .collect();
                found.push(cands);
            }
            if !overflow {
                break (levels, blurred, found);
            }
        };
        // The mask of every level, as OpenCV resizes it.
        let masks = mask.map(|m| level_masks(m, (img.width(), img.height()), &sizes));
        // OpenCV's selection per level, then description of the survivors.
        let tables = tables();
        let tables_bytes: Vec<u8> = bytemuck::cast_slice(&tables).to_vec();
        let describe = self.pipeline(Kernel::OrbDescribe, &Spec::plain())?;
        let mut rec = self.recorder();
        let table_buf = rec.storage_data(&tables_bytes);
        let mut chosen_levels = Vec::new();
        let level_of = |l: usize| if l == 0 { img } else { &levels[l - 1] };
        for (l, mut cands) in found.into_iter().enumerate() {
            let share = shares.get(l).copied().unwrap_or(0);
            // A stable order first (raster), so that ties resolve the same way every run.
            cands.sort_by(|a, b| {
                (a[1], a[0])
                    .partial_cmp(&(b[1], b[0]))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            if let Some(masks) = &masks {
                let (m, w) = (&masks[l], sizes[l].0 as usize);
                cands.retain(|c| m[c[1] as usize * w + c[0] as usize]);
            }
            retain_best(&mut cands, 2 * share, |c| c[2]);
            retain_best(&mut cands, share, |c| c[3]);
            if cands.is_empty() {
                chosen_levels.push((l, cands, None));
                continue;
            }
            let pts: Vec<u32> = cands
                .iter()
                .flat_map(|c| [c[0] as u32, c[1] as u32])
                .collect();
            let pts_buf = rec.storage_data(bytemuck::cast_slice(&pts));
            let n = cands.len() as u32;
            let out = rec.output::<Gray>(9 * n, 1)?;
            let uniform = rec.uniform(bytemuck::cast_slice(&[level_of(l).width(), n, 0, 0]));
            let bind = rec.bind_group(
                &describe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    level_of(l).binding(),
                    blurred[l].binding(),
                    pts_buf.buffer().as_entire_buffer_binding(),
                    table_buf.buffer().as_entire_buffer_binding(),
                    out.binding(),
                ],
            );
            rec.run(
                "orb_describe",
                &[(describe.clone(), bind, [n.div_ceil(64), 1, 1])],
            );
            chosen_levels.push((l, cands, Some(out)));
        }
        timings.extend(rec.submit()?.ops);
        let mut result = OrbFeatures::default();
        for (l, cands, out) in chosen_levels {
            let Some(out) = out else { continue };
            let words = out.download(self)?;
            let scale = f64::from(params.scale_factor).powi(l as i32) as f32;
            for (k, c) in cands.iter().enumerate() {
                let w = &words[9 * k..9 * k + 9];
                result.keypoints.push(KeyPoint {
                    x: c[0] * scale,
                    y: c[1] * scale,
                    size: PATCH as f32 * scale,
                    angle: w[0],
                    response: c[3],
                    octave: l as i32,
                });
                for word in &w[1..] {
                    result
                        .descriptors
                        .extend_from_slice(&word.to_bits().to_le_bytes());
                }
            }
        }
        Ok(result)
    }
}

/// Every specialisation of the ORB kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [
        Kernel::OrbFast,
        Kernel::OrbFastStream,
        Kernel::OrbCandidates,
        Kernel::OrbCandidatesStream,
        Kernel::OrbHarris,
        Kernel::OrbDescribe,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_follow_opencv() {
        // cv2's defaults: 500 over 8 levels at 1.2.
        let s = level_shares(500, 1.2, 8);
        assert_eq!(s.iter().sum::<usize>(), 500);
        assert_eq!(s[0], 109);
        assert!(s.windows(2).take(6).all(|w| w[0] >= w[1]), "{s:?}");
    }

    #[test]
    fn patch_rows_are_symmetric_and_pattern_inside() {
        let t = tables();
        assert_eq!(t.len(), 16 + 1024);
        assert_eq!(t[0], 15);
        assert!(t[..16].windows(2).all(|w| w[0] >= w[1]), "{:?}", &t[..16]);
        assert!(t[16..].iter().all(|v| v.abs() <= 13));
    }
}
