//! Chessboard corners: `cv2.findChessboardCorners` and `cv2.cornerSubPix`.
//!
//! [`Gpu::find_chessboard_corners`] finds the board's inner corners as saddle points: the
//! scale-normalised Hessian determinant `sigma^4 (Ixy^2 - Ixx Iyy)` (large at an X junction,
//! whatever its angle; near zero on edges, negative on blobs) from derivative-of-Gaussian
//! filters on the GPU, its local maxima on the host, then a lattice grown from a seed corner
//! and its nearest neighbours, each next corner predicted from the ones before it in its row
//! or column and taken where a saddle point lies near the prediction. The board is found when
//! the lattice is exactly `cols x rows`. The corners are ordered as OpenCV orders them on its
//! boards: rows of `cols`, turning clockwise in the image from one row to the next, and the
//! first cell (corners 0, 1, cols, cols + 1) dark where the two ends differ in colour (cv2's
//! order on all 26 of opencv-doc's 9x6 views). On a square board (cols = rows) OpenCV's choice
//! among the quarter turns is not reproduced: the order may be cv2's turned by 90 degrees,
//! which calibrates the same. The corners are then refined by [`Gpu::corner_sub_pix`] in a 5x5
//! window.
//!
//! [`Gpu::corner_sub_pix`] is OpenCV's iteration, an invocation a corner
//! (`calib/corner_subpix`).

use std::collections::HashMap;

use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};

/// `cv2.cornerSubPix`'s window, zero zone and criteria.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubPix {
    /// Half the search window (`winSize`): the window is `2 w + 1` pixels a side.
    pub win: (u32, u32),
    /// Half the dead zone in the middle (`zeroZone`), or `None` (cv2's `(-1, -1)`).
    pub zero_zone: Option<(u32, u32)>,
    /// Most steps (`TERM_CRITERIA_MAX_ITER`), or `None` for OpenCV's 100.
    pub max_iter: Option<u32>,
    /// Stop when a step moves less than this (`TERM_CRITERIA_EPS`), or `None` for 0.
    pub epsilon: Option<f64>,
}

impl SubPix {
    /// A `2 w + 1` window without a zero zone, 30 steps or 0.001 px (the calibration samples'
    /// criteria).
    pub fn new(w: u32) -> SubPix {
        SubPix {
            win: (w, w),
            zero_zone: None,
            max_iter: Some(30),
            epsilon: Some(0.001),
        }
    }
}

