//! CPU references of the kernels, named as they are, written plainly for clarity rather than
//! speed. Images are interleaved `f32` slices with `channels` values per pixel; each channel
//! is filtered on its own. The tests compare every GPU kernel with its twin here.

use crate::border::Border;
use crate::filter::Kernel2d;

/// A CPU image: `width * height * channels` interleaved values.
#[derive(Clone, Debug, PartialEq)]
pub struct CpuImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Values per pixel (1 or 4).
    pub channels: usize,
    /// The values.
    pub data: Vec<f32>,
}

impl CpuImage {
    /// An image from its values.
    pub fn new(width: usize, height: usize, channels: usize, data: Vec<f32>) -> CpuImage {
        assert_eq!(data.len(), width * height * channels, "CpuImage size");
        CpuImage {
            width,
            height,
            channels,
            data,
        }
    }

    /// Value of channel `c` at `(x, y)` with the border applied.
    pub fn at(&self, x: i64, y: i64, c: usize, border: Border) -> f32 {
        match (
            border.index(x, self.width as i64),
            border.index(y, self.height as i64),
        ) {
            (Some(xi), Some(yi)) => {
                self.data[(yi as usize * self.width + xi as usize) * self.channels + c]
            }
            _ => match border {
                Border::Constant(v) => v,
                _ => unreachable!("only the constant border leaves the image"),
            },
        }
    }

    fn map(&self, mut f: impl FnMut(usize, usize, usize) -> f32) -> CpuImage {
        let mut data = Vec::with_capacity(self.data.len());
        for y in 0..self.height {
            for x in 0..self.width {
                for c in 0..self.channels {
                    data.push(f(x, y, c));
                }
            }
        }
        CpuImage { data, ..*self }
    }
}

/// Twin of `filter/filter2d`: correlation with the anchor at the centre.
pub fn filter2d(src: &CpuImage, k: &Kernel2d, border: Border) -> CpuImage {
    let (rx, ry) = ((k.width() / 2) as i64, (k.height() / 2) as i64);
    src.map(|x, y, c| {
        let mut acc = 0.0f64;
        for j in -ry..=ry {
            for i in -rx..=rx {
                let w = k.weights()[((j + ry) * k.width() as i64 + i + rx) as usize];
                acc += f64::from(w) * f64::from(src.at(x as i64 + i, y as i64 + j, c, border));
            }
        }
        acc as f32
    })
}

/// Twin of `filter/separable`: rows with `kx`, then columns with `ky` (OpenCV's order).
pub fn sep_filter2d(src: &CpuImage, kx: &[f32], ky: &[f32], border: Border) -> CpuImage {
    let (rx, ry) = ((kx.len() / 2) as i64, (ky.len() / 2) as i64);
    let row = |x: i64, y: i64, c: usize| -> f64 {
        (-rx..=rx)
            .map(|i| f64::from(kx[(i + rx) as usize]) * f64::from(src.at(x + i, y, c, border)))
            .sum()
    };
    src.map(|x, y, c| {
        let mut acc = 0.0f64;
        for j in -ry..=ry {
            let yy = y as i64 + j;
            // Rows outside the image are the filtered border rows, as after OpenCV's padding.
            let v = match border.index(yy, src.height as i64) {
                Some(yi) => row(x as i64, yi, c),
                None => match border {
                    Border::Constant(v) => {
                        f64::from(v) * kx.iter().map(|&w| f64::from(w)).sum::<f64>()
                    }
                    _ => unreachable!(),
                },
            };
            acc += f64::from(ky[(j + ry) as usize]) * v;
        }
        acc as f32
    })
}

/// Twin of `filter/median`: median of the `ksize` x `ksize` window, replicated border.
pub fn median_blur(src: &CpuImage, ksize: usize) -> CpuImage {
    let r = (ksize / 2) as i64;
    src.map(|x, y, c| {
        let mut v: Vec<f32> = Vec::with_capacity(ksize * ksize);
        for j in -r..=r {
            for i in -r..=r {
                v.push(src.at(x as i64 + i, y as i64 + j, c, Border::Replicate));
            }
        }
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    })
}

/// Twin of `filter/bilateral`: OpenCV's bilateral filter over the disc of `radius`.
pub fn bilateral_filter(
    src: &CpuImage,
    radius: usize,
    sigma_color: f32,
    sigma_space: f32,
    border: Border,
) -> CpuImage {
    let r = radius as i64;
    let sc = -0.5 / f64::from(sigma_color).powi(2);
    let ss = -0.5 / f64::from(sigma_space).powi(2);
    let colour_channels = src.channels.min(3);
    let mut out = src.clone();
    for y in 0..src.height as i64 {
        for x in 0..src.width as i64 {
            let mut sum = vec![0.0f64; src.channels];
            let mut wsum = 0.0f64;
            for j in -r..=r {
                for i in -r..=r {
                    let d2 = (i * i + j * j) as f64;
                    if d2 > (r * r) as f64 {
                        continue;
                    }
                    let dist: f64 = (0..colour_channels)
                        .map(|c| {
                            f64::from(
                                (src.at(x + i, y + j, c, border) - src.at(x, y, c, border)).abs(),
                            )
                        })
                        .sum();
                    let w = (d2 * ss + dist * dist * sc).exp();
                    for (c, s) in sum.iter_mut().enumerate() {
                        *s += w * f64::from(src.at(x + i, y + j, c, border));
                    }
                    wsum += w;
                }
            }
            for (c, s) in sum.iter().enumerate() {
                out.data[(y as usize * src.width + x as usize) * src.channels + c] =
                    (s / wsum) as f32;
            }
        }
    }
    out
}

