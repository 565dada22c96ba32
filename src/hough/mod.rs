//! Hough transforms with `cv2.HoughLines` and `cv2.HoughLinesP` semantics.
//!
//! Lines ([`Gpu::hough_lines`]): the edge pixels of an edge map (non-zero is an edge, as
//! OpenCV takes an 8-bit map) are gathered into a list on the GPU (`hough/lines_points`),
//! each votes once per angle into a `numangle x numrho` accumulator with atomics
//! (`hough/lines_vote`, OpenCV's f32 tables and rounding), and the accumulator's local
//! maxima above the threshold are picked on the GPU (`hough/lines_peaks`); the host only
//! sorts the peaks, strongest first, as OpenCV does. One submission.
//!
//! Circles ([`Gpu::hough_circles`]): `cv2.HoughCircles` with `HOUGH_GRADIENT` (see
//! [`HoughCircles`]): Canny, the centre votes and their peaks on the GPU, the radii on the
//! host.
//!
//! Segments ([`Gpu::hough_lines_p`], [`hough_segments`]): OpenCV's probabilistic transform
//! is sequential by construction (each point's votes depend on the segments already taken
//! out, in an order drawn from OpenCV's random generator), so it runs on the host, the
//! points visited in OpenCV's order with its generator: the segments are cv2.HoughLinesP's.

mod circles;
mod probabilistic;

pub use circles::{Circle, HoughCircles};
pub use probabilistic::hough_segments;

use crate::error::{Error, Result};
use crate::gpu::{Gpu, KernelShape};
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::{OpTiming, Recorder};

/// Parameters of [`Gpu::hough_lines`], as `cv2.HoughLines(edges, rho, theta, threshold,
/// min_theta=, max_theta=)` (the multi-scale `srn` and `stn` are not offered).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoughLines {
    /// Distance resolution of the accumulator, pixels.
    pub rho: f64,
    /// Angle resolution, radians.
    pub theta: f64,
    /// A line needs more votes than this.
    pub threshold: u32,
    /// Smallest angle tried, radians (0 by default).
    pub min_theta: f64,
    /// Largest angle tried, radians (pi by default; an angle pi apart from the first is
    /// dropped, as OpenCV does, since it is the same line).
    pub max_theta: f64,
}

impl HoughLines {
    /// `rho` pixels, `theta` radians and `threshold` votes, every angle from 0 to pi.
    pub fn new(rho: f64, theta: f64, threshold: u32) -> HoughLines {
        HoughLines {
            rho,
            theta,
            threshold,
            min_theta: 0.0,
            max_theta: std::f64::consts::PI,
        }
    }

    fn check(&self) -> Result<()> {
        check_resolution(self.rho, self.theta)?;
        let pi = std::f64::consts::PI;
        if !(self.min_theta.is_finite() && self.max_theta.is_finite())
            || self.min_theta < 0.0
            || self.max_theta > pi
            || self.max_theta < self.min_theta
        {
            return Err(Error::param(
                "theta range",
                format!(
                    "the angles must satisfy 0 <= min_theta <= max_theta <= pi, got {} .. {}",
                    self.min_theta, self.max_theta
                ),
            ));
        }
        Ok(())
    }

    /// Angles of the accumulator (OpenCV's `computeNumangle`).
    fn numangle(&self) -> u32 {
        let step = f64::from(self.theta as f32);
        let mut n = ((self.max_theta - self.min_theta) / step).floor() as i64 + 1;
        if n > 1 && (std::f64::consts::PI - (n - 1) as f64 * step).abs() < step / 2.0 {
            n -= 1;
        }
        n.max(1) as u32
    }

    /// OpenCV's f32 `(cos, sin) / rho` of each angle, the angle stepped in f32 from
    /// `min_theta`.
    fn table(&self, numangle: u32) -> Vec<[f32; 2]> {
        let irho = 1.0 / self.rho as f32;
        let step = self.theta as f32;
        let mut ang = self.min_theta as f32;
        (0..numangle)
            .map(|_| {
                let a = f64::from(ang);
                let t = [
                    (a.cos() * f64::from(irho)) as f32,
                    (a.sin() * f64::from(irho)) as f32,
                ];
                ang += step;
                t
            })
            .collect()
    }
}

