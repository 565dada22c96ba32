//! Median filter (`shaders/filter/median.wgsl`), as `cv2.medianBlur`.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::{ImageOp, Recorder};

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
        self.image_op(
            ImageOp {
                label: "median_blur",
                kernel: Kernel::Median,
                spec: Spec::px(P::KIND).with("MEDIAN_R", SpecValue::I32(r as i32)),
                tile: (16, 16),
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
