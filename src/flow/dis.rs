//! Dense inverse search (Kroeger, Timofte, Dai and Van Gool, ECCV 2016) with the semantics
//! of OpenCV's `cv2.DISOpticalFlow`: its presets, its pyramid depth from the frame size, its
//! patch search (inverse-compositional Gauss-Newton on mean-normalised patches, a forward and
//! a backward pass with spatial propagation), its densification and its variational
//! refinement (red-black SOR), every level and stage on the GPU in one recording.
//!
//! Per level `l` from the coarsest to `finest_scale`: the frames at `1 / 2^l` (area
//! averages, rounded as OpenCV's 8-bit levels; the finest straight from the full frame, each
//! coarser from the one below; exact halving and quartering in one pass, `flow/dis_shrink`), the
//! previous frame's unscaled Sobel derivatives (`flow/dis_grad`), the patch flows on a grid
//! `patch_stride` apart (`flow/dis_search`, two passes), each pixel's flow as the
//! photometric-error-weighted mean of the patches over it (`flow/dis_densify`), the
//! variational refinement (`flow/var_*`), and the flow up-sampled and doubled for the next
//! level (`flow/dis_upsample`); at the end the finest level's flow resized to the frame and
//! multiplied by `2^finest_scale`.
//!
//! The patch search has two shapes. On CPU adapters one invocation walks each of 8 stripes
//! of patch rows in OpenCV's order, so propagation is OpenCV's. On GPUs one workgroup of 64
//! takes each patch row (64 invocations share a patch's pixels): propagation runs along the
//! rows as OpenCV's, and across rows the backward pass also tries the forward pass's flow of
//! the patch below.

use crate::error::{Error, Result};
use crate::geometry::Interp;
use crate::gpu::KernelShape;
use crate::image::{Complex, GpuImage, Gray, Rgba, Rgba8};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::Recorder;

/// OpenCV's DIS presets (`cv2.DISOPTICAL_FLOW_PRESET_*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DisPreset {
    /// Fast's patches with fewer iterations and no refinement: the fastest.
    UltraFast,
    /// OpenCV's default: 8-pixel patches 4 apart, from 1/4 of the frame.
    Fast,
    /// Denser patches (3 apart), one level finer (1/2 of the frame), more iterations.
    Medium,
}

impl DisPreset {
    /// `ultrafast`, `fast` or `medium`.
    pub fn parse(name: &str) -> Option<DisPreset> {
        match name {
            "ultrafast" => Some(DisPreset::UltraFast),
            "fast" => Some(DisPreset::Fast),
            "medium" => Some(DisPreset::Medium),
            _ => None,
        }
    }

    /// The preset's parameters, OpenCV's values, with gpucv's damping (see
    /// [`DisParams::damping`]): 1 for medium, 0.5 for fast and ultrafast, whose fewer steps a
    /// stronger damping slows.
    pub fn params(self) -> DisParams {
        let (finest_scale, patch_stride, grad_descent_iters, refinement_iters, damping) = match self
        {
            DisPreset::UltraFast => (2, 4, 12, 0, 0.5),
            DisPreset::Fast => (2, 4, 16, 5, 0.5),
            DisPreset::Medium => (1, 3, 25, 5, 1.0),
        };
        DisParams {
            finest_scale,
            patch_size: 8,
            patch_stride,
            grad_descent_iters,
            refinement_iters,
            damping,
            ..DisParams::default()
        }
    }
}

/// Parameters of [`Recorder::dis_flow`], named as OpenCV's; the default is the `Fast` preset
/// (as `cv2.DISOpticalFlow_create()`). Everything is OpenCV's but [`DisParams::damping`],
/// gpucv's own (0 gives OpenCV's flow).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisParams {
    /// The finest level computed (the flow is found at `1 / 2^finest_scale` of the frame
    /// and resized up).
    pub finest_scale: u32,
    /// Patch side, 4 to 16 pixels.
    pub patch_size: u32,
    /// Distance between patches, 1 to `patch_size - 1` pixels.
    pub patch_stride: u32,
    /// Gauss-Newton iterations per patch and level, shared by the two passes (each takes
    /// half, rounded down, as OpenCV's: 1 leaves the candidates' choice alone).
    pub grad_descent_iters: u32,
    /// Fixed-point iterations of the variational refinement per level (0: none); each runs
    /// 5 red-black SOR sweeps.
    pub refinement_iters: u32,
    /// Smoothness weight of the refinement.
    pub alpha: f32,
    /// Gradient constancy weight.
    pub gamma: f32,
    /// Brightness constancy weight.
    pub delta: f32,
    /// The refinement's robust penalty's epsilon (OpenCV's 0.01).
    pub epsilon: f32,
    /// gpucv's damping of each patch's Gauss-Newton step, as the slope in grey levels per
    /// pixel that every pixel of a patch is taken to have on top of its own (Tikhonov: `64 *
    /// damping^2` per pixel added to the diagonal of the patch Hessian of unscaled Sobel
    /// derivatives). Patches without texture (a flat sky) then stay near where the pyramid
    /// and their neighbours start them instead of drifting with the noise; textured patches
    /// are barely changed. 0 is OpenCV's undamped step (and its flow); medium takes 1, fast
    /// and ultrafast 0.5.
    pub damping: f32,
}