/// A line `x cos(theta) + y sin(theta) = rho` and the votes it got, as
/// `cv2.HoughLinesWithAccumulator` returns it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Signed distance from the top-left pixel's centre, pixels.
    pub rho: f32,
    /// Angle of the line's normal, radians (0: a vertical line, pi / 2: a horizontal one).
    pub theta: f32,
    /// Edge pixels that voted for it.
    pub votes: u32,
}

/// Parameters of [`Gpu::hough_lines_p`], as `cv2.HoughLinesP(edges, rho, theta, threshold,
/// minLineLength=, maxLineGap=)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoughLinesP {
    /// Distance resolution of the accumulator, pixels.
    pub rho: f64,
    /// Angle resolution, radians.
    pub theta: f64,
    /// Votes a line needs (at least this many).
    pub threshold: u32,
    /// Shorter segments are dropped (pixels along x or y, rounded as OpenCV).
    pub min_line_length: f64,
    /// Largest gap of non-edge pixels a segment bridges (pixels, rounded).
    pub max_line_gap: f64,
}

impl HoughLinesP {
    /// `rho` pixels, `theta` radians and `threshold` votes; no minimum length and no gap, as
    /// cv2.HoughLinesP's defaults.
    pub fn new(rho: f64, theta: f64, threshold: u32) -> HoughLinesP {
        HoughLinesP {
            rho,
            theta,
            threshold,
            min_line_length: 0.0,
            max_line_gap: 0.0,
        }
    }

