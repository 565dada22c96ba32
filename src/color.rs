//! Colour conversions: RGBA8 to and from four-channel float, colour to grey.
//!
//! Colour to grey follows `cv2.cvtColor(..., COLOR_RGB2GRAY)`: on 8-bit input it is OpenCV 5's
//! fixed-point formula, `(9798 R + 19235 G + 3735 B + 2^14) >> 15`, bit for bit (checked over
//! all 2^24 colours); on float input it is `0.299 R + 0.587 G + 0.114 B` in f32. OpenCV 4.x used
//! 14-bit weights (4899, 9617, 1868), which differ by one level on 0.26% of colours, and
//! `cv2.imread(f, IMREAD_GRAYSCALE)` converts inside each decoder (libpng's own rounding for PNG,
//! the 14-bit weights for TIFF, BMP and PNM, the decoder's luma for JPEG), so it can differ from
//! `cvtColor` by one level; gpucv follows `cvtColor` for every format.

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
    /// The (R, G, B) weights for float input.
    pub fn weights(self) -> [f32; 3] {
        match self {
            Luma::Rec601 => [0.299, 0.587, 0.114],
            Luma::Rec709 => [0.2126, 0.7152, 0.0722],
        }
    }

    /// The (R, G, B) weights for 8-bit input, in fixed point on 15 bits (they sum to 2^15):
    /// OpenCV 5's for Rec. 601; for Rec. 709 the weights rounded so that white stays 255.
    pub fn fixed_weights(self) -> [u32; 3] {
        match self {
            Luma::Rec601 => [9798, 19235, 3735],
            Luma::Rec709 => [6966, 23436, 2366],
        }
    }

    /// Grey of one 8-bit colour, as `cv2.cvtColor(COLOR_RGB2GRAY)` on 8-bit input.
    pub fn gray8(self, r: u8, g: u8, b: u8) -> u8 {
        let [wr, wg, wb] = self.fixed_weights();
        ((wr * u32::from(r) + wg * u32::from(g) + wb * u32::from(b) + (1 << 14)) >> 15) as u8
    }

    /// Grey of one float colour (0..255 scale), as `cv2.cvtColor` on float input.
    pub fn gray_f32(self, r: f32, g: f32, b: f32) -> f32 {
        let [wr, wg, wb] = self.weights();
        wr * r + wg * g + wb * b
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

    /// Colour to grey with the given luma weights (alpha ignored), in f32 as `cv2.cvtColor`
    /// on float input. For 8-bit colour, [`Recorder::to_gray8`] gives OpenCV's integers.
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

    /// 8-bit colour to grey (alpha ignored), as `cv2.cvtColor(COLOR_RGB2GRAY)` on 8-bit input:
    /// OpenCV's fixed-point weights and rounding, so the grey levels are its integers exactly.
    pub fn to_gray8(&mut self, src: &GpuImage<Rgba8>, luma: Luma) -> Result<GpuImage<Gray>> {
        let dst = self.output::<Gray>(src.width(), src.height())?;
        let [r, g, b] = luma.fixed_weights();
        let weights = [r, g, b, 0u32];
        self.image_op(
            elementwise(
                "to_gray8",
                Kernel::Rgba8ToGray,
                bytemuck::cast_slice(&weights),
            ),
            src,
            &dst,
        )?;
        Ok(dst)
    }
}

/// Every specialisation of the colour kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [
        Kernel::UnpackRgba8,
        Kernel::PackRgba8,
        Kernel::RgbaToGray,
        Kernel::Rgba8ToGray,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect()
}
