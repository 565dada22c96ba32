//! Circles with `cv2.HoughCircles(img, HOUGH_GRADIENT, dp, minDist, param1, param2,
//! minRadius, maxRadius)`: Canny edges of the image (`param1` the upper threshold, half of it
//! the lower), each edge pixel's Sobel gradient walked both ways over the radius range into
//! a centre accumulator at `1 / dp` of the image (`hough/circles_vote`, OpenCV's fixed
//! point), the accumulator's local maxima above `param2` (`hough/circles_centres`), all on
//! the GPU in one submission; then, on the host as OpenCV does it, each centre's radius from
//! a histogram of its distances to the edge pixels (the best support per unit of radius),
//! the circles ordered by support and those closer than `minDist` to a stronger one dropped.

use super::check_map;
use crate::edges::Canny;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::OpTiming;

/// Parameters of [`Gpu::hough_circles`], named and defaulted as `cv2.HoughCircles`'s with
/// `HOUGH_GRADIENT`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoughCircles {
    /// Inverse resolution of the centre accumulator (1: the image's, 2: half of it); values
    /// below 1 count as 1.
    pub dp: f64,
    /// Smallest distance between the centres of two circles found, pixels.
    pub min_dist: f64,
    /// Canny's upper threshold (rounded; the lower is half of it, at least 1).
    pub param1: f64,
    /// Votes a centre needs (more than this, rounded), and the edge pixels a circle needs.
    pub param2: f64,
    /// Smallest radius, pixels (below 0 counts as 0).
    pub min_radius: i32,
    /// Largest radius, pixels: 0 for the image's larger side, below 0 for the centres only
    /// (radius 0), as OpenCV; at most `min_radius` becomes `min_radius + 2`.
    pub max_radius: i32,
}

impl HoughCircles {
    /// `cv2.HoughCircles(img, HOUGH_GRADIENT, dp, min_dist)` with OpenCV's defaults (param1
    /// 100, param2 100, every radius).
    pub fn new(dp: f64, min_dist: f64) -> HoughCircles {
        HoughCircles {
            dp,
            min_dist,
            param1: 100.0,
            param2: 100.0,
            min_radius: 0,
            max_radius: 0,
        }
    }

    fn check(&self) -> Result<()> {
        for (name, v) in [
            ("dp", self.dp),
            ("min_dist", self.min_dist),
            ("param1", self.param1),
            ("param2", self.param2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::param(
                    name,
                    format!("HoughCircles' {name} must be a positive number, got {v}"),
                ));
            }
        }
        if self.param1.round_ties_even() > 1e6 || self.dp > 1e4 {
            return Err(Error::param(
                "param1",
                format!(
                    "HoughCircles takes dp up to 1e4 and param1 up to 1e6, got {} and {}",
                    self.dp, self.param1
                ),
            ));
        }
        Ok(())
    }
}

/// A circle: its centre, radius (0 where only the centres were asked for) and the votes of
/// its centre's cell (cv2's fourth column with `CV_32FC4` output is the radius support).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre column, pixels.
    pub x: f32,
    /// Centre row, pixels.
    pub y: f32,
    /// Radius, pixels.
    pub radius: f32,
    /// Edge pixels at the chosen radius (the centre's votes with centres only).
    pub support: u32,
}

/// Centres the first run has room for.
const FIRST_CENTRES: u32 = 4096;
/// Invocations that share the votes.
const VOTE_LANES: u32 = 64 * 1024;

impl Gpu {
    /// The circles of a grey image (0..255, taken as 8 bits), strongest first:
    /// `cv2.HoughCircles(img, cv2.HOUGH_GRADIENT, dp, minDist, param1=, param2=,
    /// minRadius=, maxRadius=)`.
    pub fn hough_circles(
        &self,
        img: &GpuImage<Gray>,
        params: &HoughCircles,
    ) -> Result<Vec<Circle>> {
        self.hough_circles_timed(img, params, &mut Vec::new())
    }

