//! Colour conversions: RGBA8 to and from four-channel float, colour to grey.

use crate::border::Border;
use crate::error::Result;
use crate::image::{GpuImage, Gray, Rgba, Rgba8};
use crate::kernels::{Kernel, Spec};
use crate::recording::{ImageOp, Recorder};

/// Luma weights for colour to grey.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Luma {
    /// Rec. 601: 0.299 R + 0.587 G + 0.114 B, as `cv2.cvtColor(..., COLOR_RGB2GRAY)`.
    #[default]
    Rec601,
    /// Rec. 709: 0.2126 R + 0.7152 G + 0.0722 B.
    Rec709,
}

impl Luma {
    /// The (R, G, B) weights.
    pub fn weights(self) -> [f32; 3] {
        match self {
            Luma::Rec601 => [0.299, 0.587, 0.114],
            Luma::Rec709 => [0.2126, 0.7152, 0.0722],
        }
    }
}

fn elementwise<'a>(label: &'a str, kernel: Kernel, extra: &'a [u8]) -> ImageOp<'a> {
    ImageOp {
        label,
        kernel,
        spec: Spec::plain(),
        tile: (16, 16),
        halo: 0,
        reach: 0,
        border: Border::Replicate.code(),
        border_value: [0.0; 4],
        extra,
        buffers: &[],
    }
}

impl Recorder<'_> {
    /// Unpacks 8-bit RGBA into four floats on the 0..255 scale.
    pub fn unpack_rgba8(&mut self, src: &GpuImage<Rgba8>) -> Result<GpuImage<Rgba>> {
        let dst = self.output::<Rgba>(src.width(), src.height())?;
        self.image_op(
            elementwise("unpack_rgba8", Kernel::UnpackRgba8, &[]),
            src,
            &dst,
        )?;
        Ok(dst)
    }

    /// Packs four floats into 8-bit RGBA, rounding half to even and saturating to 0..255.
    pub fn pack_rgba8(&mut self, src: &GpuImage<Rgba>) -> Result<GpuImage<Rgba8>> {
        let dst = self.output::<Rgba8>(src.width(), src.height())?;
        self.image_op(elementwise("pack_rgba8", Kernel::PackRgba8, &[]), src, &dst)?;
        Ok(dst)
    }

    /// Colour to grey with the given luma weights (alpha ignored).
    pub fn to_gray(&mut self, src: &GpuImage<Rgba>, luma: Luma) -> Result<GpuImage<Gray>> {
        let dst = self.output::<Gray>(src.width(), src.height())?;
        let [r, g, b] = luma.weights();
        let coeffs = [r, g, b, 0.0f32];
        self.image_op(
            elementwise("to_gray", Kernel::RgbaToGray, bytemuck::cast_slice(&coeffs)),
            src,
            &dst,
        )?;
        Ok(dst)
    }
}