impl Default for DisParams {
    fn default() -> Self {
        DisParams {
            finest_scale: 2,
            patch_size: 8,
            patch_stride: 4,
            grad_descent_iters: 16,
            refinement_iters: 5,
            alpha: 20.0,
            gamma: 10.0,
            delta: 5.0,
            epsilon: 0.01,
            damping: 0.5,
        }
    }
}

/// Stripes of patch rows of the CPU shape's search, as OpenCV's (propagation does not cross
/// them).
const STRIPES: u32 = 8;
/// The refinement's SOR sweeps per fixed-point iteration, over-relaxation, the penalty's
/// epsilon and the gradient normalisation's zeta, as OpenCV's.
const SOR_SWEEPS: u32 = 5;
/// Pixels of one colour an invocation of `flow/var_sor_stream` takes along a row.
const SOR_SEG: u32 = 16;
const OMEGA: f32 = 1.6;
const ZETA: f32 = 0.1;

impl DisParams {
    fn check(&self) -> Result<()> {
        let p = self;
        if !(4..=16).contains(&p.patch_size) {
            return Err(Error::param(
                "patch size",
                format!(
                    "the patch side must be 4 to 16 pixels, got {}",
                    p.patch_size
                ),
            ));
        }
        if p.patch_stride == 0 || p.patch_stride >= p.patch_size {
            return Err(Error::param(
                "patch stride",
                format!(
                    "the patch stride must be 1 to {} pixels (below the patch side), got {}",
                    p.patch_size - 1,
                    p.patch_stride
                ),
            ));
        }
        if !(1..=200).contains(&p.grad_descent_iters) {
            return Err(Error::param(
                "iterations",
                format!(
                    "1 to 200 gradient descent iterations, got {}",
                    p.grad_descent_iters
                ),
            ));
        }
        if p.refinement_iters > 100 {
            return Err(Error::param(
                "refinement iterations",
                format!("0 to 100 refinement iterations, got {}", p.refinement_iters),
            ));
        }
        for (name, v) in [("alpha", p.alpha), ("gamma", p.gamma), ("delta", p.delta)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::param(
                    name,
                    format!("the refinement weight {name} must be a number of 0 or more, got {v}"),
                ));
            }
        }
        if !(p.damping.is_finite() && (0.0..=255.0).contains(&p.damping)) {
            return Err(Error::param(
                "damping",
                format!(
                    "the damping must be 0 to 255 grey levels per pixel, got {}",
                    p.damping
                ),
            ));
        }
        if !(p.epsilon.is_finite() && p.epsilon > 0.0) {
            return Err(Error::param(
                "epsilon",
                format!(
                    "the refinement's epsilon must be a positive number, got {}",
                    p.epsilon
                ),
            ));
        }
        Ok(())
    }

    /// Whether [`Recorder::dis_flow`] takes a `w x h` frame (see [`DisParams::scales`]).
    pub fn supports(&self, w: u32, h: u32) -> bool {
        self.scales(w, h).is_some()
    }

    /// The parameters and the coarsest scale OpenCV runs a `w x h` frame with: these, where
    /// the frame has a level at `finest_scale`; else, as OpenCV's
    /// `autoSelectPatchSizeAndScales`, the coarsest scale from the width, 8-pixel patches
    /// (12 for finest scales 3 and 4) and a finer finest scale. None where even that leaves
    /// a level without a whole patch (OpenCV fails there, or crashes).
    pub fn scales(&self, w: u32, h: u32) -> Option<(DisParams, u32)> {
        if self.patch_size == 0 {
            return None;
        }
        let coarsest = self.coarsest_scale(w, h);
        if coarsest < 0 {
            return None;
        }
        if coarsest >= i64::from(self.finest_scale) {
            return Some((*self, coarsest as u32));
        }
        let (psz, below) = match self.finest_scale {
            3 => (12u32, 4i64),
            4 => (12, 5),
            _ => (8, 2),
        };
        let coarsest = ((2.0 * f64::from(w) / (5.0 * f64::from(psz))).log2().floor() as i64).max(0);
        let p = DisParams {
            patch_size: psz,
            finest_scale: (coarsest - below).max(0) as u32,
            ..*self
        };
        let c = coarsest as u32;
        if c > 16 || (w >> c) < psz || (h >> c) < psz || p.patch_stride >= psz {
            return None;
        }
        Some((p, c))
    }

    /// OpenCV's coarsest level for a `w x h` frame.
    fn coarsest_scale(&self, w: u32, h: u32) -> i64 {
        let psz = f64::from(self.patch_size);
        let by_largest =
            ((f64::from(w.max(h)) / (4.0 * psz)).ln() / std::f64::consts::LN_2 + 0.5) as i64;
        let by_smallest = match w.min(h) / self.patch_size {
            0 => -1,
            n => (f64::from(n).ln() / std::f64::consts::LN_2) as i64,
        };
        by_largest.min(by_smallest)
    }
}

