//! Lucas-Kanade optical flow. Sparse pyramidal tracking with `cv2.calcOpticalFlowPyrLK`'s
//! semantics (Bouguet's iterative solve at every level, coarse to fine; Scharr gradients;
//! bilinear sampling; per-point status and error), thousands of points in one submission.

mod dense;
mod dis;
mod flo;
mod tracker;

pub use dense::DenseParams;
pub use dis::{DisParams, DisPreset};
pub use flo::{color_radius, flow_to_color, parse_flo, read_flo, write_flo};
pub use tracker::{draw_tracks, parse_points, Track, Tracker, TrackerParams};

use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{Complex, GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::{OpTiming, Recorder};

/// Parameters of [`Gpu::track_points`], with OpenCV's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LkParams {
    /// Odd window side (21 as OpenCV's default 21x21), up to 41.
    pub win_size: u32,
    /// Pyramid levels above the image (OpenCV's `maxLevel`, default 3).
    pub max_level: u32,
    /// Iterations per level at most.
    pub max_iters: u32,
    /// Stop when a step is at most this long, pixels.
    pub epsilon: f32,
    /// Points whose structure tensor's smaller eigenvalue (OpenCV's scale: over the window
    /// area, derivatives as its Scharr fixed point) is below this are lost.
    pub min_eig_threshold: f32,
    /// Forward-backward check: a point is lost when tracking it back from where it was found
    /// lands farther than this many pixels from where it started (`None`: no check).
    pub forward_backward: Option<f32>,
}

impl Default for LkParams {
    fn default() -> Self {
        LkParams {
            win_size: 21,
            max_level: 3,
            max_iters: 30,
            epsilon: 0.01,
            min_eig_threshold: 1e-4,
            forward_backward: None,
        }
    }
}

/// One tracked point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracked {
    /// Position in the next frame.
    pub x: f32,
    /// Row in the next frame.
    pub y: f32,
    /// Whether the point was tracked (OpenCV's status 1).
    pub found: bool,
    /// Mean absolute difference of the two windows at level 0 (OpenCV's default error).
    pub error: f32,
}

/// OpenCV's eigenvalue threshold is on derivatives 32 times the true ones, squared, and
/// 2^-20: 1024 times smaller than the true derivatives' eigenvalue.
const CV_EIG_SCALE: f32 = 1024.0;

impl Recorder<'_> {
    /// Records the sparse tracker for points held on the GPU (`[x, y]` per point, a
    /// `n x 1` image): returns `[x, y, found (1 or 0), error]` per point, in `next`.
    pub fn lk_track(
        &mut self,
        prev: &GpuImage<Gray>,
        next: &GpuImage<Gray>,
        points: &GpuImage<Complex>,
        params: &LkParams,
    ) -> Result<GpuImage<Rgba>> {
        prev.same_size(next, "optical flow (the two frames)")?;
        let (w, h) = (prev.width(), prev.height());
        if params.win_size.is_multiple_of(2) || !(3..=41).contains(&params.win_size) {
            return Err(Error::param(
                "window",
                format!(
                    "the window side must be odd, 3 to 41 pixels, got {}",
                    params.win_size
                ),
            ));
        }
        let levels = params.max_level + 1;
        let max = crate::pyramid::max_levels(w, h);
        let win = params.win_size;
        // Each level must still hold the window.
        let (mut lw, mut lh, mut fit) = (w, h, 0);
        while fit < levels && lw >= win.div_ceil(2) && lh >= win.div_ceil(2) {
            fit += 1;
            lw = lw.div_ceil(2);
            lh = lh.div_ceil(2);
        }
        if levels > max || fit < levels {
            return Err(Error::param(
                "levels",
                format!(
                    "a {w}x{h} frame allows at most {} pyramid levels above it for a {win}-pixel window, got {}",
                    fit.saturating_sub(1),
                    params.max_level
                ),
            ));
        }
        let n = points.width() * points.height();
        self.input(points, "lk_track")?;
        let state = self.output::<Rgba>(n, 1)?;
        let pp = self.gaussian_pyramid(prev, levels, Border::Reflect101)?;
        let np = self.gaussian_pyramid(next, levels, Border::Reflect101)?;
        // One invocation per point in the CPU shape; one workgroup of 64 per point on GPUs.
        let grouped = self.gpu.shape() != crate::gpu::KernelShape::Cpu;
        let kernel = if grouped {
            Kernel::LkSparseGroup
        } else {
            Kernel::LkSparse
        };
        let spec = if grouped {
            Spec::plain()
        } else {
            lk_sparse_spec(win)
        };
        let pipe = self.gpu.pipeline(kernel, &spec)?;
        // The CPU shape's invocations take every `lanes`-th point: about four each, in
        // workgroups of 8 (one lock-step group on lavapipe).
        let lanes = n.div_ceil(4).next_multiple_of(8).max(8);
        let groups = if grouped {
            [n.clamp(1, 65535), n.div_ceil(65535), 1]
        } else {
            [lanes / 8, 1, 1]
        };
        let mut dispatches = Vec::new();
        for level in (0..levels as usize).rev() {
            let (a, b) = (&pp[level], &np[level]);
            let packed = self.scharr_pack(a)?;
            let params_words: [u32; 12] = [
                a.width(),
                a.height(),
                n,
                win / 2,
                params.max_iters,
                u32::from(level + 1 == levels as usize),
                u32::from(level == 0),
                lanes,
                (1.0f32 / (1u32 << level) as f32).to_bits(),
                params.epsilon.to_bits(),
                (params.min_eig_threshold * CV_EIG_SCALE).to_bits(),
                0,
            ];
            let uniform = self.uniform(bytemuck::cast_slice(&params_words));
            let bind = self.bind_group(
                &pipe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    b.binding(),
                    packed.binding(),
                    points.binding(),
                    state.binding(),
                ],
            );
            dispatches.push((pipe.clone(), bind, groups));
        }
        // The window's taps, each iteration (the iterations of a point are sequential).
        let taps = u64::from(win * win);
        let per_lane = if grouped {
            taps.div_ceil(64)
        } else {
            taps * u64::from(n.div_ceil(lanes))
        };
        self.run_looped(
            "lk_sparse",
            &dispatches,
            per_lane * u64::from(params.max_iters + 2),
            None,
        );
        Ok(state)
    }
}

