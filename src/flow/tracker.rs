//! Tracking over a sequence: corners carried from frame to frame by the sparse tracker (with
//! the forward-backward check), lost tracks dropped, new corners added where there are no
//! tracks, every track's history kept; and the track overlay drawn on a frame.

use crate::error::{Error, Result};
use crate::features::GoodFeatures;
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::recording::OpTiming;

use super::LkParams;

/// One track: its id and its positions, `(frame, x, y)`, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Unique id, in order of creation.
    pub id: u64,
    /// Positions: frame index (from 0) and pixel coordinates.
    pub points: Vec<(usize, f32, f32)>,
}

/// Parameters of a [`Tracker`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// Tracks kept at most; new corners top the count up each frame.
    pub max_tracks: usize,
    /// How new corners are found (its `max_corners` is ignored; `min_distance` also keeps
    /// new corners away from existing tracks).
    pub features: GoodFeatures,
    /// The tracker between frames (the forward-backward check is on by default, 1 px).
    pub lk: LkParams,
    /// Whether new corners are added where tracks are lost (on by default); off, only the
    /// tracks given to [`Tracker::seed`] are followed.
    pub top_up: bool,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            max_tracks: 500,
            features: GoodFeatures::default(),
            lk: LkParams {
                forward_backward: Some(1.0),
                ..LkParams::default()
            },
            top_up: true,
        }
    }
}

/// Tracks corners over a sequence of frames given one at a time to [`Tracker::step`].
pub struct Tracker {
    params: TrackerParams,
    prev: Option<GpuImage<Gray>>,
    frame: usize,
    next_id: u64,
    active: Vec<usize>,
    timings: Vec<OpTiming>,
    /// Every track so far, alive or lost.
    pub tracks: Vec<Track>,
}

impl Tracker {
    /// A tracker with no frames yet.
    pub fn new(params: TrackerParams) -> Tracker {
        Tracker {
            params,
            prev: None,
            frame: 0,
            next_id: 0,
            active: Vec::new(),
            timings: Vec::new(),
            tracks: Vec::new(),
        }
    }

    /// The tracks still alive after the last frame.
    pub fn active(&self) -> impl Iterator<Item = &Track> {
        self.active.iter().map(|&i| &self.tracks[i])
    }

    /// Starts tracks at `points`, positions in the last frame given to [`Tracker::step`] (or,
    /// before the first, in the first frame): to follow chosen points instead of, or beside,
    /// detected corners. NaN points are ignored.
    pub fn seed(&mut self, points: &[[f32; 2]]) {
        let frame = if self.prev.is_some() {
            self.frame - 1
        } else {
            0
        };
        for p in points
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            self.tracks.push(Track {
                id: self.next_id,
                points: vec![(frame, p[0], p[1])],
            });
            self.next_id += 1;
            self.active.push(self.tracks.len() - 1);
        }
    }

    /// The GPU time of each operation of the last [`Tracker::step`] (the LK solves and the
    /// corner search), empty where the device has no timestamps.
    pub fn last_timings(&self) -> &[OpTiming] {
        &self.timings
    }

    /// Adds the next frame: carries the live tracks into it, drops the lost ones, and starts
    /// new tracks at corners away from the others, up to `max_tracks`.
    pub fn step(&mut self, gpu: &Gpu, frame: GpuImage<Gray>) -> Result<()> {
        self.timings.clear();
        if let Some(prev) = &self.prev {
            let pts: Vec<[f32; 2]> = self
                .active
                .iter()
                .map(|&i| {
                    let p = self.tracks[i].points.last().expect("a track has a point");
                    [p.1, p.2]
                })
                .collect();
            let moved =
                gpu.track_points_timed(prev, &frame, &pts, &self.params.lk, &mut self.timings)?;
            let (w, h) = (frame.width() as f32, frame.height() as f32);
            let mut alive = Vec::with_capacity(self.active.len());
            for (&i, t) in self.active.iter().zip(&moved) {
                if t.found && t.x >= 0.0 && t.y >= 0.0 && t.x < w && t.y < h {
                    self.tracks[i].points.push((self.frame, t.x, t.y));
                    alive.push(i);
                }
            }
            self.active = alive;
        }
        if self.params.top_up && self.active.len() < self.params.max_tracks {
            let found = gpu.good_features_timed(
                &frame,
                &GoodFeatures {
                    max_corners: 0,
                    ..self.params.features
                },
                &mut self.timings,
            )?;
            let d2 = self.params.features.min_distance * self.params.features.min_distance;
            let mut taken: Vec<(f32, f32)> = self
                .active()
                .map(|t| {
                    let p = t.points.last().expect("a track has a point");
                    (p.1, p.2)
                })
                .collect();
            for c in found {
                if self.active.len() >= self.params.max_tracks {
                    break;
                }
                if taken
                    .iter()
                    .all(|&(x, y)| (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) >= d2)
                {
                    taken.push((c.x, c.y));
                    self.tracks.push(Track {
                        id: self.next_id,
                        points: vec![(self.frame, c.x, c.y)],
                    });
                    self.next_id += 1;
                    self.active.push(self.tracks.len() - 1);
                }
            }
        }
        self.prev = Some(frame);
        self.frame += 1;
        Ok(())
    }
}

