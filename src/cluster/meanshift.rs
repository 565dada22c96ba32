//! Mean-shift filtering and segmentation: `cv2.pyrMeanShiftFiltering` ([`Recorder::mean_shift`])
//! and the regions of its output ([`Gpu::mean_shift_segments`]).
//!
//! The filtering follows OpenCV exactly, on 8-bit colour: a pyramid of `max_level` levels
//! (pyrDown, rounded as OpenCV's 8-bit pyrDown), the top level filtered at every pixel, and
//! each level below filtered only near the colour edges of the level above (OpenCV's mask,
//! its offsets included), the rest taking the level above pyrUp'ed. Each pixel's steps run in
//! one invocation (`cluster/meanshift_filter`) with OpenCV's integer arithmetic and rounding;
//! the pyramid is `pyramid/pyr_down` / `pyr_up` (exact on 8-bit values) and
//! `cluster/meanshift_level`. One recording, the levels on the GPU.
//!
//! The segments are the connected regions whose neighbouring colours differ by at most a
//! tolerance in every channel, what OpenCV's mean-shift segmentation sample fills with
//! `cv2.floodFill(loDiff = upDiff = tolerance)`; the union-find of [`Gpu::connected_components`]
//! labels them.

use super::components::{check_labelling, label, Components};
use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Rgba8};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// Parameters of [`Recorder::mean_shift`], as `cv2.pyrMeanShiftFiltering(src, sp, sr,
/// maxLevel=max_level, termcrit=(type, max_iter, epsilon))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanShift {
    /// The spatial window's radius at full size (halved at each level, at least 1).
    pub sp: f64,
    /// The colour window's radius.
    pub sr: f64,
    /// Pyramid levels above the image (0 to 8; cv2's default 1).
    pub max_level: u32,
    /// Most steps a pixel takes (`TERM_CRITERIA_MAX_ITER`, kept within 1..=100), or `None`
    /// for 5.
    pub max_iter: Option<u32>,
    /// Stop when the step's `|dx| + |dy| + squared colour change` is at most this
    /// (`TERM_CRITERIA_EPS`), or `None` for 1.
    pub epsilon: Option<f64>,
}

impl MeanShift {
    /// cv2's defaults for `sp` and `sr`: one pyramid level, 5 steps, epsilon 1.
    pub fn new(sp: f64, sr: f64) -> MeanShift {
        MeanShift {
            sp,
            sr,
            max_level: 1,
            max_iter: Some(5),
            epsilon: Some(1.0),
        }
    }
}

