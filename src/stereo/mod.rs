//! Census-transform stereo with semi-global matching (Zabih and Woodfill 1994; Hirschmueller
//! 2008), after libSGM and OpenCV's StereoSGBM: census of the left and right views, Hamming
//! matching costs over a disparity range `[min, min + num)`, cost aggregation along 4 or 8
//! paths with penalties P1 and P2, winner-takes-all with a uniqueness test and subpixel
//! refinement, a 3x3 median, the left-right consistency check and optional hole filling.
//! Disparities are left-view pixels; invalid ones are `+inf`, never 0.
//!
//! Memory: the aggregated cost S is kept as u16 for one band of rows at a time (`width x rows x
//! num` x 2 bytes within one storage binding; on the CPU shape `num` rounded up to 16, and the
//! matching costs are stored too, a byte each, which the GPU shapes recompute). When
//! the whole image fits, SGM is exact; otherwise the image is cut into row bands that overlap
//! by a margin (up to 32 rows), so that vertical and diagonal paths enter each band's core
//! already converged. Horizontal paths always run across the whole row.

use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{GpuImage, Gray, Rgba8};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::pool::Lease;
use crate::recording::Recorder;
use std::sync::Arc;

/// Bounds of the per-lane disparity arrays of `stereo/aggregate_lanes` (a specialisation each).
pub(crate) const MAX_D_BUCKETS: [u32; 4] = [64, 128, 256, 512];

/// Rows of one invocation of `stereo/census_stream`.
const CENSUS_ROWS: u32 = 16;

/// The specialisation of `stereo/census_stream` for a census window.
pub(crate) fn census_stream_spec(c: &Census) -> Spec {
    Spec::plain()
        .with("RX", SpecValue::U32(c.width / 2))
        .with("RY", SpecValue::U32(c.height / 2))
        .with("SYM", SpecValue::U32(u32::from(c.symmetric)))
        .with("BH", SpecValue::U32(CENSUS_ROWS))
}

/// The binding of one buffer of planes: its requested size (a pooled buffer may be larger).
fn plane_binding((lease, bytes): &(Arc<Lease>, u64)) -> wgpu::BufferBinding<'_> {
    wgpu::BufferBinding {
        buffer: lease.buffer(),
        offset: 0,
        size: wgpu::BufferSize::new(*bytes),
    }
}

/// The specialisation of the CPU shape's SGM kernels for the disparities searched: NUM_D, and
/// MAX_D, the layout's disparities per pixel.
pub(crate) fn cpu_sgm_spec(num_d: u32) -> Spec {
    Spec::plain()
        .with("NUM_D", SpecValue::U32(num_d))
        .with("MAX_D", SpecValue::U32(cpu_layout_disparities(num_d)))
}

/// The specialisation of `stereo/aggregate` (the CPU shape): what it writes, S as u16 pairs
/// or (`bytes`) a plane of its own.
pub(crate) fn aggregate_spec(num_d: u32, bytes: bool) -> Spec {
    cpu_sgm_spec(num_d).with("BYTES", SpecValue::U32(u32::from(bytes)))
}

/// The specialisation of `stereo/aggregate_choose` for the disparities and paths.
pub(crate) fn choose_spec(num_d: u32, paths: u32) -> Spec {
    cpu_sgm_spec(num_d).with("PATHS", SpecValue::U32(paths))
}

/// The disparities per pixel of the CPU shape's layout (`stereo/costs`, `stereo/aggregate`,
/// `stereo/select`, whose MAX_D it is): the searched ones rounded up to 16.
pub(crate) fn cpu_layout_disparities(num: u32) -> u32 {
    num.next_multiple_of(16)
}

/// Lanes that share one path line in `stereo/aggregate_lanes` on the GPU shapes: 32, or the
/// device's smallest subgroup where that is smaller (the lanes of a line share a subgroup).
pub(crate) fn lanes_for(shape: KernelShape, subgroup_min: Option<u32>) -> u32 {
    match (shape, subgroup_min) {
        (KernelShape::Subgroup, Some(s)) => s.clamp(4, 32).next_power_of_two().min(32),
        _ => 32,
    }
}

/// The specialisation of `stereo/select_lanes` for a shape and lanes per pixel: `#import
/// lanes` is the subgroup or the workgroup-memory exchange.
pub(crate) fn select_spec(shape: KernelShape, lanes: u32) -> Spec {
    let module = if shape == KernelShape::Subgroup {
        "lanes_subgroup"
    } else {
        "lanes_workgroup"
    };
    Spec::plain()
        .with("LANES", SpecValue::U32(lanes))
        .with_import("lanes", module)
}

