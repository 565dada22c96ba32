//! Gaussian pyramids with OpenCV's semantics: `cv2.pyrDown` (5x5 binomial, output
//! `ceil(w / 2) x ceil(h / 2)`) and `cv2.pyrUp` (output `2w x 2h`, or a size within one pixel
//! of it), and a whole pyramid recorded in one submission. Laplacian pyramids (each level minus
//! the next one up-sampled, as OpenCV's tutorials build them) collapse back to their image, and
//! two images blend through them under a mask ([`Recorder::pyramid_blend`]).

mod blend;

use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, PixelKind, Spec};
use crate::recording::{whole_image_spec, Recorder, WholeImage};

/// What a pyramid level must fit in, for the error when it does not.
/// Output rows a `pyramid/pyr_down_stream` invocation owns (four columns each).
const STREAM_ROWS: u32 = 8;

const PYRAMID_BINDING: &str =
    "max_storage_buffer_binding_size (pyramids keep a level in one binding)";

impl Recorder<'_> {
    /// `cv2.pyrDown(src, borderType=border)`: blur with the 5x5 binomial kernel, keep every other
    /// pixel; `ceil(w / 2) x ceil(h / 2)`. OpenCV takes reflect-101 (its default), replicate or
    /// reflect; so does gpucv.
    pub fn pyr_down<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        border: Border,
    ) -> Result<GpuImage<P>> {
        if matches!(border, Border::Constant(_) | Border::Wrap) {
            return Err(Error::param(
                "border",
                "pyrDown takes reflect101, replicate or reflect (as OpenCV)",
            ));
        }
        let size = (src.width().div_ceil(2), src.height().div_ceil(2));
        let params = [
            src.width(),
            src.height(),
            size.0,
            size.1,
            border.code(),
            0,
            0,
            0,
        ];
        self.whole_image_pass(
            // CPU adapters stream 4 x STREAM_ROWS outputs an invocation through registers;
            // GPUs take one output an invocation.
            if self.gpu.shape() == KernelShape::Cpu {
                WholeImage {
                    label: "pyr_down",
                    kernel: Kernel::PyrDownStream,
                    holds: PYRAMID_BINDING,
                    block: (4, STREAM_ROWS),
                }
            } else {
                WholeImage {
                    label: "pyr_down",
                    kernel: Kernel::PyrDown,
                    holds: PYRAMID_BINDING,
                    block: (1, 1),
                }
            },
            src,
            size,
            &params,
            &[],
        )
    }

    /// `cv2.pyrUp(src)`: `2w x 2h`.
    pub fn pyr_up<P: FloatPixel>(&mut self, src: &GpuImage<P>) -> Result<GpuImage<P>> {
        self.pyr_up_to(src, 2 * src.width(), 2 * src.height())
    }

    /// `cv2.pyrUp(src, dstsize=(width, height))`: each side `2n` or, for an odd side of the
    /// level below, `2n - 1` (as OpenCV allows, |size - 2n| <= size % 2).
    pub fn pyr_up_to<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        width: u32,
        height: u32,
    ) -> Result<GpuImage<P>> {
        self.pyr_up_mode(src, (width, height), UpMode::Plain)
    }

    fn pyr_up_mode<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        (width, height): (u32, u32),
        mode: UpMode<'_, P>,
    ) -> Result<GpuImage<P>> {
        let ok = |d: u32, n: u32| d.abs_diff(2 * n) <= d % 2 && d > 0;
        if !ok(width, src.width()) || !ok(height, src.height()) {
            return Err(Error::param(
                "pyrUp size",
                format!(
                    "a {}x{} level goes up to {}x{} (or one less on an odd side), not {width}x{height}",
                    src.width(),
                    src.height(),
                    2 * src.width(),
                    2 * src.height()
                ),
            ));
        }
        let (code, base, label) = match mode {
            UpMode::Plain => (0, None, "pyr_up"),
            UpMode::SubtractFrom(b) => (1, Some(b), "laplacian_level"),
            UpMode::AddTo(b) => (2, Some(b), "collapse_level"),
        };
        let params = [src.width(), src.height(), width, height, code, 0, 0, 0];
        // pyr_up always binds a base level: the source itself when there is none.
        let base = match base {
            Some(b) => {
                if (b.width(), b.height()) != (width, height) {
                    return Err(Error::SizeMismatch(format!(
                        "{label}: the base level is {}x{}, the up-sampled one {width}x{height}",
                        b.width(),
                        b.height()
                    )));
                }
                self.input(b, label)?;
                b
            }
            None => src,
        };
        self.whole_image_pass(
            WholeImage {
                label,
                kernel: Kernel::PyrUp,
                holds: PYRAMID_BINDING,
                block: (1, 1),
            },
            src,
            (width, height),
            &params,
            &[base.binding()],
        )
    }

    /// Levels `0..levels` of the Gaussian pyramid (level 0 is `src`), each the `pyr_down` of the
    /// one before, all recorded into this submission. A level of 1x1 ends what the size allows.
    pub fn gaussian_pyramid<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        levels: u32,
        border: Border,
    ) -> Result<Vec<GpuImage<P>>> {
        let max = max_levels(src.width(), src.height());
        if levels == 0 || levels > max {
            return Err(Error::param(
                "levels",
                format!(
                    "a {}x{} image has 1 to {max} pyramid levels (down to 1x1), not {levels}",
                    src.width(),
                    src.height()
                ),
            ));
        }
        let mut out = vec![src.clone()];
        for _ in 1..levels {
            let next = self.pyr_down(out.last().unwrap(), border)?;
            out.push(next);
        }
        Ok(out)
    }
}

