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
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::Recorder;
use std::sync::Arc;

/// Rows of pixels an invocation of `flow/dense_grad_stream` owns (CPU adapters).
pub(crate) const GRAD_ROWS: u32 = 16;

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

impl DenseParams {
    /// Pyramid levels above a `w x h` frame for a `win`-pixel window, from the frame size as
    /// DIS and Farneback choose theirs: one level more for each doubling of the frame's
    /// longer side past 2 windows,
    /// while the top level keeps at least a window on its shorter side (for a 15-pixel
    /// window: 3 for 256 x 256 and 316 x 252, 4 for 512 x 384 and 1024 x 436).
    pub fn levels_for(w: u32, h: u32, win: u32) -> u32 {
        let longer = f64::from(w.max(h)) / (2.0 * f64::from(win.max(1)));
        let by_size = if longer > 1.0 {
            longer.log2() as u32
        } else {
            0
        };
        let mut fit = 0;
        while fit < by_size && (w.min(h) >> (fit + 1)) >= win {
            fit += 1;
        }
        fit.min(crate::pyramid::max_levels(w, h).saturating_sub(1))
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
        let rows_pipe = self.gpu.pipeline(Kernel::DenseRows, &Spec::plain())?;
        let cols_pipe = self.gpu.pipeline(Kernel::DenseCols, &Spec::plain())?;
        let up_pipe = self.gpu.pipeline(Kernel::DenseUpsample, &Spec::plain())?;
        let box_pipe = self.gpu.pipeline(Kernel::DenseBox, &Spec::plain())?;
        let mut flow: Option<GpuImage<Rgba>> = None;
        for level in (0..levels as usize).rev() {
            let (a, b) = (&pp[level], &np[level]);
            let (lw, lh) = (a.width(), a.height());
            let groups = [lw.div_ceil(16), lh.div_ceil(16), 1];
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
            let (grad, tensor) = self.scharr_pass(a, "dense_gradient", true)?;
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
        self.input(img, "scharr_pack")?;
        Ok(self.scharr_pass(img, "scharr_pack", false)?.0)
    }

    /// The Scharr pass as operation `label`: (Ix, Iy, I, 0) per pixel and, with `products`,
    /// the structure tensor's products (Ix^2, Ix Iy, Iy^2, 0) (else a 1x1 placeholder).
    pub(crate) fn scharr_pass(
        &mut self,
        img: &GpuImage<Gray>,
        label: &str,
        products: bool,
    ) -> Result<(GpuImage<Rgba>, GpuImage<Rgba>)> {
        let (w, h) = (img.width(), img.height());
        let (pipe, groups) = self.gradient_pass(w, h)?;
        let size = self.uniform(bytemuck::cast_slice(&[w, h, u32::from(products), 0]));
        let grad = self.output::<Rgba>(w, h)?;
        let tensor = if products {
            self.output::<Rgba>(w, h)?
        } else {
            self.output::<Rgba>(1, 1)?
        };
        let bind = self.bind_group(
            &pipe,
            &[
                size.buffer().as_entire_buffer_binding(),
                img.binding(),
                grad.binding(),
                tensor.binding(),
            ],
        );
        self.run(label, &[(pipe, bind, groups)]);
        Ok((grad, tensor))
    }

    /// The pipeline of the Scharr pass over a `w x h` level and its workgroups: on CPU
    /// adapters `flow/dense_grad_stream`, 4 x GRAD_ROWS pixels an invocation streamed through
    /// registers; on GPUs `flow/dense_grad`, one pixel an invocation.
    fn gradient_pass(&self, w: u32, h: u32) -> Result<(Arc<crate::gpu::Pipeline>, [u32; 3])> {
        if self.gpu.shape() == crate::gpu::KernelShape::Cpu {
            let spec = Spec::plain().with("BH", SpecValue::U32(GRAD_ROWS));
            let groups = [
                w.div_ceil(4).div_ceil(16),
                h.div_ceil(GRAD_ROWS).div_ceil(16),
                1,
            ];
            Ok((self.gpu.pipeline(Kernel::DenseGradStream, &spec)?, groups))
        } else {
            let groups = [w.div_ceil(16), h.div_ceil(16), 1];
            Ok((
                self.gpu.pipeline(Kernel::DenseGrad, &Spec::plain())?,
                groups,
            ))
        }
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

#[cfg(test)]
mod tests {
    use crate::gpu::{Gpu, GpuOptions, KernelShape};
    use crate::image::{GpuImage, Gray};

    fn reflect101(p: i64, n: i64) -> usize {
        crate::border::Border::Reflect101.index(p, n).unwrap() as usize
    }

    /// Both shapes of the Scharr pass give OpenCV's Scharr derivatives (reflect-101) divided
    /// by 32 exactly on integer pixels (every sum is an integer below 2^24 and 32 a power of
    /// two), and the products as f32 products of them; at widths modulo 4 and heights modulo
    /// the stream's rows of every kind, down to 1x1.
    #[test]
    fn scharr_pass_is_scharr_in_both_shapes() {
        for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
            let gpu = Gpu::with_options(GpuOptions {
                shape: Some(shape),
                ..Default::default()
            })
            .unwrap();
            for (w, h) in [(1usize, 1usize), (2, 3), (5, 17), (38, 16), (67, 35)] {
                let img: Vec<f32> = (0..w * h)
                    .map(|i| ((i * 2654435761) % 256) as f32)
                    .collect();
                let at = |x: i64, y: i64| {
                    f64::from(img[reflect101(y, h as i64) * w + reflect101(x, w as i64)])
                };
                let src = GpuImage::<Gray>::from_slice(&gpu, w as u32, h as u32, &img).unwrap();
                let mut rec = gpu.recorder();
                let (grad, tensor) = rec.scharr_pass(&src, "test", true).unwrap();
                rec.submit().unwrap();
                let grad = grad.download(&gpu).unwrap();
                let tensor = tensor.download(&gpu).unwrap();
                for y in 0..h as i64 {
                    for x in 0..w as i64 {
                        let ix = (3.0 * (at(x + 1, y - 1) + at(x + 1, y + 1))
                            + 10.0 * at(x + 1, y)
                            - 3.0 * (at(x - 1, y - 1) + at(x - 1, y + 1))
                            - 10.0 * at(x - 1, y))
                            / 32.0;
                        let iy = (3.0 * (at(x - 1, y + 1) + at(x + 1, y + 1))
                            + 10.0 * at(x, y + 1)
                            - 3.0 * (at(x - 1, y - 1) + at(x + 1, y - 1))
                            - 10.0 * at(x, y - 1))
                            / 32.0;
                        let i = y as usize * w + x as usize;
                        let (gx, gy) = (ix as f32, iy as f32);
                        assert_eq!(
                            grad[i],
                            [gx, gy, img[i], 0.0],
                            "{shape:?} {w}x{h} at ({x}, {y})"
                        );
                        assert_eq!(
                            tensor[i],
                            [gx * gx, gx * gy, gy * gy, 0.0],
                            "{shape:?} {w}x{h} at ({x}, {y})"
                        );
                    }
                }
            }
        }
    }
}
