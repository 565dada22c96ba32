//! Dense pyramidal Lucas-Kanade: a flow vector for every pixel. At each level, coarse to
//! fine, the previous frame's structure tensor is averaged over the square window (running
//! sums along rows, then columns: it does not depend on the flow), then every iteration
//! solves each pixel's windowed Lucas-Kanade step, damped, with the mismatch of every pixel
//! in the window linearised about that pixel's own flow (one sample of the next frame per
//! pixel and iteration, two running-sum passes: `dense_rows`, `dense_cols`). The fixed point
//! is each window's least-squares flow, as a per-pixel run of the sparse tracker would give
//! where the flow is smooth over the window. The flow goes from level to level by bilinear
//! up-sampling (doubled), optionally through a 3x3 median. Output: (u, v, confidence, 0) per
//! pixel, u to the right and v down; the confidence is the window tensor's smaller eigenvalue
//! (mean squared gradient, intensity units per pixel squared).

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{Complex, GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// Parameters of [`Recorder::dense_flow`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseParams {
    /// Pyramid levels above the image (the flow reaches about `2^levels` window radii).
    pub max_level: u32,
    /// Odd window side.
    pub win_size: u32,
    /// Iterations per level (each a damped solve of every pixel's window).
    pub iters: u32,
    /// Damping added to the window tensor (intensity^2 per pixel^2): windows whose smaller
    /// eigenvalue is well below it (flat regions, edges) stay near the flow of the coarser
    /// level.
    pub min_eig: f32,
    /// A 3x3 median of the flow after every level but the last (between levels).
    pub smooth: bool,
}

