//! Box filter: the separable filter with constant taps, as `cv2.boxFilter`.

use crate::border::Border;
use crate::error::Result;
use crate::image::{FloatPixel, GpuImage};
use crate::recording::Recorder;

use super::check_ksize;

impl Recorder<'_> {
    /// Mean (`normalize`) or sum over a `kw` x `kh` window, as
    /// `cv2.boxFilter(src, -1, (kw, kh), normalize=normalize, borderType=border)`.
    pub fn box_filter<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        kw: u32,
        kh: u32,
        normalize: bool,
        border: Border,
    ) -> Result<GpuImage<P>> {
        check_ksize("box width", kw)?;
        check_ksize("box height", kh)?;
        let (wx, wy) = if normalize {
            (1.0 / kw as f32, 1.0 / kh as f32)
        } else {
            (1.0, 1.0)
        };
        let kx = vec![wx; kw as usize];
        let ky = vec![wy; kh as usize];
        self.separable("box_filter", src, &kx, &ky, border)
    }
}