/// Pixels along a row an invocation of the per-pixel DIS kernels takes on CPU adapters.
const CPU_SEG: u32 = 8;

/// The specialisation of the per-pixel DIS kernels (SEG pixels an invocation) for an adapter
/// shape, and the workgroups that cover a `w x h` level with it.
fn seg_spec(cpu: bool) -> Spec {
    Spec::plain().with("SEG", SpecValue::U32(if cpu { CPU_SEG } else { 1 }))
}

fn seg_groups(cpu: bool, w: u32, h: u32) -> [u32; 3] {
    let seg = if cpu { CPU_SEG } else { 1 };
    [w.div_ceil(16 * seg), h.div_ceil(16), 1]
}

/// The whole factor by which `flow/dis_upsample` on CPU adapters resizes `from` to `to`
/// where it has one that its shared-tap path takes (a power of two up to `CPU_SEG`, the same
/// in both directions), else `None`.
fn upsample_step(cpu: bool, from: (u32, u32), to: (u32, u32)) -> Option<u32> {
    let f = to.0 / from.0.max(1);
    (cpu && f.is_power_of_two() && f <= CPU_SEG && to.0 == f * from.0 && to.1 == f * from.1)
        .then_some(f)
}

/// The specialisation of `flow/dis_upsample`: the shape's segment, and the shared-tap path's
/// factor where it applies.
fn upsample_spec(cpu: bool, step: Option<u32>) -> Spec {
    seg_spec(cpu)
        .with("STEP", SpecValue::U32(step.unwrap_or(1)))
        .with("EXACT", SpecValue::U32(u32::from(step.is_some())))
}

/// The specialisation of `flow/dis_shrink` for the shape and the factor (2 or 4).
fn shrink_spec(cpu: bool, f: u32) -> Spec {
    seg_spec(cpu).with("F", SpecValue::U32(f))
}

/// The specialisation of the patch search kernels for a patch side.
fn search_spec(patch_size: u32) -> Spec {
    Spec::plain().with("PSZ", SpecValue::I32(patch_size as i32))
}

