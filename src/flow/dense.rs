//! Dense pyramidal Lucas-Kanade: a flow vector for every pixel. At each level, coarse to
//! fine, the previous frame's structure tensor is summed over a Gaussian window (a separable
//! blur: it does not depend on the flow), then every pixel iterates the Lucas-Kanade step of
//! its own window, shifted by its own flow, as the sparse tracker does for a point. (Summing
//! the per-pixel warped mismatch with a filter instead couples neighbouring windows and drifts
//! with iterations; measured and dropped.) The flow goes from level to level by bilinear
//! up-sampling (doubled), optionally through a 3x3 median. Output: (u, v, confidence, 0)
//! per pixel, u to the right and v down; the confidence is the window tensor's smaller
//! eigenvalue (mean squared gradient, intensity units per pixel squared).

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// Parameters of [`Recorder::dense_flow`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseParams {
    /// Pyramid levels above the image (the flow reaches about `2^levels` window radii).
    pub max_level: u32,
    /// Odd window side.
    pub win_size: u32,
    /// Iterations per level at most (each pixel solves its own window).
    pub iters: u32,
    /// Stop a pixel's iterations when its step is at most this long, pixels.
    pub epsilon: f32,
    /// Damping added to the window tensor (intensity^2 per pixel^2): windows whose smaller
    /// eigenvalue is well below it (flat regions, edges) stay near the flow of the coarser
    /// level.
    pub min_eig: f32,
    /// A 3x3 median of the flow after every level.
    pub smooth: bool,
}

impl Default for DenseParams {
    fn default() -> Self {
        DenseParams {
            max_level: 3,
            win_size: 15,
            iters: 10,
            epsilon: 0.01,
            min_eig: 0.01,
            smooth: true,
        }
    }
}

impl Recorder<'_> {
    /// Dense optical flow from `prev` to `next` (same size, grey): `(u, v, confidence, 0)`
    /// per pixel with `next(x + u, y + v) ~ prev(x, y)`.
    pub fn dense_flow(
        &mut self,
        prev: &GpuImage<Gray>,
        next: &GpuImage<Gray>,
        params: &DenseParams,
    ) -> Result<GpuImage<Rgba>> {
        prev.same_size(next, "dense flow (the two frames)")?;
        let (w, h) = (prev.width(), prev.height());
        let win = params.win_size;
        if win.is_multiple_of(2) || !(3..=31).contains(&win) {
            return Err(Error::param(
                "window",
                format!("the window side must be odd, 3 to 31 pixels, got {win}"),
            ));
        }
        if params.iters == 0 || params.iters > 50 {
            return Err(Error::param(
                "iterations",
                format!("1 to 50 iterations per level, got {}", params.iters),
            ));
        }
        let levels = params.max_level + 1;
        let max = crate::pyramid::max_levels(w, h);
        if levels > max {
            return Err(Error::param(
                "levels",
                format!(
                    "a {w}x{h} frame has at most {} pyramid levels above it, got {}",
                    max - 1,
                    params.max_level
                ),
            ));
        }
        let pp = self.gaussian_pyramid(prev, levels, Border::Reflect101)?;
        let np = self.gaussian_pyramid(next, levels, Border::Reflect101)?;
        let grad_pipe = self.gpu.pipeline(Kernel::DenseGrad, &Spec::plain())?;
        let iter_pipe = self.gpu.pipeline(Kernel::DenseIterate, &Spec::plain())?;
        let up_pipe = self.gpu.pipeline(Kernel::DenseUpsample, &Spec::plain())?;
        // The window: Gaussian with OpenCV's sigma for its size (the same weights in the
        // tensor's blur and in the kernel's sums).
        let sigma = ((win - 1) as f32 * 0.5 - 1.0) * 0.3 + 0.8;
        let mut flow: Option<GpuImage<Rgba>> = None;
        for level in (0..levels as usize).rev() {
            let (a, b) = (&pp[level], &np[level]);
            let (lw, lh) = (a.width(), a.height());
            let groups = [lw.div_ceil(16), lh.div_ceil(16), 1];
            let size = self.uniform(bytemuck::cast_slice(&[lw, lh, 0, 0]));
            let f = match flow.take() {
                None => {
                    let z = self.output::<Rgba>(lw, lh)?;
                    self.encoder().clear_buffer(z.buffer(), 0, None);
                    z
                }
                Some(coarse) => {
                    let up = self.output::<Rgba>(lw, lh)?;
                    let u = self.uniform(bytemuck::cast_slice(&[
                        coarse.width(),
                        coarse.height(),
                        lw,
                        lh,
                    ]));
                    let bind = self.bind_group(
                        &up_pipe,
                        &[
                            u.buffer().as_entire_buffer_binding(),
                            coarse.binding(),
                            up.binding(),
                        ],
                    );
                    self.run("dense_upsample", &[(up_pipe.clone(), bind, groups)]);
                    up
                }
            };
            let grad = self.output::<Rgba>(lw, lh)?;
            let tensor = self.output::<Rgba>(lw, lh)?;
            let bind = self.bind_group(
                &grad_pipe,
                &[
                    size.buffer().as_entire_buffer_binding(),
                    a.binding(),
                    grad.binding(),
                    tensor.binding(),
                ],
            );
            self.run("dense_gradient", &[(grad_pipe.clone(), bind, groups)]);
            let tensor_w = self.gaussian_blur(&tensor, win, sigma, Border::Reflect101)?;
            let step = self.uniform(bytemuck::cast_slice(&[
                lw,
                lh,
                win / 2,
                params.iters,
                sigma.to_bits(),
                params.epsilon.to_bits(),
                params.min_eig.to_bits(),
                0,
            ]));
            let bind = self.bind_group(
                &iter_pipe,
                &[
                    step.buffer().as_entire_buffer_binding(),
                    a.binding(),
                    b.binding(),
                    grad.binding(),
                    tensor_w.binding(),
                    f.binding(),
                ],
            );
            self.run("dense_iterate", &[(iter_pipe.clone(), bind, groups)]);
            flow = Some(if params.smooth {
                self.median_blur(&f, 3)?
            } else {
                f
            });
        }
        Ok(flow.expect("at least one level"))
    }
}