impl Gpu {
    /// Tracks `points` (pixel positions in `prev`) into `next`: `cv2.calcOpticalFlowPyrLK(prev,
    /// next, points, None, winSize, maxLevel, criteria)`. Both pyramids, the Scharr gradients
    /// and every level's solve for every point are one submission (two with the
    /// forward-backward check). A NaN point is returned lost.
    pub fn track_points(
        &self,
        prev: &GpuImage<Gray>,
        next: &GpuImage<Gray>,
        points: &[[f32; 2]],
        params: &LkParams,
    ) -> Result<Vec<Tracked>> {
        self.track_points_timed(prev, next, points, params, &mut Vec::new())
    }

    /// As [`Gpu::track_points`], adding the GPU time of its operations to `timings`.
    pub(crate) fn track_points_timed(
        &self,
        prev: &GpuImage<Gray>,
        next: &GpuImage<Gray>,
        points: &[[f32; 2]],
        params: &LkParams,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Vec<Tracked>> {
        prev.same_size(next, "optical flow (the two frames)")?;
        if points.is_empty() {
            return Ok(Vec::new());
        }
        let mut run =
            |a: &GpuImage<Gray>, b: &GpuImage<Gray>, pts: &[[f32; 2]]| -> Result<Vec<Tracked>> {
                let n = pts.len() as u32;
                let img = GpuImage::<Complex>::from_slice(self, n, 1, pts)?;
                let mut rec = self.recorder();
                let state = rec.lk_track(a, b, &img, params)?;
                timings.extend(rec.submit()?.ops);
                Ok(state
                    .download(self)?
                    .into_iter()
                    .map(|s| Tracked {
                        x: s[0],
                        y: s[1],
                        found: s[2] != 0.0,
                        error: s[3],
                    })
                    .collect())
            };
        let mut out = run(prev, next, points)?;
        if let Some(limit) = params.forward_backward {
            let back_pts: Vec<[f32; 2]> = out.iter().map(|t| [t.x, t.y]).collect();
            let back = run(next, prev, &back_pts)?;
            for ((t, b), p) in out.iter_mut().zip(&back).zip(points) {
                if !b.found || (b.x - p[0]).hypot(b.y - p[1]) > limit {
                    t.found = false;
                }
            }
        }
        Ok(out)
    }
}

/// The CPU shape's sparse tracker (`flow/lk_sparse`) for a window of `win` pixels a side: its
/// radius R.
fn lk_sparse_spec(win: u32) -> Spec {
    Spec::plain().with("R", SpecValue::I32((win / 2) as i32))
}

/// Every specialisation of the optical flow kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    (1..=20)
        .map(|r| (Kernel::LkSparse, lk_sparse_spec(2 * r + 1)))
        .chain(
            [
                Kernel::LkSparseGroup,
                Kernel::DenseGrad,
                Kernel::DenseRows,
                Kernel::DenseBox,
                Kernel::DenseCols,
                Kernel::DenseUpsample,
                Kernel::FlowColor,
            ]
            .into_iter()
            .map(|k| (k, Spec::plain())),
        )
        .chain(std::iter::once((
            Kernel::DenseGradStream,
            Spec::plain().with("BH", SpecValue::U32(dense::GRAD_ROWS)),
        )))
        .chain(dis::kernel_specs())
        .collect()
}
