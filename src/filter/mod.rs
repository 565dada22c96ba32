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
use crate::kernels::{Kernel, PixelKind, Spec, SpecValue};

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

/// Radius buckets of the tiled filters: a kernel of radius r runs the smallest bucket >= r.
pub(crate) const RADIUS_BUCKETS: [u32; 3] = [3, 7, 15];

pub(crate) fn radius_bucket(r: u32) -> u32 {
    RADIUS_BUCKETS
        .into_iter()
        .find(|&b| b >= r)
        .unwrap_or(RADIUS_BUCKETS[2])
}

/// Output tile of `filter/filter2d` for a pixel type and radius bucket: (invocations across,
/// each owning four columns; output rows), so that the staged tile fits 32 KiB.
pub(crate) fn filter2d_tile(px: PixelKind, max_r: u32) -> (u32, u32) {
    match (px, max_r) {
        (PixelKind::Rgba, r) if r > 7 => (4, 8),
        (PixelKind::Rgba, _) => (8, 8),
        _ => (8, 16),
    }
}

/// Output tile of `filter/separable` for a pixel type: (invocations across, each owning four
/// columns; output rows). The row pass of the tile and its halo fits 32 KiB.
pub(crate) fn separable_tile(px: PixelKind) -> (u32, u32) {
    if px == PixelKind::Rgba {
        (8, 16)
    } else {
        (16, 32)
    }
}

/// Every specialisation of the filter kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let float_px = [PixelKind::Gray, PixelKind::Rgba];
    let mut specs = Vec::new();
    for px in float_px {
        for r in RADIUS_BUCKETS {
            let (groups_x, tile_h) = filter2d_tile(px, r);
            specs.push((
                Kernel::Filter2d,
                Spec::px(px)
                    .with("MAX_R", SpecValue::U32(r))
                    .with("GROUPS_X", SpecValue::U32(groups_x))
                    .with("TILE_H", SpecValue::U32(tile_h)),
            ));
            let (groups_x, tile_h) = separable_tile(px);
            for rx in 0..=RADIUS_BUCKETS[2] as i32 {
                specs.push((
                    Kernel::Separable,
                    Spec::px(px)
                        .with("MAX_R", SpecValue::U32(r))
                        .with("TILE_H", SpecValue::U32(tile_h))
                        .with("GROUPS_X", SpecValue::U32(groups_x))
                        .with("RX", SpecValue::I32(rx)),
                ));
            }
        }
        // The stream kernels are specialised by both radii: each radius once on each side
        // (filter2d's, whose taps are all unrolled, at a few of them).
        for r in 0..=RADIUS_BUCKETS[2] {
            for (rx, ry) in [(r, r), (r, RADIUS_BUCKETS[2] - r)] {
                specs.push((
                    Kernel::SeparableStream,
                    separable::separable_stream_spec(px, rx, ry),
                ));
                if r % 5 == 0 || r < 4 {
                    specs.push((Kernel::Filter2dStream, separable::stream_spec(px, rx, ry)));
                }
            }
        }
        for r in [1, 2] {
            for kernel in [Kernel::Median, Kernel::MedianStream] {
                specs.push((kernel, median::median_spec(kernel, px, r)));
            }
        }
        specs.push((Kernel::Bilateral, Spec::px(px)));
    }
    specs
}