/// The specialisation of `stereo/aggregate_lanes` for a shape, lanes per line and
/// disparity bucket: that of the choice, with the words each lane holds.
pub(crate) fn lanes_spec(shape: KernelShape, lanes: u32, bucket: u32) -> Spec {
    select_spec(shape, lanes).with("WORDS", SpecValue::U32(bucket.div_ceil(2 * lanes)))
}

/// The largest number of disparities one run searches.
pub const MAX_DISPARITIES: u32 = 512;

/// Census window of [`StereoParams`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Census {
    /// Odd window width.
    pub width: u32,
    /// Odd window height.
    pub height: u32,
    /// Centre-symmetric census: compare pixel pairs mirrored about the centre (half the
    /// bits; allows windows up to 129 pixels).
    pub symmetric: bool,
    /// Noise threshold in grey levels (0..255 scale): bit i says that the neighbour is darker
    /// than the centre by more than this (i even) or brighter by at least this (i odd), so
    /// that differences within the camera's noise clear the bit in both views: a flat region
    /// then costs the same at every disparity, and the smoothness terms, not the noise,
    /// decide it. 0 gives the classic census's Hamming distances.
    pub threshold: u32,
}

impl Census {
    /// The default noise threshold, in grey levels: 2 keeps the Middlebury pairs' bad-2 within
    /// 0.45 % of the classic census's and takes the low-texture scene of
    /// `benches/stereo_accuracy.py` from 19.9 % to 17.3 % (the dense map).
    pub const DEFAULT_THRESHOLD: u32 = 2;

    /// A `width x height` census (9x7 is libSGM's) with the default noise threshold.
    pub fn new(width: u32, height: u32) -> Census {
        Census {
            width,
            height,
            symmetric: false,
            threshold: Census::DEFAULT_THRESHOLD,
        }
    }

    /// Bits per pixel.
    pub fn bits(&self) -> u32 {
        let n = self.width * self.height;
        if self.symmetric {
            (n - 1) / 2
        } else {
            n - 1
        }
    }

    fn check(&self) -> Result<()> {
        if self.width.is_multiple_of(2)
            || self.height.is_multiple_of(2)
            || self.width * self.height < 9
        {
            return Err(Error::param(
                "census",
                format!(
                    "the census window must have odd sides, at least 3x3, got {}x{}",
                    self.width, self.height
                ),
            ));
        }
        if self.threshold > 255 {
            return Err(Error::param(
                "census",
                format!(
                    "the census threshold is in grey levels, 0 to 255, got {}",
                    self.threshold
                ),
            ));
        }
        if self.bits() > 64 {
            return Err(Error::param(
                "census",
                format!(
                    "a {}x{} census needs {} bits, more than 64 (use 9x7 or smaller, or the \
                     centre-symmetric census)",
                    self.width,
                    self.height,
                    self.bits()
                ),
            ));
        }
        Ok(())
    }
}

/// Subpixel refinement of [`StereoParams`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Subpixel {
    /// Integer disparities.
    None,
    /// The vertex of the parabola through the costs at d - 1, d, d + 1.
    Parabola,
    /// The crossing of two lines of equal and opposite slope (libSGM's; less biased
    /// towards integers for the L1-like census cost).
    Equiangular,
}

/// Parameters of [`Recorder::stereo_sgm`]. Two sets are ready: the default, a dense map
/// (holes filled, and the checks stricter because a rejected pixel is then filled from its
/// neighbours rather than lost), and [`StereoParams::sparse`], the strict output that keeps only
/// what both views and the costs agree on. Both use libSGM's census and penalties, and give
/// the best figures measured on the Middlebury pairs of `benches/stereo_accuracy.py` (bad-2
/// with holes counted for the dense map, bad-2 among the output pixels for the sparse one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoParams {
    /// Smallest disparity searched (may be negative or above 0).
    pub min_disparity: i32,
    /// Number of disparities searched, 1 to [`MAX_DISPARITIES`].
    pub num_disparities: u32,
    /// Census window.
    pub census: Census,
    /// 4 (horizontal and vertical) or 8 (with the diagonals) aggregation paths.
    pub paths: u32,
    /// Penalty of a disparity change of one.
    pub p1: u32,
    /// Penalty of a larger change (at least `p1`).
    pub p2: u32,
    /// Divide P2 by the intensity step along the path (not below P1): depth edges follow
    /// image edges.
    pub p2_gradient: bool,
    /// Subpixel refinement.
    pub subpixel: Subpixel,
    /// A disparity is kept when its cost is at most this times the best cost more than one
    /// disparity away (1.0: no test).
    pub uniqueness: f32,
    /// Left-right check: the right view's disparity must agree within this many pixels.
    pub lr_check: Option<f32>,
    /// 3x3 median of the valid disparities.
    pub median: bool,
    /// Fill invalid pixels along each row with the farther bounding disparity (a dense map;
    /// on by default, off in [`StereoParams::sparse`], as the filled values are guesses).
    pub fill_holes: bool,
    /// Bytes of GPU memory for the aggregated costs of one band (default and maximum: the
    /// adapter's storage binding limit).
    pub band_bytes: Option<u64>,
}