impl Recorder<'_> {
    /// Dense optical flow from `prev` to `next` (same size, grey, 0..255) by dense inverse
    /// search: `cv2.DISOpticalFlow_create(preset).calc(prev, next, None)` with OpenCV's
    /// parameters. As OpenCV's 8-bit frames, the frames (and every level) are taken rounded
    /// to integers and saturated to 0..255; the inputs are left as they are. Returns `(u, v, 0, 0)` per pixel with `next(x + u, y + v) ~ prev(x, y)`.
    pub fn dis_flow(
        &mut self,
        prev: &GpuImage<Gray>,
        next: &GpuImage<Gray>,
        params: &DisParams,
    ) -> Result<GpuImage<Rgba>> {
        prev.same_size(next, "DIS flow (the two frames)")?;
        params.check()?;
        let (w, h) = (prev.width(), prev.height());
        let Some((chosen, coarsest)) = params.scales(w, h) else {
            return Err(Error::param(
                "frame size",
                format!(
                    "a {w}x{h} frame is too small for DIS with {}-pixel patches: a level would \
                     not hold a whole patch",
                    params.patch_size
                ),
            ));
        };
        let params = &chosen;
        self.input(prev, "dis_flow")?;
        self.input(next, "dis_flow")?;
        // The levels finest_scale..=coarsest, area averages as OpenCV's.
        let fs = params.finest_scale;
        let mut frames: Vec<(GpuImage<Gray>, GpuImage<Gray>)> = Vec::new();
        let (mut lw, mut lh) = (w >> fs, h >> fs);
        for level in fs..=coarsest {
            let (pa, pb) = frames.last().map_or((prev, next), |(a, b)| (a, b));
            let from = (pa.width(), pa.height());
            let pair = if frames.is_empty() && fs == 0 {
                // The frames themselves, copied to be rounded (the packed levels of
                // flow/dis_grad hold integers 0..255, as OpenCV's 8-bit frames).
                let (a, b) = (self.copy_of(prev)?, self.copy_of(next)?);
                self.round_level(&a, false)?;
                self.round_level(&b, false)?;
                (a, b)
            } else if from == (2 * lw, 2 * lh) || from == (4 * lw, 4 * lh) {
                // Halving or quartering: the area mean and OpenCV's rounding of it in one
                // pass.
                let f = from.0 / lw;
                (self.shrink_level(pa, f)?, self.shrink_level(pb, f)?)
            } else {
                // Other ratios: the area mean, rounded to even as OpenCV's cvRound.
                let a = self.resize(pa, lw, lh, Interp::Area)?;
                let b = self.resize(pb, lw, lh, Interp::Area)?;
                self.round_level(&a, false)?;
                self.round_level(&b, false)?;
                (a, b)
            };
            frames.push(pair);
            if level < coarsest {
                lw /= 2;
                lh /= 2;
            }
        }
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let spec = search_spec(params.patch_size);
        let per_pixel = seg_spec(cpu);
        let grad_pipe = self.gpu.pipeline(Kernel::DisGrad, &per_pixel)?;
        let search_pipe = if cpu {
            self.gpu.pipeline(Kernel::DisSearch, &spec)?
        } else {
            self.gpu.pipeline(Kernel::DisSearchGroup, &spec)?
        };
        let densify_pipe = self.gpu.pipeline(Kernel::DisDensify, &per_pixel)?;
        let mut flow: Option<(GpuImage<Complex>, Option<GpuImage<Complex>>)> = None;
        for (a, b) in frames.iter().rev() {
            let (lw, lh) = (a.width(), a.height());
            let groups = seg_groups(cpu, lw, lh);
            // The level's starting flow: zero at the coarsest, else the coarser one's doubled.
            let start = match flow.take() {
                None => {
                    let s = self.output::<Rgba>(lw, lh)?;
                    self.encoder().clear_buffer(s.buffer(), 0, None);
                    s
                }
                Some((f, inc)) => self.upsample_flow(&f, inc.as_ref(), (lw, lh), 2.0)?,
            };
            let u = self.uniform(bytemuck::cast_slice(&[lw, lh, 0, 0]));
            let packed = self.output::<Rgba8>(lw, lh)?;
            let bind = self.bind_group(
                &grad_pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    a.binding(),
                    packed.binding(),
                ],
            );
            self.run("dis_gradient", &[(grad_pipe.clone(), bind, groups)]);
            // The patch search, two passes.
            let (psz, st) = (params.patch_size, params.patch_stride);
            let ws = 1 + (lw - psz) / st;
            let hs = 1 + (lh - psz) / st;
            let iters = params.grad_descent_iters / 2;
            let stripe_rows = if cpu { hs.div_ceil(STRIPES) } else { 1 };
            let stripes = if cpu { STRIPES } else { hs };
            let search_groups = if cpu {
                [STRIPES.div_ceil(4), 1, 1]
            } else {
                [hs, 1, 1]
            };
            // The CPU shape reads the next frame as padded bytes (flow/dis_next_bytes).
            let bytes = if cpu {
                Some(self.next_bytes(b, psz)?)
            } else {
                None
            };
            let byte_row_words = bytes.as_ref().map_or(0, |(_, words)| *words);
            let forward = self.output::<Rgba>(ws, hs)?;
            let backward = self.output::<Rgba>(ws, hs)?;
            let mut dispatches = Vec::new();
            for (pass, src, dst) in [(0u32, &forward, &forward), (1, &forward, &backward)] {
                let words: [u32; 12] = [
                    lw,
                    lh,
                    ws,
                    hs,
                    st,
                    iters,
                    u32::from(pass == 0),
                    if pass == 0 { 1 } else { -1i32 as u32 },
                    stripe_rows,
                    stripes,
                    byte_row_words,
                    // A Sobel derivative is 8 per grey level of slope.
                    (64.0 * params.damping * params.damping).to_bits(),
                ];
                let u = self.uniform(bytemuck::cast_slice(&words));
                // The first pass reads no earlier flows: `src` is bound to the level's start.
                let src = if pass == 0 { &start } else { src };
                let next = match &bytes {
                    Some((img, _)) => img.binding(),
                    None => b.binding(),
                };
                let bind = self.bind_group(
                    &search_pipe,
                    &[
                        u.buffer().as_entire_buffer_binding(),
                        packed.binding(),
                        next,
                        start.binding(),
                        src.binding(),
                        dst.binding(),
                    ],
                );
                dispatches.push((search_pipe.clone(), bind, search_groups));
            }
            // Each pass visits every patch in order (a stripe or a row is sequential).
            let per_lane = if cpu {
                u64::from(stripe_rows * ws)
            } else {
                u64::from(ws)
            };
            self.run_looped(
                "dis_search",
                &dispatches,
                per_lane * u64::from(iters + 3),
                Some("spatial propagation visits the patches of a stripe in order"),
            );
            // Densification.
            let dense = self.output::<Complex>(lw, lh)?;
            let u = self.uniform(bytemuck::cast_slice(&[lw, lh, ws, hs, psz, st, 0, 0]));
            let bind = self.bind_group(
                &densify_pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    packed.binding(),
                    b.binding(),
                    backward.binding(),
                    dense.binding(),
                ],
            );
            self.run("dis_densify", &[(densify_pipe.clone(), bind, groups)]);
            let inc = if params.refinement_iters > 0 {
                Some(self.refine_flow(&packed, b, &dense, params)?)
            } else {
                None
            };
            flow = Some((dense, inc));
        }
        let (f, inc) = flow.expect("at least one level");
        self.upsample_flow(&f, inc.as_ref(), (w, h), (1u32 << fs) as f32)
    }

    /// The level at `1 / f` of the size of `img` (exactly; `f` 2 or 4), rounded as OpenCV's
    /// 8-bit levels (`flow/dis_shrink`): what `resize(img, Interp::Area)` and `round_level`
    /// give.
    fn shrink_level(&mut self, img: &GpuImage<Gray>, f: u32) -> Result<GpuImage<Gray>> {
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let pipe = self.gpu.pipeline(Kernel::DisShrink, &shrink_spec(cpu, f))?;
        let (w, h) = (img.width() / f, img.height() / f);
        let out = self.output::<Gray>(w, h)?;
        let u = self.uniform(bytemuck::cast_slice(&[w, h]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                img.binding(),
                out.binding(),
            ],
        );
        self.run("resize", &[(pipe, bind, seg_groups(cpu, w, h))]);
        Ok(out)
    }

    /// A copy of `img` (the recording's own, to be changed in place).
    fn copy_of(&mut self, img: &GpuImage<Gray>) -> Result<GpuImage<Gray>> {
        let out = self.output::<Gray>(img.width(), img.height())?;
        let bytes = u64::from(img.width()) * u64::from(img.height()) * 4;
        self.encoder()
            .copy_buffer_to_buffer(img.buffer(), 0, out.buffer(), 0, bytes);
        Ok(out)
    }

    /// A level of the next frame as bytes, rows padded by `pad` replicated columns on each
    /// side (`flow/dis_next_bytes`), and the words of a row.
    fn next_bytes(&mut self, img: &GpuImage<Gray>, pad: u32) -> Result<(GpuImage<Rgba8>, u32)> {
        let pipe = self.gpu.pipeline(Kernel::DisNextBytes, &Spec::plain())?;
        let (w, h) = (img.width(), img.height());
        // Every byte a patch row can start at (1 ..= w - 1 + pad), and PSZ + 1 after it.
        let words = (w + 2 * pad + 3).div_ceil(4) + 1;
        let out = self.output::<Rgba8>(words, h)?;
        let u = self.uniform(bytemuck::cast_slice(&[w, h, pad, words]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                img.binding(),
                out.binding(),
            ],
        );
        self.run(
            "dis_next_bytes",
            &[(pipe, bind, [words.div_ceil(16), h.div_ceil(16), 1])],
        );
        Ok((out, words))
    }

    /// Rounds a level to integers 0..255 in place (`flow/dis_round`).
    fn round_level(&mut self, img: &GpuImage<Gray>, half_up: bool) -> Result<()> {
        let pipe = self.gpu.pipeline(Kernel::DisRound, &Spec::plain())?;
        let n = img.width() * img.height();
        let groups = n.div_ceil(256);
        let gx = groups.min(65535);
        let u = self.uniform(bytemuck::cast_slice(&[n, u32::from(half_up), gx * 256, 0]));
        let bind = self.bind_group(
            &pipe,
            &[u.buffer().as_entire_buffer_binding(), img.binding()],
        );
        self.run("dis_round", &[(pipe, bind, [gx, groups.div_ceil(gx), 1])]);
        Ok(())
    }

    /// `factor * resize(flow + inc, size, INTER_LINEAR)` (`flow/dis_upsample`).
    fn upsample_flow(
        &mut self,
        flow: &GpuImage<Complex>,
        inc: Option<&GpuImage<Complex>>,
        size: (u32, u32),
        factor: f32,
    ) -> Result<GpuImage<Rgba>> {
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let step = upsample_step(cpu, (flow.width(), flow.height()), size);
        self.upsample_with(step, flow, inc, size, factor)
    }

    /// [`Recorder::upsample_flow`] by the shared-tap path of factor `step` (which must be
    /// [`upsample_step`]'s for the sizes) or, with `None`, the general one.
    fn upsample_with(
        &mut self,
        step: Option<u32>,
        flow: &GpuImage<Complex>,
        inc: Option<&GpuImage<Complex>>,
        size: (u32, u32),
        factor: f32,
    ) -> Result<GpuImage<Rgba>> {
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let pipe = &self
            .gpu
            .pipeline(Kernel::DisUpsample, &upsample_spec(cpu, step))?;
        let out = self.output::<Rgba>(size.0, size.1)?;
        let words: [u32; 8] = [
            flow.width(),
            flow.height(),
            size.0,
            size.1,
            (flow.width() as f32 / size.0 as f32).to_bits(),
            (flow.height() as f32 / size.1 as f32).to_bits(),
            factor.to_bits(),
            u32::from(inc.is_some()),
        ];
        let u = self.uniform(bytemuck::cast_slice(&words));
        let bind = self.bind_group(
            pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                flow.binding(),
                inc.unwrap_or(flow).binding(),
                out.binding(),
            ],
        );
        self.run(
            "dis_upsample",
            &[(
                pipe.clone(),
                bind,
                seg_groups(self.gpu.shape() == KernelShape::Cpu, size.0, size.1),
            )],
        );
        Ok(out)
    }

    /// The variational refinement of `flow` on one level: returns the increment dW.
    fn refine_flow(
        &mut self,
        packed: &GpuImage<Rgba8>,
        next: &GpuImage<Gray>,
        flow: &GpuImage<Complex>,
        params: &DisParams,
    ) -> Result<GpuImage<Complex>> {
        let (w, h) = (flow.width(), flow.height());
        // CPU adapters take several pixels an invocation along a row (SOR_SEG of a colour in
        // the SOR); GPUs one.
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let groups = seg_groups(cpu, w, h);
        let per_pixel = seg_spec(cpu);
        let warp_pipe = self.gpu.pipeline(Kernel::VarWarp, &per_pixel)?;
        let derivs_pipe = self.gpu.pipeline(Kernel::VarDerivs, &per_pixel)?;
        let terms_pipe = self.gpu.pipeline(Kernel::VarTerms, &per_pixel)?;
        let sor_pipe = if cpu {
            self.gpu.pipeline(Kernel::VarSorStream, &Spec::plain())?
        } else {
            self.gpu.pipeline(Kernel::VarSor, &Spec::plain())?
        };
        let first = self.output::<Rgba>(w, h)?;
        let iz = self.output::<Gray>(w, h)?;
        let second = self.output::<Rgba>(w, h)?;
        let size = self.uniform(bytemuck::cast_slice(&[w, h, 0, 0]));
        let warp_bind = self.bind_group(
            &warp_pipe,
            &[
                size.buffer().as_entire_buffer_binding(),
                packed.binding(),
                next.binding(),
                flow.binding(),
                first.binding(),
                iz.binding(),
            ],
        );
        let derivs_bind = self.bind_group(
            &derivs_pipe,
            &[
                size.buffer().as_entire_buffer_binding(),
                first.binding(),
                iz.binding(),
                second.binding(),
            ],
        );
        self.run(
            "var_derivatives",
            &[
                (warp_pipe, warp_bind, groups),
                (derivs_pipe, derivs_bind, groups),
            ],
        );
        let inc = self.output::<Complex>(w, h)?;
        self.encoder().clear_buffer(inc.buffer(), 0, None);
        let lhs = self.output::<Rgba>(w, h)?;
        let rhs = self.output::<Rgba>(w, h)?;
        let terms_u = self.uniform(bytemuck::cast_slice(&[
            w,
            h,
            params.alpha.to_bits(),
            params.gamma.to_bits(),
            params.delta.to_bits(),
            (params.epsilon * params.epsilon).to_bits(),
            (ZETA * ZETA).to_bits(),
            0,
        ]));
        let terms_bind = self.bind_group(
            &terms_pipe,
            &[
                terms_u.buffer().as_entire_buffer_binding(),
                first.binding(),
                second.binding(),
                flow.binding(),
                inc.binding(),
                lhs.binding(),
                rhs.binding(),
            ],
        );
        let sor_groups = if cpu {
            [(w.div_ceil(2 * SOR_SEG) * h).div_ceil(64), 1, 1]
        } else {
            [w.div_ceil(2).div_ceil(16), h.div_ceil(16), 1]
        };
        let mut sor = Vec::new();
        for parity in [0u32, 1] {
            let u = self.uniform(bytemuck::cast_slice(&[w, h, parity, OMEGA.to_bits()]));
            let bind = self.bind_group(
                &sor_pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    lhs.binding(),
                    rhs.binding(),
                    inc.binding(),
                ],
            );
            sor.push((sor_pipe.clone(), bind, sor_groups));
        }
        for _ in 0..params.refinement_iters {
            self.run(
                "var_terms",
                &[(terms_pipe.clone(), terms_bind.clone(), groups)],
            );
            let mut sweeps = Vec::new();
            for _ in 0..SOR_SWEEPS {
                sweeps.extend(sor.iter().cloned());
            }
            self.run("var_sor", &sweeps);
        }
        Ok(inc)
    }
}