    /// As [`Gpu::hough_circles`], adding the GPU time of its operations to `timings`, and the
    /// host's radius estimation (wall time) as `host_radii`.
    pub fn hough_circles_timed(
        &self,
        img: &GpuImage<Gray>,
        params: &HoughCircles,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Vec<Circle>> {
        params.check()?;
        check_map(img)?;
        let (w, h) = (img.width(), img.height());
        // OpenCV's arguments: the thresholds rounded, the radii completed.
        let canny_high = params.param1.round_ties_even() as i32;
        let threshold = params.param2.round_ties_even().max(0.0) as u32;
        let min_r = params.min_radius.max(0);
        let centres_only = params.max_radius < 0;
        let max_r = if params.max_radius <= 0 {
            w.max(h) as i32
        } else if params.max_radius <= min_r {
            min_r + 2
        } else {
            params.max_radius
        };
        let dp = (params.dp as f32).max(1.0);
        let idp = 1.0 / dp;
        let acols = (w as f32 * idp).ceil() as u32;
        let arows = (h as f32 * idp).ceil() as u32;
        let canny = Canny::new(f64::from((canny_high / 2).max(1)), f64::from(canny_high));
        let mut capacity = FIRST_CENTRES;
        loop {
            let mut rec = self.recorder();
            rec.input(img, "hough_circles")?;
            let edges = rec.canny(img, &canny)?;
            let points = rec.edge_points(&edges)?;
            let support = rec.list(w * h + 1)?;
            let accum = rec.output::<Gray>(acols + 2, arows + 2)?;
            rec.encoder().clear_buffer(accum.buffer(), 0, None);
            let pipe = self.pipeline(Kernel::HoughCirclesVote, &Spec::plain())?;
            let lanes = VOTE_LANES.min((w * h).div_ceil(64).max(1) * 64);
            let words: [u32; 8] = [
                w,
                h,
                acols,
                arows,
                min_r as u32,
                max_r as u32,
                idp.to_bits(),
                lanes,
            ];
            let u = rec.uniform(bytemuck::cast_slice(&words));
            let bind = rec.bind_group(
                &pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    img.binding(),
                    points.binding(),
                    accum.binding(),
                    support.binding(),
                ],
            );
            // Typical edge maps hold a tenth of the pixels or less.
            let per_lane =
                u64::from((w * h / 10).div_ceil(lanes)) * 2 * u64::from((max_r - min_r + 1) as u32);
            rec.run_looped(
                "hough_circle_votes",
                &[(pipe, bind, [lanes / 64, 1, 1])],
                per_lane,
                None,
            );
            let centres = rec.list(2 * capacity + 1)?;
            let pipe = self.pipeline(Kernel::HoughCirclesCentres, &Spec::plain())?;
            let u = rec.uniform(bytemuck::cast_slice(&[acols, arows, threshold, capacity]));
            let bind = rec.bind_group(
                &pipe,
                &[
                    u.buffer().as_entire_buffer_binding(),
                    accum.binding(),
                    centres.binding(),
                ],
            );
            rec.run(
                "hough_circle_centres",
                &[(pipe, bind, [acols.div_ceil(16), arows.div_ceil(16), 1])],
            );
            timings.extend(rec.submit()?.ops);
            let words = |list: &GpuImage<Gray>, n: u64| -> Result<Vec<u32>> {
                Ok(list
                    .download_prefix(self, n)?
                    .into_iter()
                    .map(f32::to_bits)
                    .collect())
            };
            let found = words(&centres, 1)?[0];
            if found > capacity {
                capacity = found;
                continue;
            }
            let nz = words(&support, 1)?[0];
            if nz == 0 || found == 0 {
                return Ok(Vec::new());
            }
            let c = words(&centres, 1 + 2 * u64::from(found))?;
            let mut cells: Vec<(u32, u32)> = c[1..].chunks(2).map(|p| (p[0], p[1])).collect();
            // OpenCV's order: more votes first, then the smaller cell.
            cells.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            let step = acols + 2;
            let min_dist = params.min_dist as f32;
            if centres_only {
                let mut out: Vec<Circle> = Vec::new();
                for &(cell, votes) in &cells {
                    let (x, y) = (cell % step, cell / step);
                    let c = Circle {
                        x: (x as f32 + 0.5) * dp,
                        y: (y as f32 + 0.5) * dp,
                        radius: 0.0,
                        support: votes,
                    };
                    if far_from(&out, out.len(), &c, min_dist) {
                        out.push(c);
                    }
                }
                return Ok(out);
            }
            // The support as a map, so that each centre reads only the window its radii
            // reach (as OpenCV's NZPointSet).
            let mut map = vec![false; (w * h) as usize];
            for &p in &words(&support, 1 + u64::from(nz))?[1..] {
                map[((p >> 16) * w + (p & 0xffff)) as usize] = true;
            }
            let support_map = SupportMap { map, w, h };
            let started = std::time::Instant::now();
            // The centres are independent: split over the host's cores (the order is
            // restored by the complete sort below).
            let radii = |part: &[(u32, u32)]| -> Vec<Circle> {
                part.iter()
                    .filter_map(|&(cell, _)| {
                        let (x, y) = (cell % step, cell / step);
                        let centre = ((x as f32 + 0.5) * dp, (y as f32 + 0.5) * dp);
                        estimate_radius(centre, &support_map, min_r, max_r, dp, threshold)
                    })
                    .collect()
            };
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(8));
            let per = cells.len().div_ceil(threads).max(1);
            let mut circles: Vec<Circle> = std::thread::scope(|scope| {
                let parts: Vec<_> = cells
                    .chunks(per)
                    .map(|part| scope.spawn(move || radii(part)))
                    .collect();
                parts
                    .into_iter()
                    .flat_map(|p| p.join().expect("a radius thread"))
                    .collect()
            });
            circles.sort_by(support_order);
            let circles = remove_overlaps(circles, min_dist);
            timings.push(OpTiming {
                label: "host_radii".into(),
                gpu_ms: started.elapsed().as_secs_f64() * 1e3,
            });
            return Ok(circles);
        }
    }
}