impl Default for StereoParams {
    /// The dense map: holes filled along rows, the left-right check exact (the right view's
    /// integer disparity must equal the left's rounded one) and uniqueness 0.9. On every pair of
    /// `benches/stereo_accuracy.py` this gives a lower bad-2 with holes counted than the sparse
    /// set filled (the stricter checks drop wrong values that the filling then replaces by
    /// better guesses) and than cv2.StereoSGBM.
    fn default() -> Self {
        StereoParams {
            min_disparity: 0,
            num_disparities: 128,
            census: Census::new(9, 7),
            paths: 8,
            p1: 10,
            p2: 120,
            p2_gradient: false,
            subpixel: Subpixel::Equiangular,
            uniqueness: 0.9,
            lr_check: Some(0.0),
            median: true,
            fill_holes: true,
            band_bytes: None,
        }
    }
}

impl StereoParams {
    /// The strict sparse output: no hole filling, the left-right check within 1 pixel and
    /// uniqueness 0.95 (libSGM's), so that invalid pixels (+inf) mark occlusions and
    /// ambiguous matches and what is left is rarely wrong.
    pub fn sparse() -> Self {
        StereoParams {
            uniqueness: 0.95,
            lr_check: Some(1.0),
            fill_holes: false,
            ..StereoParams::default()
        }
    }
}

/// The 8 path directions; the first 4 are the horizontal and vertical ones.
pub(crate) const DIRECTIONS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

/// Row bands of an SGM run over `height` rows when `max_rows` rows of costs fit: (first row,
/// rows, first core row, core rows); `None` when not even a band with margins fits.
pub fn bands(height: u32, max_rows: u32) -> Option<Vec<(u32, u32, u32, u32)>> {
    if max_rows >= height {
        return Some(vec![(0, height, 0, height)]);
    }
    let margin = (max_rows / 4).min(32);
    let core = max_rows.checked_sub(2 * margin).filter(|&c| c > 0)?;
    let mut out = Vec::new();
    let mut c0 = 0;
    while c0 < height {
        let c1 = (c0 + core).min(height);
        let y0 = c0.saturating_sub(margin);
        let y1 = (c1 + margin).min(height);
        out.push((y0, y1 - y0, c0, c1 - c0));
        c0 = c1;
    }
    Some(out)
}

/// Middlebury calibration (calib.txt): focal length (px), baseline and doffs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Focal length in pixels (`cam0`'s first entry).
    pub focal: f64,
    /// Baseline (Middlebury: millimetres), the unit of the depth.
    pub baseline: f64,
    /// x difference of the principal points.
    pub doffs: f64,
}

impl Calibration {
    /// Parses a Middlebury `calib.txt` (`cam0=[f 0 cx; 0 f cy; 0 0 1]`, `doffs=`,
    /// `baseline=`).
    pub fn parse(text: &str) -> Result<Calibration> {
        let mut focal = None;
        let mut baseline = None;
        let mut doffs = Some(0.0);
        for line in text.lines() {
            let Some((key, value)) = line.split_once('=') else {
                continue;
            };
            let value = value.trim();
            match key.trim() {
                "cam0" => {
                    focal = value
                        .trim_start_matches('[')
                        .split(|c: char| c.is_whitespace() || c == ';')
                        .find(|t| !t.is_empty())
                        .and_then(|t| t.parse::<f64>().ok());
                }
                "baseline" => baseline = value.parse::<f64>().ok(),
                "doffs" => doffs = value.parse::<f64>().ok(),
                _ => {}
            }
        }
        match (focal, baseline, doffs) {
            (Some(focal), Some(baseline), Some(doffs)) if focal > 0.0 && baseline > 0.0 => {
                Ok(Calibration {
                    focal,
                    baseline,
                    doffs,
                })
            }
            _ => Err(Error::param(
                "calibration",
                "calib.txt needs cam0=[f ...], baseline= and (optionally) doffs= with f and \
                 the baseline positive",
            )),
        }
    }
}

