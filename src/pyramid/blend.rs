//! Blending by a mask, pixel by pixel and through Laplacian pyramids (Burt and Adelson's
//! multiresolution spline: each band blended under the mask blurred to that band's scale).

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{FloatPixel, GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

impl Recorder<'_> {
    /// `mask * a + (1 - mask) * b` per pixel (every channel by the same grey weight); the
    /// mask is a weight in [0, 1] for `a` (other values extrapolate).
    pub fn mix<P: FloatPixel>(
        &mut self,
        a: &GpuImage<P>,
        b: &GpuImage<P>,
        mask: &GpuImage<Gray>,
    ) -> Result<GpuImage<P>> {
        let label = "mix";
        a.same_size(b, label)?;
        a.same_size(mask, label)?;
        let limit = self.gpu.binding_limit();
        if a.byte_len() > limit {
            return Err(Error::TooLarge {
                width: a.width(),
                height: a.height(),
                bytes: a.byte_len(),
                limit_name: "max_storage_buffer_binding_size",
                limit,
            });
        }
        for img in [a, b] {
            self.input(img, label)?;
        }
        self.input(mask, label)?;
        let (w, h) = (a.width(), a.height());
        let dst = self.output::<P>(w, h)?;
        let pipeline = self.gpu.pipeline(Kernel::Mix, &Spec::px(P::KIND))?;
        let uniform = self.uniform(bytemuck::cast_slice(&[w * h, w, 0, 0]));
        let bind_group = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                a.binding(),
                dst.binding(),
                b.binding(),
                mask.binding(),
            ],
        );
        self.run(label, &[(pipeline, bind_group, [w.div_ceil(256), h, 1])]);
        Ok(dst)
    }

    /// Pyramid blending of `a` and `b` under `mask` (weight of `a`, in [0, 1]): the Laplacian
    /// pyramids of both images, each level mixed by the mask's Gaussian pyramid level, then
    /// collapsed. The seam is blended over a width that grows with the band's scale, so that
    /// a hard mask gives a seamless join (the classic apple and orange). All in this recording.
    pub fn pyramid_blend<P: FloatPixel>(
        &mut self,
        a: &GpuImage<P>,
        b: &GpuImage<P>,
        mask: &GpuImage<Gray>,
        levels: u32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        a.same_size(b, "pyramid_blend")?;
        a.same_size(mask, "pyramid_blend")?;
        let la = self.laplacian_pyramid(a, levels, border)?;
        let lb = self.laplacian_pyramid(b, levels, border)?;
        let gm = self.gaussian_pyramid(mask, levels, border)?;
        let mut mixed = Vec::with_capacity(la.len());
        for ((x, y), m) in la.iter().zip(&lb).zip(&gm) {
            mixed.push(self.mix(x, y, m)?);
        }
        self.collapse_laplacian(&mixed)
    }
}