/// Draws the tracks alive at `frame` onto an RGBA8 image (`width x height`): each track's last
/// `trail` positions as a line and its current position as a dot, in a colour of its id.
pub fn draw_tracks(
    rgba: &mut [[u8; 4]],
    width: u32,
    height: u32,
    tracks: &[Track],
    frame: usize,
    trail: usize,
) {
    let (w, h) = (width as i64, height as i64);
    let mut put = |x: i64, y: i64, c: [u8; 4]| {
        if x >= 0 && y >= 0 && x < w && y < h {
            rgba[(y * w + x) as usize] = c;
        }
    };
    for t in tracks {
        let Some(end) = t.points.iter().position(|p| p.0 == frame) else {
            continue;
        };
        let hue = (t.id.wrapping_mul(2654435761) % 360) as f32;
        let colour = hsv(hue);
        let start = end.saturating_sub(trail);
        for pair in t.points[start..=end].windows(2) {
            let (x0, y0) = (pair[0].1.round() as i64, pair[0].2.round() as i64);
            let (x1, y1) = (pair[1].1.round() as i64, pair[1].2.round() as i64);
            let n = (x1 - x0).abs().max((y1 - y0).abs()).max(1);
            for k in 0..=n {
                put(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, colour);
            }
        }
        let (x, y) = (
            t.points[end].1.round() as i64,
            t.points[end].2.round() as i64,
        );
        for dy in -1..=1 {
            for dx in -1..=1 {
                put(x + dx, y + dy, colour);
            }
        }
    }
}

/// A saturated colour of hue `h` degrees.
fn hsv(h: f32) -> [u8; 4] {
    let x = 1.0 - ((h / 60.0) % 2.0 - 1.0).abs();
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8, 255]
}

/// Points from CSV text: x and y first on each line (more columns ignored); a first line that
/// does not parse is taken as a header. Every point must be finite, and there must be one.
pub fn parse_points(text: &str) -> Result<Vec<[f32; 2]>> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut cols = line.split(',').map(|c| c.trim().parse::<f32>());
        match (cols.next(), cols.next()) {
            (Some(Ok(x)), Some(Ok(y))) if x.is_finite() && y.is_finite() => out.push([x, y]),
            _ if k == 0 => {}
            _ => {
                return Err(Error::param(
                    "points",
                    format!("line {}: expected x,y, got {line:?}", k + 1),
                ))
            }
        }
    }
    if out.is_empty() {
        return Err(Error::param("points", "no points in the file"));
    }
    Ok(out)
}