impl Recorder<'_> {
    fn sgm_lanes(&self) -> u32 {
        lanes_for(
            self.gpu.shape(),
            self.gpu.subgroup_sizes().map(|(min, _)| min),
        )
    }

    /// Disparity of the left view (pixels; `+inf` where invalid) from a rectified pair of
    /// grey images of the same size.
    pub fn stereo_sgm(
        &mut self,
        left: &GpuImage<Gray>,
        right: &GpuImage<Gray>,
        params: &StereoParams,
    ) -> Result<GpuImage<Gray>> {
        left.same_size(right, "stereo (the left and right views)")?;
        let (w, h) = (left.width(), left.height());
        let p = params;
        p.census.check()?;
        if p.num_disparities == 0 || p.num_disparities > MAX_DISPARITIES {
            return Err(Error::param(
                "disparities",
                format!(
                    "the number of disparities must be 1 to {MAX_DISPARITIES}, got {}",
                    p.num_disparities
                ),
            ));
        }
        let max_d = i64::from(p.min_disparity) + i64::from(p.num_disparities) - 1;
        if p.min_disparity.unsigned_abs() >= w || max_d >= i64::from(w) {
            return Err(Error::param(
                "disparities",
                format!(
                    "the disparity range [{}, {max_d}] is wider than the {w}-pixel image",
                    p.min_disparity
                ),
            ));
        }
        if p.paths != 4 && p.paths != 8 {
            return Err(Error::param(
                "paths",
                format!("SGM aggregates along 4 or 8 paths, got {}", p.paths),
            ));
        }
        if p.p1 == 0 || p.p2 < p.p1 || p.p2 > 4000 {
            return Err(Error::param(
                "penalties",
                format!(
                    "the penalties need 0 < P1 <= P2 <= 4000, got P1 {} and P2 {}",
                    p.p1, p.p2
                ),
            ));
        }
        if !(p.uniqueness > 0.0 && p.uniqueness <= 1.0) {
            return Err(Error::param(
                "uniqueness",
                format!(
                    "the uniqueness ratio must be in (0, 1], got {}",
                    p.uniqueness
                ),
            ));
        }
        if let Some(m) = p.lr_check {
            if !(m >= 0.0 && m.is_finite()) {
                return Err(Error::param(
                    "lr_check",
                    format!("the left-right tolerance must be >= 0 pixels, got {m}"),
                ));
            }
        }
        let limit = self.gpu.binding_limit();
        let census_bytes = u64::from(w) * u64::from(h) * 8;
        if census_bytes > limit {
            return Err(Error::TooLarge {
                width: w,
                height: h,
                bytes: census_bytes,
                limit_name: "max_storage_buffer_binding_size (the census of a view is one binding)",
                limit,
            });
        }
        self.input(left, "stereo_sgm")?;
        self.input(right, "stereo_sgm")?;
        let num_d2 = p.num_disparities.next_multiple_of(2);
        let shape = self.gpu.shape();
        // S's disparities per pixel: pairs on the GPU shapes, vec4s of 8 on the CPU shape.
        let layout_d = if shape == KernelShape::Cpu {
            cpu_layout_disparities(p.num_disparities)
        } else {
            num_d2
        };
        // The bands depend on the budget and the searched disparities only (so every shape
        // cuts the image alike), and S's band must fit one binding in the shape's layout.
        let row_bytes = u64::from(w) * u64::from(num_d2) * 2;
        let layout_row_bytes = u64::from(w) * u64::from(layout_d) * 2;
        // The CPU shape keeps each direction's path costs as bytes (planes, two to a binding)
        // where they fit a byte and a row runs in one dispatch, and adds them up as it chooses;
        // otherwise it accumulates S as u16 pairs and chooses in a pass of its own.
        let bytes_mode = shape == KernelShape::Cpu
            && p.census.bits() + p.p2 <= 255
            && self
                .gpu
                .loop_budget()
                .is_none_or(|b| u64::from(b) >= 3 * u64::from(w));
        let plane_row_bytes = u64::from(w) * u64::from(layout_d + 16);
        let budget = p.band_bytes.unwrap_or(limit).min(limit);
        let mut max_rows = (budget / row_bytes).min(limit / layout_row_bytes);
        if bytes_mode {
            max_rows = max_rows.min(limit / (2 * plane_row_bytes));
        }
        let max_rows = max_rows.min(u64::from(h)) as u32;
        let Some(bands) = bands(h, max_rows) else {
            return Err(Error::TooLarge {
                width: w,
                height: h,
                bytes: row_bytes * 16,
                limit_name: "the cost band (a band of 16 rows of width x disparities x 2 bytes must fit one storage binding)",
                limit: budget,
            });
        };
        let band_rows = bands.iter().map(|b| b.1).max().unwrap_or(1);

        // Census of both views: from a tile in workgroup memory on GPUs, streamed through
        // registers on the CPU shape.
        let (census_pipe, census_groups) = if shape == KernelShape::Cpu {
            let spec = census_stream_spec(&p.census);
            (
                self.gpu.pipeline(Kernel::StereoCensusStream, &spec)?,
                [w.div_ceil(4).div_ceil(16), h.div_ceil(CENSUS_ROWS), 1],
            )
        } else {
            (
                self.gpu.pipeline(Kernel::StereoCensus, &Spec::plain())?,
                [w.div_ceil(16), h.div_ceil(16), 1],
            )
        };
        let census_params: [u32; 8] = [
            w,
            h,
            p.census.width / 2,
            p.census.height / 2,
            u32::from(p.census.symmetric),
            (p.census.threshold as f32).to_bits(),
            0,
            0,
        ];
        let census_uniform = self.uniform(bytemuck::cast_slice(&census_params));
        let cl = self.output::<Gray>(2 * w, h)?;
        let cr = self.output::<Gray>(2 * w, h)?;
        let mut dispatches = Vec::new();
        for (src, dst) in [(left, &cl), (right, &cr)] {
            let bind = self.bind_group(
                &census_pipe,
                &[
                    census_uniform.buffer().as_entire_buffer_binding(),
                    src.binding(),
                    dst.binding(),
                ],
            );
            dispatches.push((census_pipe.clone(), bind, census_groups));
        }
        self.run_looped(
            "stereo_census",
            &dispatches,
            if shape == KernelShape::Cpu {
                u64::from(CENSUS_ROWS)
            } else {
                u64::from(p.census.width * p.census.height)
            },
            None,
        );

        let bucket = MAX_D_BUCKETS
            .into_iter()
            .find(|&b| b >= num_d2)
            .unwrap_or(MAX_DISPARITIES);
        // Lanes per path line (and per pixel of the choice) in the GPU shapes.
        let lanes = self.sgm_lanes();
        let cpu_spec = cpu_sgm_spec(p.num_disparities);
        let agg_pipe = match shape {
            KernelShape::Cpu => self.gpu.pipeline(
                Kernel::StereoAggregate,
                &aggregate_spec(p.num_disparities, bytes_mode),
            )?,
            _ => self.gpu.pipeline(
                Kernel::StereoAggregateLanes,
                &lanes_spec(shape, lanes, bucket),
            )?,
        };
        let select_pipe = match shape {
            KernelShape::Cpu if bytes_mode => self.gpu.pipeline(
                Kernel::StereoAggregateChoose,
                &choose_spec(p.num_disparities, p.paths),
            )?,
            KernelShape::Cpu => self.gpu.pipeline(Kernel::StereoSelect, &cpu_spec)?,
            _ => self
                .gpu
                .pipeline(Kernel::StereoSelectLanes, &select_spec(shape, lanes))?,
        };
        // S (u16 pairs), or the planes of all directions but the last, two to a buffer.
        let plane_vec4s = w * band_rows * (layout_d / 16 + 1);
        let (sums, planes) = if bytes_mode {
            let count = p.paths - 1;
            let mut planes: Vec<(Arc<Lease>, u64)> = Vec::new();
            for g in 0..count.div_ceil(2) {
                let n = (count - 2 * g).min(2);
                let bytes = u64::from(n * plane_vec4s) * 16;
                let lease = self
                    .gpu
                    .lease(bytes, wgpu::BufferUsages::STORAGE, "gpucv.sgm_planes");
                self.keep(&lease);
                planes.push((lease, bytes));
            }
            (None, planes)
        } else {
            (
                Some(self.output::<Gray>(w * layout_d / 2, band_rows)?),
                Vec::new(),
            )
        };
        // The CPU shape's matching costs, a byte per disparity.
        let costs = if shape == KernelShape::Cpu {
            Some((
                self.gpu.pipeline(Kernel::StereoCosts, &cpu_spec)?,
                self.output::<Gray>(w * layout_d / 4, band_rows)?,
            ))
        } else {
            None
        };
        let raw_l = self.output::<Gray>(w, h)?;
        let raw_r = self.output::<Gray>(w, h)?;
        let directions = &DIRECTIONS[..p.paths as usize];
        // Lines and the longest line's pixels of each direction in a band of `rows` rows.
        let geometry = |rows: u32, (dx, dy): (i32, i32)| {
            if dy == 0 {
                (rows, w)
            } else if dx == 0 {
                (w, rows)
            } else {
                (w + rows - 1, w.min(rows))
            }
        };
        let max_lines = w + band_rows;
        // Loop iterations per pixel of a line: the disparity pairs (the CPU shape); the
        // exchange and cost loops over a lane's words and the minimum across lanes.
        let words = bucket.div_ceil(2 * lanes);
        let lane_words = match shape {
            KernelShape::Cpu => 1,
            KernelShape::Subgroup => 2 * words + lanes.ilog2() + 1,
            KernelShape::Workgroup => 2 * words + lanes + 1,
        };
        // One dispatch runs every line to its end, except where the driver stops long loops
        // (see shaders/stereo/aggregate.wgsl): then each runs `steps` pixels.
        let steps = match self.gpu.loop_budget() {
            Some(budget) => (budget / lane_words).max(1),
            None => u32::MAX,
        };
        // Path state between the dispatches of a line, per direction for the lanes shape.
        let state_dirs = if shape == KernelShape::Cpu {
            1
        } else {
            p.paths
        };
        let state = self.output::<Gray>(layout_d + 2, max_lines * state_dirs)?;
        let sub = match p.subpixel {
            Subpixel::None => 0u32,
            Subpixel::Parabola => 1,
            Subpixel::Equiangular => 2,
        };
        // The CPU shape reads the stored costs, the GPU shapes the census of both views; they
        // write S or (the CPU shape's bytes) a plane in `target`.
        let agg_bind = |rec: &mut Self, words: &[u32], target: wgpu::BufferBinding<'_>| {
            let uniform = rec.uniform(bytemuck::cast_slice(words));
            let uniform = uniform.buffer().as_entire_buffer_binding();
            match &costs {
                Some((_, c)) => rec.bind_group(
                    &agg_pipe,
                    &[
                        uniform,
                        c.binding(),
                        left.binding(),
                        target.clone(),
                        state.binding(),
                    ],
                ),
                None => rec.bind_group(
                    &agg_pipe,
                    &[
                        uniform,
                        cl.binding(),
                        cr.binding(),
                        left.binding(),
                        target.clone(),
                        state.binding(),
                    ],
                ),
            }
        };
        for &(y0, rows, core0, core_rows) in &bands {
            let mut agg = Vec::new();
            let longest = directions
                .iter()
                .map(|&d| geometry(rows, d).1)
                .max()
                .unwrap_or(1);
            match shape {
                KernelShape::Cpu => {
                    if let Some((pipe, c)) = &costs {
                        let words: [u32; 8] = [
                            w,
                            y0,
                            rows,
                            p.min_disparity as u32,
                            0,
                            p.census.bits(),
                            0,
                            0,
                        ];
                        let uniform = self.uniform(bytemuck::cast_slice(&words));
                        let bind = self.bind_group(
                            pipe,
                            &[
                                uniform.buffer().as_entire_buffer_binding(),
                                cl.binding(),
                                cr.binding(),
                                c.binding(),
                            ],
                        );
                        self.run_looped(
                            "stereo_costs",
                            &[(pipe.clone(), bind, [w.div_ceil(16).div_ceil(16), rows, 1])],
                            u64::from(layout_d / 16),
                            None,
                        );
                    }
                    // With planes, the last direction (-1, 0) is the choice's own walk.
                    let walked = directions.iter().filter(|&&d| !bytes_mode || d != (-1, 0));
                    for (i, &(dx, dy)) in walked.enumerate() {
                        let (lines, len) = geometry(rows, (dx, dy));
                        let (target, plane0) = match &sums {
                            Some(s) => (s.binding(), 0),
                            None => (plane_binding(&planes[i / 2]), (i as u32 % 2) * plane_vec4s),
                        };
                        let mut step0 = 0;
                        while step0 < len {
                            let words: [u32; 20] = [
                                w,
                                h,
                                y0,
                                rows,
                                p.min_disparity as u32,
                                p.num_disparities,
                                layout_d,
                                p.p1,
                                p.p2,
                                u32::from(p.p2_gradient),
                                dx as u32,
                                dy as u32,
                                lines,
                                p.census.bits(),
                                u32::from(i == 0),
                                step0,
                                steps.min(len),
                                plane0,
                                0,
                                0,
                            ];
                            let bind = agg_bind(self, &words, target.clone());
                            agg.push((agg_pipe.clone(), bind, [lines.div_ceil(16), 1, 1]));
                            step0 = step0.saturating_add(steps);
                        }
                    }
                }
                _ => {
                    // Every direction in one dispatch, adding into S: S starts at zero.
                    let bytes = u64::from(w) * u64::from(rows) * u64::from(num_d2 / 2) * 4;
                    let s = sums.as_ref().expect("the lanes shapes keep S");
                    self.encoder().clear_buffer(s.buffer(), 0, Some(bytes));
                    let lines_per_group = 64 / lanes;
                    let mut dirs = [0u32; 32];
                    let mut most = 0;
                    for (i, &d) in directions.iter().enumerate() {
                        let (lines, len) = geometry(rows, d);
                        dirs[4 * i..4 * i + 4]
                            .copy_from_slice(&[d.0 as u32, d.1 as u32, lines, len]);
                        most = most.max(lines);
                    }
                    let mut step0 = 0;
                    while step0 < longest {
                        let mut words = vec![
                            w,
                            h,
                            y0,
                            rows,
                            p.min_disparity as u32,
                            p.num_disparities,
                            num_d2,
                            p.p1,
                            p.p2,
                            u32::from(p.p2_gradient),
                            p.census.bits(),
                            step0,
                            steps.min(longest),
                            max_lines,
                            0,
                            0,
                        ];
                        words.extend_from_slice(&dirs);
                        let bind = agg_bind(self, &words, sums.as_ref().expect("S").binding());
                        agg.push((
                            agg_pipe.clone(),
                            bind,
                            [most.div_ceil(lines_per_group), 1, p.paths],
                        ));
                        step0 = step0.saturating_add(steps);
                    }
                }
            }
            let bind = if bytes_mode {
                let params: [u32; 12] = [
                    w,
                    y0,
                    core0,
                    core_rows,
                    p.min_disparity as u32,
                    p.num_disparities,
                    p.p1,
                    p.p2,
                    u32::from(p.p2_gradient),
                    sub,
                    p.uniqueness.to_bits(),
                    plane_vec4s,
                ];
                let uniform = self.uniform(bytemuck::cast_slice(&params));
                let c = &costs.as_ref().expect("the CPU shape's costs").1;
                let mut bindings = vec![
                    uniform.buffer().as_entire_buffer_binding(),
                    c.binding(),
                    left.binding(),
                    raw_l.binding(),
                    raw_r.binding(),
                ];
                bindings.extend(planes.iter().map(|g| plane_binding(g)));
                self.bind_group(&select_pipe, &bindings)
            } else {
                let params: [u32; 12] = [
                    w,
                    y0,
                    core0,
                    core_rows,
                    p.min_disparity as u32,
                    p.num_disparities,
                    layout_d,
                    sub,
                    p.uniqueness.to_bits(),
                    0,
                    0,
                    0,
                ];
                let uniform = self.uniform(bytemuck::cast_slice(&params));
                self.bind_group(
                    &select_pipe,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        sums.as_ref().expect("S").binding(),
                        raw_l.binding(),
                        raw_r.binding(),
                    ],
                )
            };
            // Bands reuse one cost buffer: aggregate and select alternate, in order.
            let per_dispatch = u64::from(steps.min(longest))
                * u64::from(if shape == KernelShape::Cpu {
                    lane_words
                } else {
                    words
                });
            self.run_looped(
                "stereo_aggregate",
                &agg,
                per_dispatch,
                (shape != KernelShape::Cpu)
                    .then_some("the path recurrence: one step per pixel along each line"),
            );
            let (groups, select_loop) = match shape {
                KernelShape::Cpu if bytes_mode => (
                    [core_rows.div_ceil(16), 1, 1],
                    w + p.min_disparity.unsigned_abs(),
                ),
                KernelShape::Cpu => ([core_rows.div_ceil(16), 1, 1], w + layout_d),
                _ => (
                    [w.div_ceil(64 / lanes), core_rows, 1],
                    3 * p.num_disparities.div_ceil(lanes),
                ),
            };
            self.run_looped(
                if bytes_mode {
                    "stereo_choose"
                } else {
                    "stereo_select"
                },
                &[(select_pipe.clone(), bind, groups)],
                u64::from(select_loop),
                bytes_mode.then_some("the last path direction: one step per pixel along each row"),
            );
        }

        let out = self.output::<Gray>(w, h)?;
        let refine = self.gpu.pipeline(Kernel::StereoRefine, &Spec::plain())?;
        let params: [u32; 8] = [
            w,
            h,
            u32::from(p.median),
            u32::from(p.lr_check.is_some()),
            p.lr_check.unwrap_or(0.0).to_bits(),
            0,
            0,
            0,
        ];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind = self.bind_group(
            &refine,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                raw_l.binding(),
                raw_r.binding(),
                out.binding(),
            ],
        );
        let mut post = vec![(refine, bind, [w.div_ceil(16), h.div_ceil(16), 1])];
        if p.fill_holes {
            // An invocation per row on the CPU shape (a row is a short sequential scan there); a
            // workgroup of 256 per row on GPUs, which need the invocations.
            let (kernel, groups) = if shape == KernelShape::Cpu {
                (Kernel::StereoFill, [h.div_ceil(64), 1, 1])
            } else {
                (Kernel::StereoFillGroup, [h, 1, 1])
            };
            let fill = self.gpu.pipeline(kernel, &Spec::plain())?;
            let uniform = self.uniform(bytemuck::cast_slice(&[w, h, 0, 0]));
            let bind = self.bind_group(
                &fill,
                &[uniform.buffer().as_entire_buffer_binding(), out.binding()],
            );
            post.push((fill, bind, groups));
        }
        self.run("stereo_refine", &post);
        Ok(out)
    }

    /// Depth `Z = f B / (d + doffs)` from a disparity map (`+inf` where the disparity is
    /// invalid or `d + doffs <= 0`), in the baseline's unit.
    pub fn disparity_to_depth(
        &mut self,
        disparity: &GpuImage<Gray>,
        calib: &Calibration,
    ) -> Result<GpuImage<Gray>> {
        let (w, h) = (disparity.width(), disparity.height());
        self.input(disparity, "disparity_to_depth")?;
        let dst = self.output::<Gray>(w, h)?;
        let pipe = self.gpu.pipeline(Kernel::StereoDepth, &Spec::plain())?;
        let params: [u32; 4] = [
            w * h,
            w,
            ((calib.focal * calib.baseline) as f32).to_bits(),
            (calib.doffs as f32).to_bits(),
        ];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind = self.bind_group(
            &pipe,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                disparity.binding(),
                dst.binding(),
            ],
        );
        self.run(
            "disparity_to_depth",
            &[(pipe, bind, [w.div_ceil(256), h, 1])],
        );
        Ok(dst)
    }

    /// A colour image of `img` through the turbo colour map, `lo` dark blue to `hi` dark red;
    /// invalid values (`+inf`, NaN) black.
    pub fn colormap_turbo(
        &mut self,
        img: &GpuImage<Gray>,
        lo: f32,
        hi: f32,
    ) -> Result<GpuImage<Rgba8>> {
        let (w, h) = (img.width(), img.height());
        self.input(img, "colormap_turbo")?;
        let dst = self.output::<Rgba8>(w, h)?;
        let pipe = self.gpu.pipeline(Kernel::StereoColormap, &Spec::plain())?;
        let params: [u32; 4] = [w * h, w, lo.to_bits(), hi.to_bits()];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind = self.bind_group(
            &pipe,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                dst.binding(),
            ],
        );
        self.run("colormap_turbo", &[(pipe, bind, [w.div_ceil(256), h, 1])]);
        Ok(dst)
    }
}