/// Every specialisation of the DIS kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    (4..=16)
        .flat_map(|p| {
            [
                (Kernel::DisSearch, search_spec(p)),
                (Kernel::DisSearchGroup, search_spec(p)),
            ]
        })
        .chain(
            [
                Kernel::DisRound,
                Kernel::DisNextBytes,
                Kernel::VarSor,
                Kernel::VarSorStream,
            ]
            .into_iter()
            .map(|k| (k, Spec::plain())),
        )
        .chain(
            [false, true]
                .into_iter()
                .map(|cpu| (Kernel::DisUpsample, upsample_spec(cpu, None)))
                .chain([1, 2, 4, 8].map(|f| (Kernel::DisUpsample, upsample_spec(true, Some(f))))),
        )
        .chain(
            [2, 4]
                .into_iter()
                .flat_map(|f| [false, true].map(|cpu| (Kernel::DisShrink, shrink_spec(cpu, f)))),
        )
        .chain(
            [
                Kernel::DisGrad,
                Kernel::DisDensify,
                Kernel::VarWarp,
                Kernel::VarDerivs,
                Kernel::VarTerms,
            ]
            .into_iter()
            .flat_map(|k| [(k, seg_spec(false)), (k, seg_spec(true))]),
        )
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{upsample_step, CPU_SEG};
    use crate::geometry::Interp;
    use crate::gpu::{Gpu, GpuOptions, KernelShape};
    use crate::image::{Complex, GpuImage, Gray};

    /// A context whose kernels take `shape`.
    fn gpu_of(shape: KernelShape) -> Gpu {
        Gpu::with_options(GpuOptions {
            shape: Some(shape),
            ..Default::default()
        })
        .unwrap()
    }

    /// Halving and quartering a level in one pass (`flow/dis_shrink`) gives what the area
    /// resize and the rounding pass give, to the bit, in both shapes: on integer levels and on
    /// float frames (non-integer values, exact halves, values past 0..255).
    #[test]
    fn shrinking_a_level_is_the_area_resize_rounded() {
        for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
            let gpu = gpu_of(shape);
            for (w, h, f) in [
                (1u32, 1u32, 2u32),
                (9, 5, 2),
                (37, 6, 2),
                (3, 2, 4),
                (11, 7, 4),
            ] {
                let (sw, sh) = (w * f, h * f);
                let n = (sw * sh) as usize;
                let integers: Vec<f32> = (0..n).map(|i| ((i * 2654435761) % 256) as f32).collect();
                let floats: Vec<f32> = (0..n)
                    .map(|i| match i % 5 {
                        0 => ((i * 7919) % 300) as f32 - 20.0,
                        1 => ((i * 31) % 256) as f32 + 0.5,
                        _ => ((i * 2654435761) % 25600) as f32 * 0.0137,
                    })
                    .collect();
                for data in [integers, floats] {
                    let img = GpuImage::<Gray>::from_slice(&gpu, sw, sh, &data).unwrap();
                    let mut rec = gpu.recorder();
                    let fused = rec.shrink_level(&img, f).unwrap();
                    let resized = rec.resize(&img, w, h, Interp::Area).unwrap();
                    rec.round_level(&resized, f == 2).unwrap();
                    rec.submit().unwrap();
                    let fused = fused.download(&gpu).unwrap();
                    let resized = resized.download(&gpu).unwrap();
                    assert_eq!(
                        (fused.len(), resized.len()),
                        ((w * h) as usize, (w * h) as usize)
                    );
                    for (i, (a, b)) in fused.iter().zip(&resized).enumerate() {
                        assert_eq!(
                            a.to_bits(),
                            b.to_bits(),
                            "{shape:?} {sw}x{sh} / {f}: pixel {i}: {a} against {b}"
                        );
                    }
                }
            }
        }
    }

    /// OpenCV's INTER_LINEAR of a two-channel field (pixel centres, taps clamped), in f64.
    fn resize_linear(f: &[[f32; 2]], w: usize, h: usize, tw: usize, th: usize) -> Vec<[f64; 2]> {
        let (sx, sy) = (w as f64 / tw as f64, h as f64 / th as f64);
        let at = |x: i64, y: i64, c: usize| {
            let x = x.clamp(0, w as i64 - 1) as usize;
            let y = y.clamp(0, h as i64 - 1) as usize;
            f64::from(f[y * w + x][c])
        };
        let mut out = Vec::with_capacity(tw * th);
        for y in 0..th {
            for x in 0..tw {
                let px = (x as f64 + 0.5) * sx - 0.5;
                let py = (y as f64 + 0.5) * sy - 0.5;
                let (qx, qy) = (px.floor(), py.floor());
                let (tx, ty) = (px - qx, py - qy);
                let (x0, y0) = (qx as i64, qy as i64);
                let v = |c| {
                    let top = at(x0, y0, c) * (1.0 - tx) + at(x0 + 1, y0, c) * tx;
                    let bottom = at(x0, y0 + 1, c) * (1.0 - tx) + at(x0 + 1, y0 + 1, c) * tx;
                    top * (1.0 - ty) + bottom * ty
                };
                out.push([v(0), v(1)]);
            }
        }
        out
    }

    /// The CPU shape's shared-tap up-sampling (frames exactly 1, 2, 4 or 8 times the field)
    /// gives the general path's values exactly, and both are cv2.resize's INTER_LINEAR of
    /// flow + increment times the factor (to 1e-5 px); other sizes take the general path.
    #[test]
    fn shared_tap_upsampling_is_the_general_resize() {
        let gpu = gpu_of(KernelShape::Cpu);
        assert_eq!(upsample_step(true, (5, 3), (11, 6)), None);
        assert_eq!(upsample_step(true, (5, 3), (10, 7)), None);
        assert_eq!(upsample_step(true, (5, 3), (15, 9)), None);
        assert_eq!(upsample_step(true, (2, 2), (32, 32)), None);
        assert_eq!(upsample_step(false, (5, 3), (10, 6)), None);
        for (w, h, f) in [
            (5usize, 3usize, 2usize),
            (7, 4, 4),
            (3, 2, 8),
            (9, 5, 1),
            (13, 7, 2),
        ] {
            let (tw, th) = (w * f, h * f);
            assert_eq!(
                upsample_step(true, (w as u32, h as u32), (tw as u32, th as u32)),
                Some(f as u32)
            );
            assert!(f as u32 <= CPU_SEG);
            let flow: Vec<[f32; 2]> = (0..w * h)
                .map(|i| {
                    [
                        ((i * 37) % 23) as f32 * 0.37 - 4.0,
                        ((i * 11) % 17) as f32 * -0.21,
                    ]
                })
                .collect();
            let inc: Vec<[f32; 2]> = (0..w * h)
                .map(|i| [((i * 7) % 5) as f32 * 0.01, ((i * 3) % 7) as f32 * -0.02])
                .collect();
            let sum: Vec<[f32; 2]> = flow
                .iter()
                .zip(&inc)
                .map(|(a, b)| [a[0] + b[0], a[1] + b[1]])
                .collect();
            let want = resize_linear(&sum, w, h, tw, th);
            let gf = GpuImage::<Complex>::from_slice(&gpu, w as u32, h as u32, &flow).unwrap();
            let gi = GpuImage::<Complex>::from_slice(&gpu, w as u32, h as u32, &inc).unwrap();
            let mut rec = gpu.recorder();
            let size = (tw as u32, th as u32);
            let shared = rec
                .upsample_with(Some(f as u32), &gf, Some(&gi), size, 2.0)
                .unwrap();
            let general = rec.upsample_with(None, &gf, Some(&gi), size, 2.0).unwrap();
            rec.submit().unwrap();
            let shared = shared.download(&gpu).unwrap();
            let general = general.download(&gpu).unwrap();
            for (i, ((s, g), r)) in shared.iter().zip(&general).zip(&want).enumerate() {
                assert_eq!(s, g, "{w}x{h} x{f}: pixel {i}");
                for c in 0..2 {
                    assert!(
                        (f64::from(s[c]) - 2.0 * r[c]).abs() <= 1e-5,
                        "{w}x{h} x{f}: pixel {i} channel {c}: {} against {}",
                        s[c],
                        2.0 * r[c]
                    );
                }
                assert_eq!((s[2], s[3]), (0.0, 0.0));
            }
        }
    }
}