impl Default for DenseParams {
    fn default() -> Self {
        DenseParams {
            max_level: 3,
            win_size: 15,
            iters: 10,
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
        let rows_pipe = self.gpu.pipeline(Kernel::DenseRows, &Spec::plain())?;
        let cols_pipe = self.gpu.pipeline(Kernel::DenseCols, &Spec::plain())?;
        let up_pipe = self.gpu.pipeline(Kernel::DenseUpsample, &Spec::plain())?;
        let box_pipe = self.gpu.pipeline(Kernel::DenseBox, &Spec::plain())?;
        let mut flow: Option<GpuImage<Rgba>> = None;
        for level in (0..levels as usize).rev() {
            let (a, b) = (&pp[level], &np[level]);
            let (lw, lh) = (a.width(), a.height());
            let groups = [lw.div_ceil(16), lh.div_ceil(16), 1];
            let size = self.uniform(bytemuck::cast_slice(&[lw, lh, 1, 0]));
            // The level's starting flow: zero at the top, else the coarser level's doubled.
            let start = self.output::<Rgba>(lw, lh)?;
            match flow.take() {
                None => self.encoder().clear_buffer(start.buffer(), 0, None),
                Some(coarse) => {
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
                            start.binding(),
                        ],
                    );
                    self.run("dense_upsample", &[(up_pipe.clone(), bind, groups)]);
                }
            }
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
            let tensor_w = self.window_mean(&box_pipe, &tensor, win)?;
            let f = self.output::<Rgba>(lw, lh)?;
            self.encoder().copy_buffer_to_buffer(
                start.buffer(),
                0,
                f.buffer(),
                0,
                start.buffer().size(),
            );
            let rows = self.output::<Complex>(lw, lh)?;
            let rows_grid = self.line_grid(lh, lw);
            let cols_grid = self.line_grid(lw, lh);
            let rows_u = self.uniform(bytemuck::cast_slice(&[
                lw,
                lh,
                win / 2,
                0,
                rows_grid.seg,
                rows_grid.segments,
                rows_grid.grid_x,
                0,
            ]));
            let cols_u = self.uniform(bytemuck::cast_slice(&[
                lw,
                lh,
                win / 2,
                params.min_eig.to_bits(),
                cols_grid.seg,
                cols_grid.segments,
                cols_grid.grid_x,
                0,
            ]));
            let rows_bind = self.bind_group(
                &rows_pipe,
                &[
                    rows_u.buffer().as_entire_buffer_binding(),
                    b.binding(),
                    grad.binding(),
                    f.binding(),
                    rows.binding(),
                ],
            );
            let cols_bind = self.bind_group(
                &cols_pipe,
                &[
                    cols_u.buffer().as_entire_buffer_binding(),
                    rows.binding(),
                    tensor_w.binding(),
                    start.binding(),
                    f.binding(),
                ],
            );
            for _ in 0..params.iters {
                self.run_looped(
                    "dense_rows",
                    &[(rows_pipe.clone(), rows_bind.clone(), rows_grid.groups)],
                    u64::from(rows_grid.seg + win),
                    None,
                );
                self.run_looped(
                    "dense_cols",
                    &[(cols_pipe.clone(), cols_bind.clone(), cols_grid.groups)],
                    u64::from(cols_grid.seg + win),
                    None,
                );
            }
            flow = Some(if params.smooth && level > 0 {
                self.median_blur(&f, 3)?
            } else {
                f
            });
        }
        Ok(flow.expect("at least one level"))
    }

    /// The Middlebury colour coding of a flow field (`flow`'s first two channels, as
    /// [`Recorder::dense_flow`] returns it) on the GPU, [`flow_to_color`](super::flow_to_color)
    /// with a given `max_radius`: RGBA on the 0..255 scale, for display without a readback.
    pub fn flow_color(&mut self, flow: &GpuImage<Rgba>, max_radius: f32) -> Result<GpuImage<Rgba>> {
        if !(max_radius.is_finite() && max_radius > 0.0) {
            return Err(Error::param(
                "max radius",
                format!("the colour scale must be a positive number of pixels, got {max_radius}"),
            ));
        }
        self.input(flow, "flow_color")?;
        let (w, h) = (flow.width(), flow.height());
        let out = self.output::<Rgba>(w, h)?;
        let n = w * h;
        let pipe = self.gpu.pipeline(Kernel::FlowColor, &Spec::plain())?;
        let u = self.uniform(bytemuck::cast_slice(&[n, 0, 0, max_radius.to_bits()]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                flow.binding(),
                out.binding(),
            ],
        );
        let groups = n.div_ceil(256);
        let gx = groups.min(65535);
        self.run("flow_color", &[(pipe, bind, [gx, groups.div_ceil(gx), 1])]);
        Ok(out)
    }

    /// `img` with its Scharr derivatives divided by 32 (the true ones; reflect-101): (Ix, Iy,
    /// I, 0) per pixel in one pass, for the trackers.
    pub(crate) fn scharr_pack(&mut self, img: &GpuImage<Gray>) -> Result<GpuImage<Rgba>> {
        let (w, h) = (img.width(), img.height());
        self.input(img, "scharr_pack")?;
        let pipe = self.gpu.pipeline(Kernel::DenseGrad, &Spec::plain())?;
        // Without the tensor's products (the tracker sums its own): a placeholder binds there.
        let size = self.uniform(bytemuck::cast_slice(&[w, h, 0, 0]));
        let grad = self.output::<Rgba>(w, h)?;
        let tensor = self.output::<Rgba>(1, 1)?;
        let bind = self.bind_group(
            &pipe,
            &[
                size.buffer().as_entire_buffer_binding(),
                img.binding(),
                grad.binding(),
                tensor.binding(),
            ],
        );
        self.run(
            "scharr_pack",
            &[(pipe, bind, [w.div_ceil(16), h.div_ceil(16), 1])],
        );
        Ok(grad)
    }

    /// The mean of `img` over the `win x win` window around each pixel (reflect-101), by
    /// running sums along rows, then columns.
    fn window_mean(
        &mut self,
        pipe: &std::sync::Arc<crate::gpu::Pipeline>,
        img: &GpuImage<Rgba>,
        win: u32,
    ) -> Result<GpuImage<Rgba>> {
        let (w, h) = (img.width(), img.height());
        let rows = self.output::<Rgba>(w, h)?;
        let out = self.output::<Rgba>(w, h)?;
        for (vertical, src, dst, lines, len) in [(0u32, img, &rows, h, w), (1, &rows, &out, w, h)] {
            let grid = self.line_grid(lines, len);
            let u = self.uniform(bytemuck::cast_slice(&[
                w,
                h,
                win / 2,
                vertical,
                grid.seg,
                grid.segments,
                grid.grid_x,
                0,
            ]));
            let bind = self.bind_group(
                pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    src.binding(),
                    dst.binding(),
                ],
            );
            self.run_looped(
                "dense_box",
                &[(pipe.clone(), bind, grid.groups)],
                u64::from(grid.seg + win),
                None,
            );
        }
        Ok(out)
    }

    /// How the running-sum kernels (`dense_rows`, `dense_cols`, `dense_box`) cut `lines`
    /// lines of `len` pixels into invocations: one per line in the CPU shape (a long serial
    /// walk suits lavapipe); on GPUs segments of up to 16 pixels, short enough that a level
    /// launches at least 65,536 invocations where it has that many pixels (each invocation
    /// takes its window afresh, then walks its segment).
    fn line_grid(&self, lines: u32, len: u32) -> LineGrid {
        let seg = if self.gpu.shape() == crate::gpu::KernelShape::Cpu {
            len
        } else {
            ((u64::from(lines) * u64::from(len)) / 65_536).clamp(1, 16) as u32
        };
        let segments = len.div_ceil(seg);
        let groups = (lines * segments).div_ceil(64);
        let gx = groups.clamp(1, 65535);
        LineGrid {
            seg,
            segments,
            grid_x: gx * 64,
            groups: [gx, groups.div_ceil(gx), 1],
        }
    }
}

/// See [`Recorder::line_grid`].
struct LineGrid {
    seg: u32,
    segments: u32,
    grid_x: u32,
    groups: [u32; 3],
}
