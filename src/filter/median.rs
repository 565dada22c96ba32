//! Median filter (`shaders/filter/median.wgsl`, and `median_stream.wgsl` on CPU adapters), as
//! `cv2.medianBlur`.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, PixelKind, Spec, SpecValue};
use crate::recording::{ImageOp, Recorder};

/// Output rows a `filter/median_stream` invocation owns (four columns each).
const MEDIAN_STREAM_ROWS: u32 = 16;

/// The specialisation of a median kernel (`Median` or `MedianStream`) for a radius.
pub(crate) fn median_spec(kernel: Kernel, px: PixelKind, r: i32) -> Spec {
    let spec = Spec::px(px).with("MEDIAN_R", SpecValue::I32(r));
    if kernel == Kernel::MedianStream {
        spec.with("BH", SpecValue::U32(MEDIAN_STREAM_ROWS))
    } else {
        spec
    }
}

impl Recorder<'_> {
    /// Median over a `ksize` x `ksize` window (3 or 5), per channel, with the replicated
    /// border that `cv2.medianBlur` uses.
    pub fn median_blur<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        ksize: u32,
    ) -> Result<GpuImage<P>> {
        if ksize != 3 && ksize != 5 {
            return Err(Error::param(
                "ksize",
                format!("the median filter supports 3 and 5, got {ksize}"),
            ));
        }
        let dst = self.output::<P>(src.width(), src.height())?;
        let r = ksize / 2;
        // CPU adapters stream 4 x MEDIAN_STREAM_ROWS outputs an invocation through registers;
        // GPUs stage a 16 x 16 tile in workgroup memory.
        let (kernel, tile) = if self.gpu.shape() == KernelShape::Cpu {
            (Kernel::MedianStream, (64, 4 * MEDIAN_STREAM_ROWS))
        } else {
            (Kernel::Median, (16, 16))
        };
        let spec = median_spec(kernel, P::KIND, r as i32);
        self.image_op(
            ImageOp {
                label: "median_blur",
                kernel,
                spec,
                tile,
                halo: r,
                reach: r,
                border: Border::Replicate.code(),
                border_value: [0.0; 4],
                extra: &[],
                buffers: &[],
            },
            src,
            &dst,
        )?;
        Ok(dst)
    }
}
