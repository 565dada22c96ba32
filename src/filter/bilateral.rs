//! Bilateral filter (`shaders/filter/bilateral.wgsl`), as `cv2.bilateralFilter`.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{FloatPixel, GpuImage};
use crate::kernels::{Kernel, Spec};
use crate::recording::{ImageOp, Recorder};

use super::MAX_KERNEL;

/// Window radius `cv2.bilateralFilter` uses: `d / 2`, or `round(1.5 sigma_space)` when d <= 0,
/// at least 1.
pub fn bilateral_radius(d: i32, sigma_space: f32) -> u32 {
    let r = if d <= 0 {
        (f64::from(sigma_space) * 1.5).round() as i64
    } else {
        i64::from(d / 2)
    };
    r.max(1) as u32
}

impl Recorder<'_> {
    /// Edge-preserving smoothing as `cv2.bilateralFilter(src, d, sigma_color, sigma_space,
    /// borderType=border)`. `sigma_color` is on the 0..255 scale of the data; the colour
    /// distance of RGBA images is |dR| + |dG| + |dB|.
    pub fn bilateral_filter<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        d: i32,
        sigma_color: f32,
        sigma_space: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        if !(sigma_color.is_finite() && sigma_color > 0.0) {
            return Err(Error::param(
                "sigma_color",
                format!("must be > 0, got {sigma_color}"),
            ));
        }
        if !(sigma_space.is_finite() && sigma_space > 0.0) {
            return Err(Error::param(
                "sigma_space",
                format!("must be > 0, got {sigma_space}"),
            ));
        }
        let r = bilateral_radius(d, sigma_space);
        if 2 * r + 1 > MAX_KERNEL {
            return Err(Error::param(
                "d",
                format!(
                    "the window is {} pixels wide; the largest is {MAX_KERNEL}",
                    2 * r + 1
                ),
            ));
        }
        let dst = self.output::<P>(src.width(), src.height())?;
        let mut extra = Vec::new();
        extra.extend_from_slice(&(r as i32).to_le_bytes());
        extra.extend_from_slice(&(-0.5 / (sigma_space * sigma_space)).to_le_bytes());
        extra.extend_from_slice(&(-0.5 / (sigma_color * sigma_color)).to_le_bytes());
        extra.extend_from_slice(&0u32.to_le_bytes());
        self.image_op(
            ImageOp {
                label: "bilateral_filter",
                kernel: Kernel::Bilateral,
                spec: Spec::px(P::KIND),
                tile: (16, 16),
                halo: r,
                reach: r,
                border: border.code(),
                border_value: border.value(),
                extra: &extra,
                buffers: &[],
            },
            src,
            &dst,
        )?;
        Ok(dst)
    }
}