/// OpenCV's `cmpAccum`: more support first, then the larger radius, the smaller x, the
/// smaller y.
fn support_order(a: &Circle, b: &Circle) -> std::cmp::Ordering {
    b.support
        .cmp(&a.support)
        .then(b.radius.total_cmp(&a.radius))
        .then(a.x.total_cmp(&b.x))
        .then(a.y.total_cmp(&b.y))
}

/// Whether `c` is at least `min_dist` from each of the first `n` circles.
fn far_from(circles: &[Circle], n: usize, c: &Circle, min_dist: f32) -> bool {
    let d2 = min_dist * min_dist;
    circles[..n].iter().all(|p| {
        let (dx, dy) = (c.x - p.x, c.y - p.y);
        dx * dx + dy * dy >= d2
    })
}

/// Keeps each circle that is at least `min_dist` from every stronger one kept.
fn remove_overlaps(mut circles: Vec<Circle>, min_dist: f32) -> Vec<Circle> {
    if circles.len() <= 1 {
        return circles;
    }
    let mut kept = 1;
    for i in 1..circles.len() {
        let c = circles[i];
        if far_from(&circles, kept, &c, min_dist) {
            circles[kept] = c;
            kept += 1;
        }
    }
    circles.truncate(kept);
    circles
}

/// OpenCV's radius of a centre: the edge pixels between the radii binned 10 to a `dp`, and
/// from the outermost bin inwards, windows of 10 bins compared by support per unit of
/// radius; the circle is kept where its support exceeds the threshold.
/// The edge pixels with a gradient, as a `w x h` map.
struct SupportMap {
    map: Vec<bool>,
    w: u32,
    h: u32,
}

fn estimate_radius(
    centre: (f32, f32),
    support: &SupportMap,
    min_r: i32,
    max_r: i32,
    dr: f32,
    threshold: u32,
) -> Option<Circle> {
    const PER_DR: i32 = 10;
    let n_bins = (((max_r - min_r) as f32 / dr) * PER_DR as f32).round_ties_even() as i32;
    let (min2, max2) = ((min_r as f32) * min_r as f32, (max_r as f32) * max_r as f32);
    let mut bins = vec![0i32; n_bins.max(0) as usize];
    let mut any = false;
    // The window the radii reach (OpenCV's, truncated toward zero).
    let outer = (max_r + 1) as f32;
    let xs = ((centre.0 - outer) as i32).max(0)..((centre.0 + outer) as i32).min(support.w as i32);
    let ys = ((centre.1 - outer) as i32).max(0)..((centre.1 + outer) as i32).min(support.h as i32);
    for y in ys {
        let dy = centre.1 - y as f32;
        let dy2 = dy * dy;
        let row = &support.map[(y as u32 * support.w) as usize..][..support.w as usize];
        for x in xs.clone() {
            if !row[x as usize] {
                continue;
            }
            let dx = centre.0 - x as f32;
            let r2 = dx * dx + dy2;
            if min2 <= r2 && r2 <= max2 {
                any = true;
                let v = ((r2.sqrt() - min_r as f32) / dr * PER_DR as f32).round_ties_even() as i32;
                let bin = v.min(n_bins - 1).max(0);
                if let Some(b) = bins.get_mut(bin as usize) {
                    *b += 1;
                }
            }
        }
    }
    let (mut max_count, mut r_best) = (0i32, 0.0f32);
    if any {
        let mut j = n_bins - 1;
        while j > 0 {
            if bins[j as usize] != 0 {
                let up = j;
                let mut count = 0;
                while j > up - PER_DR && j >= 0 {
                    count += bins[j as usize];
                    j -= 1;
                }
                let r_cur = (up + j) as f32 / 2.0 / PER_DR as f32 * dr + min_r as f32;
                if count as f32 * r_best >= max_count as f32 * r_cur
                    || (r_best < f32::EPSILON && count >= max_count)
                {
                    r_best = r_cur;
                    max_count = count;
                }
            }
            j -= 1;
        }
    }
    (max_count > threshold as i32).then_some(Circle {
        x: centre.0,
        y: centre.1,
        radius: r_best,
        support: max_count as u32,
    })
}

/// The family's circle kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [Kernel::HoughCirclesVote, Kernel::HoughCirclesCentres]
        .into_iter()
        .map(|k| (k, Spec::plain()))
        .collect()
}
