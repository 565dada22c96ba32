//! Separable correlation (`shaders/filter/separable.wgsl`), as `cv2.sepFilter2D`: the row
//! kernel `kx` then the column kernel `ky`, fused in one pass through workgroup memory.

use super::{radius_bucket, separable_tile};
use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, PixelKind, Spec, SpecValue};

use crate::recording::{ImageOp, Recorder};

use super::check_ksize;

impl Recorder<'_> {
    /// Separable correlation: `kx` along rows, `ky` along columns (odd lengths up to 31), as
    /// `cv2.sepFilter2D(src, -1, kx, ky, borderType=border)`.
    pub fn sep_filter2d<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        kx: &[f32],
        ky: &[f32],
        border: Border,
    ) -> Result<GpuImage<P>> {
        self.separable("sep_filter2d", src, kx, ky, border)
    }

    pub(crate) fn separable<P: FloatPixel>(
        &mut self,
        label: &str,
        src: &GpuImage<P>,
        kx: &[f32],
        ky: &[f32],
        border: Border,
    ) -> Result<GpuImage<P>> {
        check_ksize("row kernel length", kx.len() as u32)?;
        check_ksize("column kernel length", ky.len() as u32)?;
        if kx.iter().chain(ky).any(|w| !w.is_finite()) {
            return Err(Error::param("kernel", "weights must be finite numbers"));
        }
        let dst = self.output::<P>(src.width(), src.height())?;
        let (rx, ry) = (kx.len() as u32 / 2, ky.len() as u32 / 2);
        let mut w = kx.to_vec();
        w.extend_from_slice(ky);
        let weights = self.storage_data(bytemuck::cast_slice(&w));
        let extra: [u32; 4] = [rx, ry, kx.len() as u32, 0];
        // The CPU shape streams rows through registers; GPUs stage a tile in workgroup memory.
        let (kernel, spec, tile) = if self.gpu.shape() == KernelShape::Cpu {
            (
                Kernel::SeparableStream,
                separable_stream_spec(P::KIND, rx, ry),
                (64, 4 * separable_stream_rows(ry)),
            )
        } else {
            let max_r = radius_bucket(ry);
            let (groups_x, tile_h) = separable_tile(P::KIND);
            (
                Kernel::Separable,
                Spec::px(P::KIND)
                    .with("MAX_R", SpecValue::U32(max_r))
                    .with("TILE_H", SpecValue::U32(tile_h))
                    .with("GROUPS_X", SpecValue::U32(groups_x))
                    .with("RX", SpecValue::I32(rx as i32)),
                (4 * groups_x, tile_h),
            )
        };
        self.image_op(
            ImageOp {
                label,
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

/// Output rows a stream-kernel invocation owns (four columns each): `filter/filter2d_stream`
/// and the narrow kernels of `filter/separable_stream`.
pub(crate) const STREAM_ROWS: u32 = 32;

/// Output rows a `filter/separable_stream` invocation owns for a column radius `ry`: each
/// invocation filters `rows + 2 ry` source rows, so wide kernels take longer columns.
pub(crate) fn separable_stream_rows(ry: u32) -> u32 {
    match ry {
        0..=4 => STREAM_ROWS,
        5..=8 => 2 * STREAM_ROWS,
        _ => 4 * STREAM_ROWS,
    }
}

/// The specialisation of `filter/separable_stream` for a pixel type and the two radii.
pub(crate) fn separable_stream_spec(px: PixelKind, rx: u32, ry: u32) -> Spec {
    stream_rows_spec(px, rx, ry, separable_stream_rows(ry))
}

/// The specialisation of `filter/filter2d_stream` for a pixel type and the two radii.
pub(crate) fn stream_spec(px: PixelKind, rx: u32, ry: u32) -> Spec {
    stream_rows_spec(px, rx, ry, STREAM_ROWS)
}

fn stream_rows_spec(px: PixelKind, rx: u32, ry: u32, rows: u32) -> Spec {
    Spec::px(px)
        .with("RX", SpecValue::I32(rx as i32))
        .with("RY", SpecValue::I32(ry as i32))
        .with("BH", SpecValue::U32(rows))
}