impl Gpu {
    /// `cv2.cornerSubPix(img, corners, winSize, zeroZone, criteria)` on a grey image: each
    /// corner moved to the point its window's gradients point through.
    pub fn corner_sub_pix(
        &self,
        img: &GpuImage<Gray>,
        corners: &[[f32; 2]],
        params: &SubPix,
    ) -> Result<Vec<[f32; 2]>> {
        let (wx, wy) = params.win;
        if wx == 0 || wy == 0 || wx > 100 || wy > 100 {
            return Err(Error::param(
                "window",
                format!("the subpixel window's half sides are 1 to 100, got {wx}x{wy}"),
            ));
        }
        // A zero zone as large as the window is ignored, as OpenCV ignores it.
        let zero_zone = params.zero_zone.filter(|&(zx, zy)| zx < wx && zy < wy);
        if corners.is_empty() {
            return Ok(Vec::new());
        }
        if corners.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::param("corners", "corners must be finite"));
        }
        let n = u32::try_from(corners.len())
            .map_err(|_| Error::param("corners", "too many corners"))?;
        let max_iter = params.max_iter.unwrap_or(100).clamp(1, 100);
        // Every step visits the window's (2 wy + 1) rows of 2 wx + 2 loop steps.
        let steps = u64::from(max_iter) * u64::from(2 * wy + 1) * u64::from(2 * wx + 2);
        if let Some(budget) = self.loop_budget() {
            if steps > u64::from(budget) {
                return Err(Error::param(
                    "window",
                    format!(
                        "a {}x{} window and {max_iter} steps need {steps} loop steps a corner; this \
                         driver stops loops after {budget} (a Mesa lavapipe older than 25): a smaller \
                         window or fewer steps",
                        2 * wx + 1,
                        2 * wy + 1
                    ),
                ));
            }
        }
        let flat: Vec<f32> = corners.iter().flatten().copied().collect();
        let words = 2 * n;
        let (w, h) = (words.clamp(1, 4096), words.div_ceil(4096).max(1));
        let mut padded = flat.clone();
        padded.resize((w * h) as usize, 0.0);
        let buf = GpuImage::<Gray>::from_slice(self, w, h, &padded)?;
        let eps = params.epsilon.unwrap_or(0.0).max(0.0);
        let (zx, zy) = zero_zone.map_or((-1, -1), |(x, y)| (x as i32, y as i32));
        let words: [u32; 12] = [
            img.width(),
            img.height(),
            n,
            max_iter,
            wx,
            wy,
            zx as u32,
            zy as u32,
            ((eps * eps) as f32).to_bits(),
            0,
            0,
            0,
        ];
        let mut rec = self.recorder();
        rec.input(img, "corner_sub_pix")?;
        let pipe = self.pipeline(Kernel::CornerSubPix, &Spec::plain())?;
        let u = rec.uniform(bytemuck::cast_slice(&words));
        let bind = rec.bind_group(
            &pipe,
            &[
                u.buffer().as_entire_buffer_binding(),
                img.binding(),
                buf.binding(),
            ],
        );
        rec.run_looped(
            "corner_sub_pix",
            &[(pipe, bind, [n.div_ceil(64), 1, 1])],
            steps,
            None,
        );
        rec.submit()?;
        let out = buf.download_prefix(self, u64::from(2 * n))?;
        Ok(out.chunks(2).map(|p| [p[0], p[1]]).collect())
    }

    /// `cv2.findChessboardCorners(img, (cols, rows))`: the board's `cols x rows` inner corners
    /// in OpenCV's order (see the module), refined in a 5x5 window, or `None` where no board
    /// of that size is seen whole.
    pub fn find_chessboard_corners(
        &self,
        img: &GpuImage<Gray>,
        (cols, rows): (u32, u32),
    ) -> Result<Option<Vec<[f32; 2]>>> {
        if cols < 2 || rows < 2 || cols > 64 || rows > 64 {
            return Err(Error::param(
                "board",
                format!("a board has 2 to 64 inner corners a side, got {cols}x{rows}"),
            ));
        }
        let (w, h) = (img.width(), img.height());
        let grey = img.download(self)?;
        // The junction test's contrast floor: 10 levels of the 0..255 scale, relative to the
        // image's own range (so that images on a 0..1 scale work too).
        let (lo, hi) = grey
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        if hi.is_nan() || hi <= lo {
            return Ok(None);
        }
        let floor = (10.0f32).min(0.04 * (hi - lo));
        let keep = (4 * cols * rows).max(1000) as usize;
        for sigma in [2.0f32, 1.3, 3.2] {
            let candidates: Vec<[f32; 2]> = self
                .saddle_points(img, sigma, keep)?
                .into_iter()
                .filter(|&p| x_junction(&grey, (w, h), p, 2.5 * sigma, floor))
                .collect();
            if let Some(grid) = grow_board(&candidates, (cols as usize, rows as usize)) {
                let ordered = order(grid, (cols as usize, rows as usize), &grey, (w, h));
                let refined = self.corner_sub_pix(img, &ordered, &SubPix::new(2))?;
                return Ok(Some(refined));
            }
        }
        Ok(None)
    }

    /// The saddle points of `img` at scale `sigma`, strongest first: local maxima of the
    /// scale-normalised negative Hessian determinant above a fifth of the strongest, refined
    /// by a parabola through the neighbours.
    fn saddle_points(
        &self,
        img: &GpuImage<Gray>,
        sigma: f32,
        keep: usize,
    ) -> Result<Vec<[f32; 2]>> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut rec = self.recorder();
        let xx = rec.gaussian_derivative(img, sigma, 2, 0, Border::Reflect101)?;
        let yy = rec.gaussian_derivative(img, sigma, 0, 2, Border::Reflect101)?;
        let xy = rec.gaussian_derivative(img, sigma, 1, 1, Border::Reflect101)?;
        rec.submit()?;
        let (xx, yy, xy) = (xx.download(self)?, yy.download(self)?, xy.download(self)?);
        let s4 = sigma.powi(4);
        let r: Vec<f32> = (0..w * h)
            .map(|i| s4 * (xy[i] * xy[i] - xx[i] * yy[i]))
            .collect();
        let top = r
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max);
        if top <= 0.0 {
            return Ok(Vec::new());
        }
        let floor = 0.2 * top;
        let rad = (1.5 * sigma).round().max(2.0) as usize;
        let mut found: Vec<(f32, [f32; 2])> = Vec::new();
        for y in rad..h.saturating_sub(rad) {
            for x in rad..w.saturating_sub(rad) {
                let v = r[y * w + x];
                if !(v >= floor && v.is_finite()) {
                    continue;
                }
                let mut best = true;
                'window: for yy in y - rad..=y + rad {
                    for xx in x - rad..=x + rad {
                        let o = r[yy * w + xx];
                        // Ties go to the first in raster order.
                        if o > v || (o == v && (yy, xx) < (y, x)) {
                            best = false;
                            break 'window;
                        }
                    }
                }
                if !best {
                    continue;
                }
                let peak = |a: f32, b: f32, c: f32| {
                    let d = a - 2.0 * b + c;
                    if d < 0.0 {
                        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
                    } else {
                        0.0
                    }
                };
                let dx = peak(r[y * w + x - 1], v, r[y * w + x + 1]);
                let dy = peak(r[(y - 1) * w + x], v, r[(y + 1) * w + x]);
                found.push((v, [x as f32 + dx, y as f32 + dy]));
            }
        }
        found.sort_by(|a, b| b.0.total_cmp(&a.0));
        found.truncate(keep);
        Ok(found.into_iter().map(|(_, p)| p).collect())
    }
}