/// Every specialisation of the stereo kernels that gpucv may compile, for naga validation:
/// each disparity bucket, and the lanes variants in both GPU shapes at every lane count.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs: Vec<(Kernel, Spec)> = [
        Kernel::StereoCensus,
        Kernel::StereoRefine,
        Kernel::StereoFill,
        Kernel::StereoFillGroup,
        Kernel::StereoDepth,
        Kernel::StereoColormap,
    ]
    .map(|k| (k, Spec::plain()))
    .into();
    for (w, h, symmetric) in [
        (9, 7, false),
        (5, 5, true),
        (1, 9, false),
        (13, 5, false),
        (11, 11, true),
    ] {
        specs.push((
            Kernel::StereoCensusStream,
            census_stream_spec(&Census {
                symmetric,
                ..Census::new(w, h)
            }),
        ));
    }
    // The CPU shape specialises for every number of disparities up to 512 (and its multiple
    // of 16): the extremes, an odd one and the common ones.
    for d in [1, 16, 37, 48, 64, 128, 256, 512] {
        for k in [Kernel::StereoCosts, Kernel::StereoSelect] {
            specs.push((k, cpu_sgm_spec(d)));
        }
        for bytes in [false, true] {
            specs.push((Kernel::StereoAggregate, aggregate_spec(d, bytes)));
        }
        for paths in [4, 8] {
            specs.push((Kernel::StereoAggregateChoose, choose_spec(d, paths)));
        }
    }
    for shape in [KernelShape::Subgroup, KernelShape::Workgroup] {
        for lanes in [4, 8, 16, 32] {
            for d in MAX_D_BUCKETS {
                specs.push((Kernel::StereoAggregateLanes, lanes_spec(shape, lanes, d)));
            }
            specs.push((Kernel::StereoSelectLanes, select_spec(shape, lanes)));
        }
    }
    specs
}