/// Twin of `color/rgba_to_gray`.
pub fn to_gray(src: &CpuImage, weights: [f32; 3]) -> CpuImage {
    assert_eq!(src.channels, 4, "to_gray takes RGBA");
    let data = src
        .data
        .chunks(4)
        .map(|p| weights[0] * p[0] + weights[1] * p[1] + weights[2] * p[2])
        .collect();
    CpuImage::new(src.width, src.height, 1, data)
}

/// `cv2.Canny(img, low, high, 3, l2)` on a grey image of 8-bit levels (rounded and saturated
/// first): Sobel 3x3 with a replicated border, NMS, double threshold and a flood fill from
/// the strong pixels (8-connected). 255 on edges.
pub fn canny(img: &[f32], w: usize, h: usize, low: f64, high: f64, l2: bool) -> Vec<f32> {
    let px = |x: i64, y: i64| -> i32 {
        let x = x.clamp(0, w as i64 - 1) as usize;
        let y = y.clamp(0, h as i64 - 1) as usize;
        img[y * w + x].clamp(0.0, 255.0).round_ties_even() as i32
    };
    let (mut dx, mut dy, mut mag) = (vec![0i32; w * h], vec![0i32; w * h], vec![0i64; w * h]);
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let gx = (px(x + 1, y - 1) + 2 * px(x + 1, y) + px(x + 1, y + 1))
                - (px(x - 1, y - 1) + 2 * px(x - 1, y) + px(x - 1, y + 1));
            let gy = (px(x - 1, y + 1) + 2 * px(x, y + 1) + px(x + 1, y + 1))
                - (px(x - 1, y - 1) + 2 * px(x, y - 1) + px(x + 1, y - 1));
            let i = y as usize * w + x as usize;
            dx[i] = gx;
            dy[i] = gy;
            mag[i] = if l2 {
                i64::from(gx * gx + gy * gy)
            } else {
                i64::from(gx.abs() + gy.abs())
            };
        }
    }
    let t = |v: f64| -> i64 {
        let v = if l2 { v.min(32767.0) } else { v };
        (if l2 && v > 0.0 { v * v } else { v }).floor() as i64
    };
    let (low, high) = (t(low), t(high));
    let m = |x: i64, y: i64| -> i64 {
        if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
            0
        } else {
            mag[y as usize * w + x as usize]
        }
    };
    // 0 no, 1 candidate, 2 edge.
    let mut state = vec![0u8; w * h];
    let mut stack = Vec::new();
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let i = y as usize * w + x as usize;
            let v = mag[i];
            if v <= low {
                continue;
            }
            // Direction by the angle of (dx, dy): within 22.5 degrees of horizontal, of
            // vertical, or diagonal (the sign of dx * dy picks which).
            let (ax, ay) = (f64::from(dx[i].abs()), f64::from(dy[i].abs()));
            let t22 = (22.5f64).to_radians().tan();
            let t67 = (67.5f64).to_radians().tan();
            let is_max = if ay < ax * t22 {
                v > m(x - 1, y) && v >= m(x + 1, y)
            } else if ay > ax * t67 {
                v > m(x, y - 1) && v >= m(x, y + 1)
            } else {
                let s = if (dx[i] < 0) != (dy[i] < 0) { -1 } else { 1 };
                v > m(x - s, y - 1) && v > m(x + s, y + 1)
            };
            if is_max {
                state[i] = 1;
                if v > high {
                    state[i] = 2;
                    stack.push((x, y));
                }
            }
        }
    }
    while let Some((x, y)) = stack.pop() {
        for (ox, oy) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (nx, ny) = (x + ox, y + oy);
            if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
                let j = ny as usize * w + nx as usize;
                if state[j] == 1 {
                    state[j] = 2;
                    stack.push((nx, ny));
                }
            }
        }
    }
    state
        .iter()
        .map(|&s| if s == 2 { 255.0 } else { 0.0 })
        .collect()
}