/// An X junction at `p`: on a circle of `radius` around it, 16 samples alternate twice between
/// darker and lighter than their mean (four sectors, as where four squares meet; an edge or
/// the board's rim gives two), opposite samples agree (the junction is point-symmetric), and
/// their range is at least `floor`.
fn x_junction(grey: &[f32], (w, h): (u32, u32), p: [f32; 2], radius: f32, floor: f32) -> bool {
    let at = |x: f32, y: f32| {
        let x = x.clamp(0.0, w as f32 - 1.001);
        let y = y.clamp(0.0, h as f32 - 1.001);
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (a, b) = (x - x0 as f32, y - y0 as f32);
        let i = y0 * w as usize + x0;
        let (x1, y1) = (
            (x0 + 1).min(w as usize - 1) - x0,
            if y0 + 1 < h as usize { w as usize } else { 0 },
        );
        (1.0 - a) * (1.0 - b) * grey[i]
            + a * (1.0 - b) * grey[i + x1]
            + (1.0 - a) * b * grey[i + y1]
            + a * b * grey[i + y1 + x1]
    };
    let v: Vec<f32> = (0..16)
        .map(|k| {
            let t = k as f32 * std::f32::consts::PI / 8.0;
            at(p[0] + radius * t.cos(), p[1] + radius * t.sin())
        })
        .collect();
    let mean = v.iter().sum::<f32>() / 16.0;
    let (lo, hi) = v
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let contrast = hi - lo;
    if contrast.is_nan() || contrast < floor {
        return false;
    }
    let changes = (0..16)
        .filter(|&k| (v[k] > mean) != (v[(k + 1) % 16] > mean))
        .count();
    let asym = (0..8).map(|k| (v[k] - v[k + 8]).abs()).sum::<f32>() / 8.0;
    changes == 4 && asym < 0.3 * contrast
}

type Cell = (i32, i32);

