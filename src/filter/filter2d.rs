//! General 2D correlation (`shaders/filter/filter2d.wgsl`), as `cv2.filter2D`:
//! `dst(x, y) = sum_{i,j} k(i, j) src(x + i - kw/2, y + j - kh/2)`.

use super::{filter2d_tile, radius_bucket};
use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::{ImageOp, Recorder};

/// A 2D filter kernel: odd width and height (up to 31 for the spatial [`Recorder::filter2d`],
/// up to [`crate::fft::MAX_FFT_KERNEL`] for [`Recorder::convolve`] and
/// [`Recorder::fft_convolve`]), weights row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Kernel2d {
    width: u32,
    height: u32,
    weights: Vec<f32>,
}

impl Kernel2d {
    /// A `width` x `height` kernel from row-major weights.
    pub fn new(width: u32, height: u32, weights: Vec<f32>) -> Result<Kernel2d> {
        for (name, k) in [("kernel width", width), ("kernel height", height)] {
            if k == 0 || k.is_multiple_of(2) || k > crate::fft::MAX_FFT_KERNEL {
                return Err(Error::param(
                    name,
                    format!(
                        "a kernel side must be odd and between 1 and {}, got {k}",
                        crate::fft::MAX_FFT_KERNEL
                    ),
                ));
            }
        }
        if weights.len() != width as usize * height as usize {
            return Err(Error::param(
                "kernel",
                format!(
                    "a {width}x{height} kernel needs {} weights, got {}",
                    width * height,
                    weights.len()
                ),
            ));
        }
        if weights.iter().any(|w| !w.is_finite()) {
            return Err(Error::param("kernel", "weights must be finite numbers"));
        }
        Ok(Kernel2d {
            width,
            height,
            weights,
        })
    }

    /// A kernel as text: rows separated by `row_sep` (a newline in files, ';' inline),
    /// numbers by commas or spaces; blank rows and rows starting with '#' are skipped.
    pub fn parse(text: &str, row_sep: char) -> Result<Kernel2d> {
        let rows: Vec<Vec<f32>> = text
            .split(row_sep)
            .map(str::trim)
            .filter(|r| !r.is_empty() && !r.starts_with('#'))
            .map(|r| {
                r.split(|c: char| c == ',' || c.is_whitespace())
                    .filter(|t| !t.is_empty())
                    .map(|t| {
                        t.parse::<f32>()
                            .map_err(|_| Error::param("kernel", format!("{t:?} is not a number")))
                    })
                    .collect::<Result<Vec<f32>>>()
            })
            .collect::<Result<_>>()?;
        let w = rows.first().map_or(0, Vec::len);
        if rows.iter().any(|r| r.len() != w) {
            return Err(Error::param(
                "kernel",
                "every row needs the same number of weights",
            ));
        }
        let side = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        Kernel2d::new(side(w), side(rows.len()), rows.concat())
    }

    /// Width in taps.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in taps.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Weights, row-major.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }
}

impl Recorder<'_> {
    /// General 2D correlation with `kernel`, as `cv2.filter2D(src, -1, kernel, borderType)`.
    pub fn filter2d<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        kernel: &Kernel2d,
        border: Border,
    ) -> Result<GpuImage<P>> {
        for (name, k) in [
            ("kernel width", kernel.width),
            ("kernel height", kernel.height),
        ] {
            if k > super::MAX_KERNEL {
                return Err(Error::param(
                    name,
                    format!(
                        "the spatial filter2d takes kernels up to {} taps, got {k}; Recorder::convolve and fft_convolve take larger ones",
                        super::MAX_KERNEL
                    ),
                ));
            }
        }
        let dst = self.output::<P>(src.width(), src.height())?;
        let (rx, ry) = (kernel.width / 2, kernel.height / 2);
        // The uniform array holds 31 x 31 taps; unused ones stay zero.
        let mut taps = vec![0.0f32; 241 * 4];
        taps[..kernel.weights.len()].copy_from_slice(&kernel.weights);
        let weights = self.uniform(bytemuck::cast_slice(&taps));
        let extra: [i32; 4] = [rx as i32, ry as i32, 0, 0];
        // The CPU shape streams rows through registers, every tap unrolled; GPUs stage a tile
        // in workgroup memory.
        let (kernel, spec, tile) = if self.gpu.shape() == KernelShape::Cpu {
            (
                Kernel::Filter2dStream,
                super::separable::stream_spec(P::KIND, rx, ry),
                (64, 4 * super::separable::STREAM_ROWS),
            )
        } else {
            let max_r = radius_bucket(rx.max(ry));
            let (groups_x, tile_h) = filter2d_tile(P::KIND, max_r);
            (
                Kernel::Filter2d,
                Spec::px(P::KIND)
                    .with("MAX_R", SpecValue::U32(max_r))
                    .with("GROUPS_X", SpecValue::U32(groups_x))
                    .with("TILE_H", SpecValue::U32(tile_h)),
                (4 * groups_x, tile_h),
            )
        };
        self.image_op(
            ImageOp {
                label: "filter2d",
                kernel,
                spec,
                tile,
                halo: ry,
                reach: rx.max(ry),
                border: border.code(),
                border_value: border.value(),
                extra: bytemuck::cast_slice(&extra),
                buffers: &[weights.buffer()],
            },
            src,
            &dst,
        )?;
        Ok(dst)
    }
}