    pub(crate) fn check(&self) -> Result<()> {
        check_resolution(self.rho, self.theta)?;
        for (name, v) in [
            ("minimum line length", self.min_line_length),
            ("maximum line gap", self.max_line_gap),
        ] {
            if !(v.is_finite() && (0.0..=1e6).contains(&v)) {
                return Err(Error::param(
                    name,
                    format!("the {name} must be 0 to 1e6 pixels, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// A segment from `(x1, y1)` to `(x2, y2)`, pixel coordinates, as cv2.HoughLinesP's rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// One end's column.
    pub x1: i32,
    /// One end's row.
    pub y1: i32,
    /// The other end's column.
    pub x2: i32,
    /// The other end's row.
    pub y2: i32,
}

fn check_resolution(rho: f64, theta: f64) -> Result<()> {
    if !(rho.is_finite() && rho > 0.0) {
        return Err(Error::param(
            "rho",
            format!("the distance resolution rho must be a positive number of pixels, got {rho}"),
        ));
    }
    if !(theta.is_finite() && theta > 0.0 && theta <= std::f64::consts::PI) {
        return Err(Error::param(
            "theta",
            format!(
                "the angle resolution theta must be above 0 and at most pi radians, got {theta}"
            ),
        ));
    }
    Ok(())
}

/// Distance bins for a `w x h` map at resolution `rho` (OpenCV's `numrho`: every distance
/// within +-(w + h)).
fn numrho(w: u32, h: u32, rho: f64) -> u32 {
    let n = (2.0 * (w as f32 + h as f32) + 1.0) / rho as f32;
    n.round_ties_even().max(1.0) as u32
}

/// Largest accumulator gpucv makes (one storage binding on every adapter it supports).
const MAX_BINS: u64 = 1 << 25;
/// Peaks the first run has room for (it runs again with room where more are found).
pub(crate) const FIRST_CAPACITY: u32 = 4096;
/// Invocations that share the votes (each takes every `lanes`-th point).
const VOTE_LANES: u32 = 64 * 1024;

/// The accumulator of a `w x h` map: angles, distance bins; an error where it would not fit.
fn accumulator_size(params: &HoughLines, w: u32, h: u32) -> Result<(u32, u32)> {
    let (na, nr) = (params.numangle(), numrho(w, h, params.rho));
    if u64::from(na) * u64::from(nr) > MAX_BINS {
        return Err(Error::param(
            "resolution",
            format!(
                "{na} angles x {nr} distances is more than the {MAX_BINS} accumulator bins \
                 gpucv allots: choose a coarser rho or theta"
            ),
        ));
    }
    Ok((na, nr))
}

fn check_map(edges: &GpuImage<Gray>) -> Result<()> {
    if edges.width() > 65535 || edges.height() > 65535 {
        return Err(Error::param(
            "edge map",
            format!(
                "the Hough transforms take edge maps of up to 65535 pixels a side, got {}x{}",
                edges.width(),
                edges.height()
            ),
        ));
    }
    Ok(())
}

/// The votes of a recorded accumulator and the lists the peaks are read from.
pub(crate) struct Votes {
    peaks: GpuImage<Gray>,
    capacity: u32,
    numrho: u32,
}

impl Recorder<'_> {
    /// The edge pixels (non-zero) of a map as a list (`hough/lines_points`): word 0 the
    /// count, then `x | y << 16` a point, in no particular order.
    pub(crate) fn edge_points(&mut self, edges: &GpuImage<Gray>) -> Result<GpuImage<Gray>> {
        let (w, h) = (edges.width(), edges.height());
        let points = self.list(w * h + 1)?;
        let seg = if self.gpu.shape() == KernelShape::Cpu {
            CPU_SEG
        } else {
            1
        };
        let pipe = self.gpu.pipeline(Kernel::HoughPoints, &points_spec(seg))?;
        let u = self.uniform(bytemuck::cast_slice(&[w, h, 0, 0]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                edges.binding(),
                points.binding(),
            ],
        );
        self.run(
            "hough_points",
            &[(pipe, bind, [w.div_ceil(16 * seg), h.div_ceil(16), 1])],
        );
        Ok(points)
    }

    /// The Hough accumulator of an edge map (non-zero pixels are edges), `numrho` columns of
    /// distance by `numangle` rows of angle, and its local maxima above the threshold
    /// appended to a list with room for `capacity`.
    pub(crate) fn hough_votes(
        &mut self,
        edges: &GpuImage<Gray>,
        params: &HoughLines,
        capacity: u32,
    ) -> Result<Votes> {
        params.check()?;
        check_map(edges)?;
        self.input(edges, "hough_lines")?;
        let (w, h) = (edges.width(), edges.height());
        let (na, nr) = accumulator_size(params, w, h)?;
        let cpu = self.gpu.shape() == KernelShape::Cpu;
        let points = self.edge_points(edges)?;
        // The votes.
        let accum = self.output::<Gray>(nr, na)?;
        self.encoder().clear_buffer(accum.buffer(), 0, None);
        let table: Vec<f32> = params.table(na).into_iter().flatten().collect();
        let trig = self.storage_data(bytemuck::cast_slice(&table));
        // Both shapes bind the parameters, the points, the table and the accumulator.
        let vote_bind = |rec: &mut Self, pipe: &crate::gpu::Pipeline, words: [u32; 4]| {
            let u = rec.uniform(bytemuck::cast_slice(&words));
            rec.bind_group(
                pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    points.binding(),
                    trig.buffer().as_entire_buffer_binding(),
                    accum.binding(),
                ],
            )
        };
        if cpu {
            // An invocation per angle over every point, in chunks of points where the driver
            // cuts long loops.
            let pipe = self.gpu.pipeline(Kernel::HoughVoteRows, &Spec::plain())?;
            let chunk = self.gpu.loop_budget().unwrap_or(u32::MAX).min(w * h).max(1);
            let mut dispatches = Vec::new();
            for first in (0..w * h).step_by(chunk as usize) {
                let bind = vote_bind(self, &pipe, [na, nr, first, chunk]);
                dispatches.push((pipe.clone(), bind, [na.div_ceil(8), 1, 1]));
            }
            self.run_looped(
                "hough_vote",
                &dispatches,
                u64::from(chunk),
                Some("an angle's votes are added in order, without atomics, on CPU adapters"),
            );
        } else {
            let lanes = VOTE_LANES.min((w * h).div_ceil(64).max(1) * 64);
            let pipe = self.gpu.pipeline(Kernel::HoughVote, &Spec::plain())?;
            let bind = vote_bind(self, &pipe, [na, nr, lanes, 0]);
            // Typical edge maps hold a tenth of the pixels or less.
            let per_lane = u64::from((w * h / 10).div_ceil(lanes)) * u64::from(na);
            self.run_looped(
                "hough_vote",
                &[(pipe, bind, [lanes / 64, 1, 1])],
                per_lane,
                None,
            );
        }
        // The peaks.
        let peaks = self.list(2 * capacity + 1)?;
        let pipe = self.gpu.pipeline(Kernel::HoughPeaks, &Spec::plain())?;
        let u = self.uniform(bytemuck::cast_slice(&[na, nr, params.threshold, capacity]));
        let bind = self.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                accum.binding(),
                peaks.binding(),
            ],
        );
        self.run(
            "hough_peaks",
            &[(pipe, bind, [nr.div_ceil(64), na.div_ceil(4), 1])],
        );
        Ok(Votes {
            peaks,
            capacity,
            numrho: nr,
        })
    }
}

impl Gpu {
    /// The lines of an edge map (non-zero pixels are edges), strongest first:
    /// `cv2.HoughLinesWithAccumulator(edges, rho, theta, threshold, min_theta=, max_theta=)`.
    /// The angle steps and the vote rounding are OpenCV's; the accumulator and its peaks are
    /// found on the GPU in one submission.
    pub fn hough_lines(&self, edges: &GpuImage<Gray>, params: &HoughLines) -> Result<Vec<Line>> {
        self.hough_lines_timed(edges, params, &mut Vec::new())
    }

    /// As [`Gpu::hough_lines`], adding the GPU time of its operations to `timings`.
    pub fn hough_lines_timed(
        &self,
        edges: &GpuImage<Gray>,
        params: &HoughLines,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Vec<Line>> {
        let mut capacity = FIRST_CAPACITY;
        loop {
            let mut rec = self.recorder();
            let votes = rec.hough_votes(edges, params, capacity)?;
            timings.extend(rec.submit()?.ops);
            let found = votes.peaks.download_prefix(self, 1)?[0].to_bits();
            if found > votes.capacity {
                capacity = found;
                continue;
            }
            let words: Vec<u32> = votes
                .peaks
                .download_prefix(self, 1 + 2 * u64::from(found))?
                .into_iter()
                .map(f32::to_bits)
                .collect();
            let mut peaks: Vec<(u32, u32)> = words[1..].chunks(2).map(|c| (c[0], c[1])).collect();
            // OpenCV's order: more votes first, then the smaller bin (angle, then distance).
            peaks.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            let (nr, theta) = (votes.numrho, params.theta as f32);
            let half = (nr - 1) as f32 * 0.5;
            return Ok(peaks
                .into_iter()
                .map(|(bin, v)| {
                    let (n, r) = (bin / nr, bin % nr);
                    Line {
                        rho: (r as f32 - half) * params.rho as f32,
                        theta: params.min_theta as f32 + n as f32 * theta,
                        votes: v,
                    }
                })
                .collect());
        }
    }

    /// The segments of an edge map (non-zero pixels are edges), as `cv2.HoughLinesP(edges,
    /// rho, theta, threshold, minLineLength=, maxLineGap=)` finds them, in its order (see
    /// [`hough_segments`]; the map is read back and the transform runs on the host).
    pub fn hough_lines_p(
        &self,
        edges: &GpuImage<Gray>,
        params: &HoughLinesP,
    ) -> Result<Vec<Segment>> {
        params.check()?;
        check_map(edges)?;
        let map = edges.download(self)?;
        hough_segments(&map, edges.width(), edges.height(), params)
    }
}

/// Pixels along a row an invocation of `hough/lines_points` takes on CPU adapters.
const CPU_SEG: u32 = 16;

fn points_spec(seg: u32) -> Spec {
    Spec::plain().with("SEG", SpecValue::U32(seg))
}

/// Every kernel of the family, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [Kernel::HoughVote, Kernel::HoughVoteRows, Kernel::HoughPeaks]
        .into_iter()
        .map(|k| (k, Spec::plain()))
        .chain([1, CPU_SEG].map(|s| (Kernel::HoughPoints, points_spec(s))))
        .chain(circles::kernel_specs())
        .collect()
}
