//! The convolution family: general 2D correlation, separable filters, Gaussian and box blur,
//! median and bilateral filters. Each works on [`Gray`](crate::Gray) and, channel by channel,
//! on [`Rgba`](crate::Rgba) images, with OpenCV's semantics (anchor at the kernel centre, no
//! kernel flip, the same border modes and defaults), so that results compare with `cv2.*`.
//!
//! Kernels are limited to odd sizes up to [`MAX_KERNEL`] taps per axis (radius 15).

mod bilateral;
mod boxfilter;
mod filter2d;
mod gaussian;
mod median;
mod separable;

pub use bilateral::bilateral_radius;
pub use filter2d::Kernel2d;
pub use gaussian::{gaussian_kernel, gaussian_ksize};

use crate::error::{Error, Result};

/// Largest kernel side, in taps.
pub const MAX_KERNEL: u32 = 31;

pub(crate) fn check_ksize(name: &'static str, k: u32) -> Result<()> {
    if k == 0 || k.is_multiple_of(2) || k > MAX_KERNEL {
        return Err(Error::param(
            name,
            format!("a kernel side must be odd and between 1 and {MAX_KERNEL}, got {k}"),
        ));
    }
    Ok(())
}