fn sub(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn len(a: [f32; 2]) -> f32 {
    a[0].hypot(a[1])
}

/// The lattice grown from some seed: `cols x rows` or `rows x cols` corners by lattice cell.
fn grow_board(points: &[[f32; 2]], (cols, rows): (usize, usize)) -> Option<Vec<Vec<[f32; 2]>>> {
    let n = points.len();
    if n < cols * rows {
        return None;
    }
    let limit = cols.max(rows) as i32;
    for seed in 0..n.min(60) {
        let p0 = points[seed];
        let mut near: Vec<(f32, usize)> = (0..n)
            .filter(|&j| j != seed)
            .map(|j| (len(sub(points[j], p0)), j))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.truncate(8);
        for &(du, first) in near.iter().take(4) {
            let u = sub(points[first], p0);
            let Some(&(_, second)) = near.iter().find(|&&(dv, j)| {
                let v = sub(points[j], p0);
                let cos = (u[0] * v[0] + u[1] * v[1]) / (du * dv);
                j != first && dv < 2.0 * du && dv > 0.5 * du && cos.abs() < 0.5
            }) else {
                continue;
            };
            let mut grid: HashMap<Cell, usize> = HashMap::new();
            let mut used = vec![false; n];
            for (cell, i) in [((0, 0), seed), ((1, 0), first), ((0, 1), second)] {
                grid.insert(cell, i);
                used[i] = true;
            }
            grow(points, &mut grid, &mut used, limit);
            if let Some(board) = complete(points, &grid, (cols, rows)) {
                return Some(board);
            }
        }
    }
    None
}

/// Extends the lattice cell by cell while a saddle point lies near a predicted position.
fn grow(points: &[[f32; 2]], grid: &mut HashMap<Cell, usize>, used: &mut [bool], limit: i32) {
    loop {
        let mut added = false;
        let mut frontier: Vec<Cell> = Vec::new();
        for &(i, j) in grid.keys() {
            for c in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
                if !grid.contains_key(&c) && !frontier.contains(&c) {
                    frontier.push(c);
                }
            }
        }
        frontier.sort_unstable();
        for cell in frontier {
            let (lo_i, hi_i, lo_j, hi_j) = grid.keys().fold(
                (i32::MAX, i32::MIN, i32::MAX, i32::MIN),
                |(a, b, c, d), &(i, j)| (a.min(i), b.max(i), c.min(j), d.max(j)),
            );
            if hi_i.max(cell.0) - lo_i.min(cell.0) > limit
                || hi_j.max(cell.1) - lo_j.min(cell.1) > limit
            {
                continue;
            }
            let at = |c: Cell| grid.get(&c).map(|&k| points[k]);
            let (i, j) = cell;
            let mut preds: Vec<([f32; 2], f32)> = Vec::new();
            for (d1, d2) in [
                ((i - 1, j), (i - 2, j)),
                ((i + 1, j), (i + 2, j)),
                ((i, j - 1), (i, j - 2)),
                ((i, j + 1), (i, j + 2)),
            ] {
                if let (Some(a), Some(b)) = (at(d1), at(d2)) {
                    let step = sub(a, b);
                    preds.push(([a[0] + step[0], a[1] + step[1]], len(step)));
                }
            }
            if preds.is_empty() {
                for (a, b, c) in [
                    ((i - 1, j), (i, j - 1), (i - 1, j - 1)),
                    ((i + 1, j), (i, j - 1), (i + 1, j - 1)),
                    ((i - 1, j), (i, j + 1), (i - 1, j + 1)),
                    ((i + 1, j), (i, j + 1), (i + 1, j + 1)),
                ] {
                    if let (Some(a), Some(b), Some(c)) = (at(a), at(b), at(c)) {
                        let p = [a[0] + b[0] - c[0], a[1] + b[1] - c[1]];
                        preds.push((p, len(sub(a, c)).min(len(sub(b, c)))));
                    }
                }
            }
            if preds.is_empty() {
                continue;
            }
            let k = preds.len() as f32;
            let p = [
                preds.iter().map(|q| q.0[0]).sum::<f32>() / k,
                preds.iter().map(|q| q.0[1]).sum::<f32>() / k,
            ];
            let spacing = preds.iter().map(|q| q.1).fold(f32::MAX, f32::min);
            let mut best: Option<(f32, usize)> = None;
            for (q, pt) in points.iter().enumerate() {
                if used[q] {
                    continue;
                }
                let d = len(sub(*pt, p));
                if d < 0.35 * spacing && best.is_none_or(|b| d < b.0) {
                    best = Some((d, q));
                }
            }
            if let Some((_, q)) = best {
                grid.insert(cell, q);
                used[q] = true;
                added = true;
            }
        }
        if !added {
            return;
        }
    }
}

