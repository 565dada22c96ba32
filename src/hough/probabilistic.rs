//! The probabilistic Hough transform (Matas, Galambos and Kittler 2000) as OpenCV's
//! `HoughLinesP` runs it: the edge points visited in an order drawn from OpenCV's random
//! generator (`cv::RNG`, seeded with all ones), each point voting into the accumulator; where
//! a point lifts a bin to the threshold, the line through it is walked both ways in 16.16
//! fixed point until a gap longer than `max_line_gap`, its points are taken out (and their
//! votes, where the segment is long enough) and the segment is kept if it spans
//! `min_line_length` along x or y. The same input gives cv2's segments in cv2's order.

use super::{HoughLinesP, Segment};
use crate::cv_rng::CvRng;
use crate::error::{Error, Result};

/// cvRound of an f32 / f64: halves to even.
fn round_f32(v: f32) -> i32 {
    v.round_ties_even() as i32
}

/// The segments of a `w x h` edge map (non-zero values are edges, row-major), as
/// `cv2.HoughLinesP(edges, rho, theta, threshold, minLineLength=, maxLineGap=)` returns them,
/// in its order.
pub fn hough_segments(edges: &[f32], w: u32, h: u32, params: &HoughLinesP) -> Result<Vec<Segment>> {
    params.check()?;
    if edges.len() != (w as usize) * (h as usize) {
        return Err(Error::param(
            "edge map",
            format!(
                "{} values for a {w}x{h} edge map (needs {})",
                edges.len(),
                w as usize * h as usize
            ),
        ));
    }
    let (width, height) = (w as i32, h as i32);
    let rho = params.rho as f32;
    let theta = params.theta as f32;
    let irho = 1.0 / rho;
    let numangle = (std::f64::consts::PI / f64::from(theta))
        .round_ties_even()
        .max(1.0) as usize;
    let numrho = round_f32((2.0 * (width + height) as f32 + 1.0) / rho).max(1) as usize;
    if (numangle as u64) * (numrho as u64) > super::MAX_BINS {
        return Err(Error::param(
            "resolution",
            format!(
                "{numangle} angles x {numrho} distances is more than the {} accumulator bins \
                 gpucv allots: choose a coarser rho or theta",
                super::MAX_BINS
            ),
        ));
    }
    let line_length = params.min_line_length.round_ties_even() as i32;
    let line_gap = params.max_line_gap.round_ties_even() as i32;
    let threshold = params.threshold as i32;
    // OpenCV's table: (cos, sin) of n theta, in f64, over rho, to f32.
    let trig: Vec<(f32, f32)> = (0..numangle)
        .map(|n| {
            let a = n as f64 * f64::from(theta);
            (
                (a.cos() * f64::from(irho)) as f32,
                (a.sin() * f64::from(irho)) as f32,
            )
        })
        .collect();
    let offset = (numrho as i32 - 1) / 2;
    let bin = |n: usize, x: i32, y: i32| -> usize {
        let (c, s) = trig[n];
        let r = round_f32(x as f32 * c + y as f32 * s) + offset;
        n * numrho + r as usize
    };
    let mut accum = vec![0i32; numangle * numrho];
    let mut mask: Vec<bool> = edges.iter().map(|&v| v != 0.0).collect();
    let mut points: Vec<(i32, i32)> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .filter(|&(x, y)| mask[(y * width + x) as usize])
        .collect();
    // OpenCV seeds it with all ones.
    let mut rng = CvRng::new(u64::MAX);
    let mut lines = Vec::new();
    const SHIFT: i32 = 16;
    for count in (1..=points.len()).rev() {
        let idx = rng.below(count as u32) as usize;
        let (j, i) = points[idx];
        points[idx] = points[count - 1];
        // Taken out already, by a segment through it.
        if !mask[(i * width + j) as usize] {
            continue;
        }
        let (mut max_val, mut max_n) = (threshold - 1, 0usize);
        for n in 0..numangle {
            let b = bin(n, j, i);
            accum[b] += 1;
            if max_val < accum[b] {
                max_val = accum[b];
                max_n = n;
            }
        }
        if max_val < threshold {
            continue;
        }
        // Walk along the line, x or y a pixel a step (whichever moves more), the other in
        // 16.16 fixed point from the pixel's centre.
        let a = -trig[max_n].1;
        let b = trig[max_n].0;
        let (mut x0, mut y0) = (j, i);
        let (dx0, dy0, xflag);
        if a.abs() > b.abs() {
            xflag = true;
            dx0 = if a > 0.0 { 1 } else { -1 };
            dy0 = round_f32(b * (1 << SHIFT) as f32 / a.abs());
            y0 = (y0 << SHIFT) + (1 << (SHIFT - 1));
        } else {
            xflag = false;
            dy0 = if b > 0.0 { 1 } else { -1 };
            dx0 = round_f32(a * (1 << SHIFT) as f32 / b.abs());
            x0 = (x0 << SHIFT) + (1 << (SHIFT - 1));
        }
        let pixel = |x: i32, y: i32| -> (i32, i32) {
            if xflag {
                (x, y >> SHIFT)
            } else {
                (x >> SHIFT, y)
            }
        };
        let mut ends = [(0i32, 0i32); 2];
        for (k, end) in ends.iter_mut().enumerate() {
            let (dx, dy) = if k == 0 { (dx0, dy0) } else { (-dx0, -dy0) };
            let (mut x, mut y, mut gap) = (x0, y0, 0);
            loop {
                let (j1, i1) = pixel(x, y);
                if j1 < 0 || j1 >= width || i1 < 0 || i1 >= height {
                    break;
                }
                if mask[(i1 * width + j1) as usize] {
                    gap = 0;
                    *end = (j1, i1);
                } else {
                    gap += 1;
                    if gap > line_gap {
                        break;
                    }
                }
                x += dx;
                y += dy;
            }
        }
        let good = (ends[1].0 - ends[0].0).abs() >= line_length
            || (ends[1].1 - ends[0].1).abs() >= line_length;
        // Take the segment's points out (and their votes, where it is kept), up to each end.
        for (k, end) in ends.iter().enumerate() {
            let (dx, dy) = if k == 0 { (dx0, dy0) } else { (-dx0, -dy0) };
            let (mut x, mut y) = (x0, y0);
            loop {
                let (j1, i1) = pixel(x, y);
                let at = (i1 * width + j1) as usize;
                if mask[at] {
                    if good {
                        for n in 0..numangle {
                            accum[bin(n, j1, i1)] -= 1;
                        }
                    }
                    mask[at] = false;
                }
                if (j1, i1) == *end {
                    break;
                }
                x += dx;
                y += dy;
            }
        }
        if good {
            lines.push(Segment {
                x1: ends[0].0,
                y1: ends[0].1,
                x2: ends[1].0,
                y2: ends[1].1,
            });
        }
    }
    Ok(lines)
}