/// Twin of `stereo/census` + `stereo/aggregate` (and `aggregate_lanes`) + the integer choice
/// of `stereo/select`, over the whole image (one band): the left view's disparity of least
/// aggregated cost, the smallest such on ties, `+inf` where no right pixel exists. No
/// uniqueness test, subpixel step, median or left-right check: compare with
/// `StereoParams { subpixel: None, uniqueness: 1.0, lr_check: None, median: false, .. }`.
pub fn sgm_disparity(
    left: &[f32],
    right: &[f32],
    width: usize,
    height: usize,
    params: &crate::stereo::StereoParams,
) -> Vec<f32> {
    let p = params;
    let (w, h) = (width as i64, height as i64);
    let census = |img: &[f32]| -> Vec<u64> {
        let at = |x: i64, y: i64| img[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
        let (rx, ry) = (
            i64::from(p.census.width / 2),
            i64::from(p.census.height / 2),
        );
        let t = p.census.threshold as f32;
        let mut out = vec![0u64; width * height];
        for y in 0..h {
            for x in 0..w {
                let mut bits = 0u64;
                let mut n = 0;
                'window: for dy in -ry..=ry {
                    for dx in -rx..=rx {
                        if dx == 0 && dy == 0 {
                            if p.census.symmetric {
                                break 'window;
                            }
                            continue;
                        }
                        let c = if p.census.symmetric {
                            at(x - dx, y - dy)
                        } else {
                            at(x, y)
                        };
                        let a = at(x + dx, y + dy);
                        // Even bits: darker by more than t; odd bits: brighter by at least t.
                        let bit = if n % 2 == 0 { a < c - t } else { a >= c + t };
                        if bit {
                            bits |= 1 << n;
                        }
                        n += 1;
                    }
                }
                out[(y * w + x) as usize] = bits;
            }
        }
        out
    };
    let (cl, cr) = (census(left), census(right));
    let nd = p.num_disparities as usize;
    let nd2 = nd.next_multiple_of(2);
    let invalid = p.census.bits();
    let cost = |x: i64, y: i64, d: usize| -> u32 {
        let xr = x - i64::from(p.min_disparity) - d as i64;
        if d >= nd || xr < 0 || xr >= w {
            return invalid;
        }
        (cl[(y * w + x) as usize] ^ cr[(y * w + xr) as usize]).count_ones()
    };
    let mut sums = vec![0u32; width * height * nd2];
    for &(dx, dy) in &crate::stereo::DIRECTIONS[..p.paths as usize] {
        let (dx, dy) = (i64::from(dx), i64::from(dy));
        // Every line starts on the edge the direction enters through.
        let mut starts = Vec::new();
        if dy == 0 {
            starts.extend((0..h).map(|y| (if dx > 0 { 0 } else { w - 1 }, y)));
        } else {
            let y_edge = if dy > 0 { 0 } else { h - 1 };
            starts.extend((0..w).map(|x| (x, y_edge)));
            if dx != 0 {
                let x_edge = if dx > 0 { 0 } else { w - 1 };
                starts.extend((1..h).map(|j| (x_edge, if dy > 0 { j } else { h - 1 - j })));
            }
        }
        for (mut x, mut y) in starts {
            let mut prev: Vec<u32> = Vec::new();
            let mut prev_min = 0u32;
            let mut last_v = 0.0f32;
            while x >= 0 && x < w && y >= 0 && y < h {
                let v = left[(y * w + x) as usize];
                let mut p2 = p.p2;
                if p.p2_gradient && !prev.is_empty() {
                    p2 = p.p1.max(p.p2 / ((v - last_v).abs() as u32).max(1));
                }
                let mut cur = vec![0u32; nd2];
                for (d, c) in cur.iter_mut().enumerate() {
                    *c = cost(x, y, d);
                    if !prev.is_empty() {
                        let before = if d > 0 { prev[d - 1] } else { u32::MAX / 4 };
                        let after = prev.get(d + 1).copied().unwrap_or(u32::MAX / 4);
                        let best = prev[d].min(before.min(after) + p.p1).min(prev_min + p2);
                        *c += best - prev_min;
                    }
                }
                let base = (y * w + x) as usize * nd2;
                for (s, c) in sums[base..base + nd2].iter_mut().zip(&cur) {
                    *s += c;
                }
                prev_min = cur.iter().copied().min().unwrap_or(0);
                prev = cur;
                last_v = v;
                x += dx;
                y += dy;
            }
        }
    }
    let mut out = vec![f32::INFINITY; width * height];
    for y in 0..height {
        for x in 0..width {
            let hi = x as i64 - i64::from(p.min_disparity);
            let lo = hi - w + 1;
            let (d_lo, d_hi) = (lo.max(0), hi.min(nd as i64 - 1));
            if d_hi < d_lo {
                continue;
            }
            let s = &sums[(y * width + x) * nd2..];
            let best = (d_lo..=d_hi).min_by_key(|&d| s[d as usize]).unwrap_or(d_lo);
            out[y * width + x] = (i64::from(p.min_disparity) + best) as f32;
        }
    }
    out
}