impl Recorder<'_> {
    /// The Laplacian pyramid of `levels` levels: level `i < levels - 1` is Gaussian level `i`
    /// minus `cv2.pyrUp` of Gaussian level `i + 1` (at level `i`'s size), and the last level is
    /// the last Gaussian level. [`Recorder::collapse_laplacian`] returns the image.
    pub fn laplacian_pyramid<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        levels: u32,
        border: Border,
    ) -> Result<Vec<GpuImage<P>>> {
        let gauss = self.gaussian_pyramid(src, levels, border)?;
        let mut out = Vec::with_capacity(gauss.len());
        for pair in gauss.windows(2) {
            let size = (pair[0].width(), pair[0].height());
            out.push(self.pyr_up_mode(&pair[1], size, UpMode::SubtractFrom(&pair[0]))?);
        }
        out.push(gauss.last().unwrap().clone());
        Ok(out)
    }

    /// Rebuilds an image from its Laplacian pyramid: from the smallest level up, each
    /// `cv2.pyrUp` to the next level's size plus that level.
    pub fn collapse_laplacian<P: FloatPixel>(
        &mut self,
        levels: &[GpuImage<P>],
    ) -> Result<GpuImage<P>> {
        let Some(top) = levels.last() else {
            return Err(Error::param("levels", "a pyramid needs at least one level"));
        };
        let mut cur = top.clone();
        for level in levels.iter().rev().skip(1) {
            let size = (level.width(), level.height());
            cur = self.pyr_up_mode(&cur, size, UpMode::AddTo(level))?;
        }
        Ok(cur)
    }
}

/// What `pyr_up` writes: the up-sampled level, or a base level minus or plus it.
enum UpMode<'a, P: FloatPixel> {
    Plain,
    SubtractFrom(&'a GpuImage<P>),
    AddTo(&'a GpuImage<P>),
}

/// Levels a pyramid of a `w x h` image can have: halving (rounding up) until 1x1.
pub fn max_levels(w: u32, h: u32) -> u32 {
    let mut n = 1;
    let (mut w, mut h) = (w, h);
    while w > 1 || h > 1 {
        w = w.div_ceil(2);
        h = h.div_ceil(2);
        n += 1;
    }
    n
}

/// Every specialisation of the pyramid kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs = Vec::new();
    for px in [PixelKind::Gray, PixelKind::Rgba] {
        for k in [Kernel::PyrDown, Kernel::PyrUp, Kernel::Mix] {
            specs.push((k, Spec::px(px)));
        }
        specs.push((
            Kernel::PyrDownStream,
            whole_image_spec(px, (4, STREAM_ROWS)),
        ));
    }
    specs
}