/// The board in the lattice: its only fully found `cols x rows` (or `rows x cols`) window, as
/// `rows` rows of `cols` corners. A lattice that grew past the board's rim along stray
/// junctions still holds it; two such windows are ambiguous (None).
fn complete(
    points: &[[f32; 2]],
    grid: &HashMap<Cell, usize>,
    (cols, rows): (usize, usize),
) -> Option<Vec<Vec<[f32; 2]>>> {
    if grid.len() < cols * rows {
        return None;
    }
    let (lo_i, hi_i, lo_j, hi_j) = grid.keys().fold(
        (i32::MAX, i32::MIN, i32::MAX, i32::MIN),
        |(a, b, c, d), &(i, j)| (a.min(i), b.max(i), c.min(j), d.max(j)),
    );
    let mut found: Option<Vec<Vec<[f32; 2]>>> = None;
    let shapes: &[(usize, usize, bool)] = if cols == rows {
        &[(cols, rows, true)]
    } else {
        &[(cols, rows, true), (rows, cols, false)]
    };
    for &(ni, nj, rows_along_i) in shapes {
        for i0 in lo_i..=hi_i + 1 - ni as i32 {
            for j0 in lo_j..=hi_j + 1 - nj as i32 {
                let cell = |r: usize, c: usize| {
                    if rows_along_i {
                        (i0 + c as i32, j0 + r as i32)
                    } else {
                        (i0 + r as i32, j0 + c as i32)
                    }
                };
                let board: Option<Vec<Vec<[f32; 2]>>> = (0..rows)
                    .map(|r| {
                        (0..cols)
                            .map(|c| grid.get(&cell(r, c)).map(|&k| points[k]))
                            .collect()
                    })
                    .collect();
                if let Some(board) = board {
                    if found.is_some() {
                        return None;
                    }
                    found = Some(board);
                }
            }
        }
    }
    found
}

/// OpenCV's order: rows turning clockwise in the image (y down) from one to the next, and the
/// first cell dark when the two ends of the board differ in colour.
fn order(
    mut rows: Vec<Vec<[f32; 2]>>,
    (cols, nrows): (usize, usize),
    grey: &[f32],
    (w, h): (u32, u32),
) -> Vec<[f32; 2]> {
    let (p0, p1, p2) = (rows[0][0], rows[0][cols - 1], rows[1][cols - 1]);
    let cross = (p1[0] - p0[0]) * (p2[1] - p1[1]) - (p1[1] - p0[1]) * (p2[0] - p1[0]);
    if cross < 0.0 {
        for row in &mut rows {
            row.reverse();
        }
    }
    let shade = |a: [f32; 2], b: [f32; 2], c: [f32; 2], d: [f32; 2]| {
        let x = ((a[0] + b[0] + c[0] + d[0]) / 4.0)
            .round()
            .clamp(0.0, w as f32 - 1.0) as usize;
        let y = ((a[1] + b[1] + c[1] + d[1]) / 4.0)
            .round()
            .clamp(0.0, h as f32 - 1.0) as usize;
        grey[y * w as usize + x]
    };
    let first = shade(rows[0][0], rows[0][1], rows[1][0], rows[1][1]);
    let last = shade(
        rows[nrows - 1][cols - 1],
        rows[nrows - 1][cols - 2],
        rows[nrows - 2][cols - 1],
        rows[nrows - 2][cols - 2],
    );
    let mut flat: Vec<[f32; 2]> = rows.into_iter().flatten().collect();
    if first > last {
        // The half turn keeps the rows' turning direction.
        flat.reverse();
    }
    flat
}