impl Recorder<'_> {
    /// `cv2.pyrMeanShiftFiltering` of an 8-bit colour image (any 3-channel order; alpha
    /// ignored, written as 255): the "posterised" image, bit-exact to OpenCV's.
    pub fn mean_shift(
        &mut self,
        src: &GpuImage<Rgba8>,
        params: &MeanShift,
    ) -> Result<GpuImage<Rgba8>> {
        if !(params.sp.is_finite() && params.sp >= 0.0 && params.sp <= 1000.0) {
            return Err(Error::param(
                "sp",
                format!(
                    "the spatial radius sp is within 0..=1000, got {}",
                    params.sp
                ),
            ));
        }
        if !(params.sr.is_finite() && params.sr >= 0.0 && params.sr <= 1000.0) {
            return Err(Error::param(
                "sr",
                format!("the colour radius sr is within 0..=1000, got {}", params.sr),
            ));
        }
        if params.max_level > 8 {
            return Err(Error::param(
                "max level",
                format!(
                    "mean shift takes 0 to 8 pyramid levels, got {}",
                    params.max_level
                ),
            ));
        }
        self.input(src, "mean_shift")?;
        let max_iter = params.max_iter.unwrap_or(5).clamp(1, 100);
        let eps = params.epsilon.unwrap_or(1.0).max(0.0).floor().min(1e9) as i32;
        // OpenCV's cvRound(sr * sr) and its floor of 16 for the edge mask.
        let isr2 = (params.sr * params.sr)
            .round_ties_even()
            .min(i32::MAX as f64) as i32;
        let isr22 = isr2.max(16);
        let mut levels = vec![src.clone()];
        for _ in 0..params.max_level {
            let last = levels.last().expect("level 0");
            let f = self.unpack_rgba8(last)?;
            let down = self.pyr_down(&f, Border::Reflect101)?;
            levels.push(self.rounded_level(&down)?);
        }
        let top = params.max_level as usize;
        // The rounding table for every count a window can hold; the kernel's sums of
        // positions and colours over a window stay within i32.
        let side = 2 * params.sp.ceil() as u64 + 3;
        let extent = u64::from(src.width().max(src.height()).max(256));
        if side * side * extent >= 1 << 31 {
            return Err(Error::param(
                "sp",
                format!(
                    "a spatial radius sp of {} is too large for a {}x{} image (its window sums \
                     would overflow)",
                    params.sp,
                    src.width(),
                    src.height()
                ),
            ));
        }
        // A pixel's steps run in one invocation: where the driver stops long loops, the
        // window must fit its budget.
        let per_pixel = u64::from(max_iter) * side * (side + 1) + 81;
        if let Some(budget) = self.gpu.loop_budget() {
            if per_pixel > u64::from(budget) {
                return Err(Error::param(
                    "sp",
                    format!(
                        "a spatial radius sp of {} with {max_iter} steps needs {per_pixel} loop \
                         steps a pixel; this driver stops loops after {budget} (a Mesa lavapipe \
                         older than 25): a smaller sp or fewer steps",
                        params.sp
                    ),
                ));
            }
        }
        let most = (side * side).min(u64::from(src.width()) * u64::from(src.height()));
        let ties = self.upload_ties(most as u32)?;
        let k = (max_iter, eps, isr2, isr22);
        let mut dst = self.mean_shift_level(&levels[top], None, top, params, k, &ties)?;
        for level in (0..top).rev() {
            let (w, h) = (levels[level].width(), levels[level].height());
            let f = self.unpack_rgba8(&dst)?;
            let up = self.pyr_up_to(&f, w, h)?;
            let up = self.rounded_level(&up)?;
            dst =
                self.mean_shift_level(&levels[level], Some((&dst, &up)), level, params, k, &ties)?;
        }
        Ok(dst)
    }

    /// For n in 0..=most, the error `n M - 2^p` of the double `1. / n = M 2^-p` (M of 53
    /// bits) and `p - 52`: what `cluster/meanshift_filter` needs to round `sum * (1. / n)` at
    /// exact halves as OpenCV's doubles do. Two words a count.
    fn upload_ties(&mut self, most: u32) -> Result<GpuImage<Rgba8>> {
        let mut words: Vec<[u8; 4]> = Vec::with_capacity(2 * most as usize + 2);
        for n in 0..=most {
            let (d, shift) = if n == 0 {
                (0i64, 0i64)
            } else {
                let inv = 1.0f64 / f64::from(n);
                let bits = inv.to_bits();
                let exp = ((bits >> 52) & 0x7ff) as i64 - 1075;
                let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
                // inv = m 2^exp, so p = -exp.
                let p = -exp;
                let d = i128::from(n) * i128::from(m) - (1i128 << p);
                (d as i64, p - 52)
            };
            words.push((d as i32).to_le_bytes());
            words.push((shift as i32).to_le_bytes());
        }
        // Rows of 4096 words (the kernel indexes the words as one array).
        let total = words.len() as u32;
        let (w, h) = (total.min(4096), total.div_ceil(4096));
        words.resize((w * h) as usize, [0; 4]);
        GpuImage::<Rgba8>::from_slice(self.gpu, w, h, &words)
    }

    /// A pyramid level (four f32 channels) as packed RGBA8, rounded half up.
    fn rounded_level(&mut self, src: &GpuImage<crate::image::Rgba>) -> Result<GpuImage<Rgba8>> {
        let (w, h) = (src.width(), src.height());
        let out = self.output::<Rgba8>(w, h)?;
        let count = w * h;
        let groups = count.div_ceil(256);
        let gx = groups.min(65535);
        let pipe = self.gpu.pipeline(Kernel::MeanShiftLevel, &Spec::plain())?;
        let u = self.uniform(bytemuck::cast_slice(&[count, gx * 256, 0, 0]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                src.binding(),
                out.binding(),
            ],
        );
        self.run(
            "meanshift_level",
            &[(pipe, bind, [gx, groups.div_ceil(gx), 1])],
        );
        Ok(out)
    }

    /// One level filtered: `above` is the filtered level above and its pyrUp'ed copy.
    fn mean_shift_level(
        &mut self,
        src: &GpuImage<Rgba8>,
        above: Option<(&GpuImage<Rgba8>, &GpuImage<Rgba8>)>,
        level: usize,
        params: &MeanShift,
        (max_iter, eps, isr2, isr22): (u32, i32, i32, i32),
        ties: &GpuImage<Rgba8>,
    ) -> Result<GpuImage<Rgba8>> {
        let (w, h) = (src.width(), src.height());
        let out = self.output::<Rgba8>(w, h)?;
        let sp = ((params.sp as f32) / (1u32 << level) as f32).max(1.0);
        let (cw, ch) = above.map_or((0, 0), |(c, _)| (c.width(), c.height()));
        let words: [u32; 12] = [
            w,
            h,
            cw,
            ch,
            sp.to_bits(),
            isr2 as u32,
            isr22 as u32,
            max_iter,
            eps as u32,
            u32::from(above.is_none()),
            0,
            0,
        ];
        let pipe = self.gpu.pipeline(Kernel::MeanShiftFilter, &Spec::plain())?;
        let u = self.uniform(bytemuck::cast_slice(&words));
        let (coarse, up) = above.unwrap_or((src, src));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                src.binding(),
                coarse.binding(),
                up.binding(),
                out.binding(),
                ties.binding(),
            ],
        );
        let side = 2 * (sp.round() as u64) + 1;
        self.run_looped(
            "mean_shift",
            &[(pipe, bind, [w.div_ceil(8), h.div_ceil(8), 1])],
            u64::from(max_iter) * side * side,
            None,
        );
        Ok(out)
    }
}

impl Gpu {
    /// The regions of a mean-shift-filtered image (or any 8-bit colour image): pixels
    /// joined where neighbouring colours differ by at most `tolerance` in every channel,
    /// 4- or 8-connected, labelled 1, 2, ... in the raster order of their first pixel (no
    /// background: label 0 is absent), with [`Gpu::connected_components`]'s statistics.
    pub fn mean_shift_segments(
        &self,
        img: &GpuImage<Rgba8>,
        tolerance: u32,
        connectivity: u32,
    ) -> Result<Components> {
        let (w, h) = (img.width(), img.height());
        check_labelling(connectivity, (w, h), "segments")?;
        let mut rec = self.recorder();
        rec.input(img, "mean_shift_segments")?;
        let pipe = self.pipeline(Kernel::MeanShiftLink, &Spec::plain())?;
        label(
            rec,
            (w, h),
            (pipe, [w, h, connectivity, tolerance.min(255)]),
            img.binding(),
            true,
        )
    }
}

/// The kernels of mean shift, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [
        Kernel::MeanShiftFilter,
        Kernel::MeanShiftLevel,
        Kernel::MeanShiftLink,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect()
}
