//! Middlebury flow files (`.flo`) and the Middlebury colour coding of flow fields (Baker et
//! al., "A Database and Evaluation Methodology for Optical Flow", 2011).
//!
//! `.flo`: the f32 202021.25 (the bytes "PIEH"), i32 width, i32 height, then width x height
//! (u, v) f32 pairs, row-major, little-endian; u to the right, v down.

use std::path::Path;

use crate::error::{Error, Result};

const MAGIC: f32 = 202021.25;

/// Reads a `.flo` file: (width, height, (u, v) per pixel).
pub fn read_flo(path: &Path) -> Result<(u32, u32, Vec<[f32; 2]>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    parse_flo(&bytes).map_err(|m| Error::io(path, format!("not a Middlebury .flo file: {m}")))
}

/// Decodes the bytes of a `.flo` file, or says what is wrong with them.
pub fn parse_flo(bytes: &[u8]) -> std::result::Result<(u32, u32, Vec<[f32; 2]>), String> {
    if bytes.len() < 12 {
        return Err("shorter than its 12-byte header".into());
    }
    let word = |i: usize| <[u8; 4]>::try_from(&bytes[4 * i..4 * i + 4]).unwrap();
    if f32::from_le_bytes(word(0)) != MAGIC {
        return Err("the magic number is not 202021.25 (\"PIEH\")".into());
    }
    let (w, h) = (i32::from_le_bytes(word(1)), i32::from_le_bytes(word(2)));
    if w <= 0 || h <= 0 || w > 1 << 16 || h > 1 << 16 {
        return Err(format!("implausible size {w}x{h}"));
    }
    let n = w as usize * h as usize;
    if bytes.len() != 12 + 8 * n {
        return Err(format!(
            "a {w}x{h} field needs {} bytes, the file has {}",
            12 + 8 * n,
            bytes.len()
        ));
    }
    let flow = (0..n)
        .map(|i| {
            [
                f32::from_le_bytes(word(3 + 2 * i)),
                f32::from_le_bytes(word(4 + 2 * i)),
            ]
        })
        .collect();
    Ok((w as u32, h as u32, flow))
}

/// Writes a `.flo` file (atomically: a temporary file renamed).
pub fn write_flo(path: &Path, width: u32, height: u32, flow: &[[f32; 2]]) -> Result<()> {
    if flow.len() as u64 != u64::from(width) * u64::from(height) || flow.is_empty() {
        return Err(Error::param(
            "flow",
            format!(
                "a {width}x{height} field needs {} vectors, got {}",
                u64::from(width) * u64::from(height),
                flow.len()
            ),
        ));
    }
    let mut bytes = Vec::with_capacity(12 + 8 * flow.len());
    bytes.extend_from_slice(&MAGIC.to_le_bytes());
    bytes.extend_from_slice(&(width as i32).to_le_bytes());
    bytes.extend_from_slice(&(height as i32).to_le_bytes());
    for [u, v] in flow {
        bytes.extend_from_slice(&u.to_le_bytes());
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    crate::io::write_atomic(path, &bytes)
}

/// The Middlebury colour wheel: 55 hues in six ramps (red-yellow 15, yellow-green 6,
/// green-cyan 4, cyan-blue 11, blue-magenta 13, magenta-red 6).
fn wheel() -> Vec<[f32; 3]> {
    let ramps: [(usize, [f32; 3], [f32; 3]); 6] = [
        (15, [255.0, 0.0, 0.0], [0.0, 255.0, 0.0]),
        (6, [255.0, 255.0, 0.0], [-255.0, 0.0, 0.0]),
        (4, [0.0, 255.0, 0.0], [0.0, 0.0, 255.0]),
        (11, [0.0, 255.0, 255.0], [0.0, -255.0, 0.0]),
        (13, [0.0, 0.0, 255.0], [255.0, 0.0, 0.0]),
        (6, [255.0, 0.0, 255.0], [0.0, 0.0, -255.0]),
    ];
    let mut out = Vec::new();
    for (n, start, step) in ramps {
        for i in 0..n {
            let t = i as f32 / n as f32;
            out.push([
                start[0] + step[0] * t,
                start[1] + step[1] * t,
                start[2] + step[2] * t,
            ]);
        }
    }
    out
}

/// The colour scale [`flow_to_color`] takes when given none: the 99th percentile of the
/// finite vectors' lengths (1 when there are none), so that a few outliers do not wash the
/// picture out.
pub fn color_radius(flow: &[[f32; 2]]) -> f32 {
    let mut r: Vec<f32> = flow
        .iter()
        .filter(|f| f[0].is_finite() && f[1].is_finite())
        .map(|f| f[0].hypot(f[1]))
        .collect();
    if r.is_empty() {
        return 1.0;
    }
    let k = (r.len() - 1) * 99 / 100;
    *r.select_nth_unstable_by(k, f32::total_cmp).1
}

/// Colours a flow field with the Middlebury coding: hue by direction, saturation by length
/// relative to `max_radius` (default: the 99th percentile of the finite vectors' lengths, so
/// that a few outliers do not wash the picture out); longer vectors are dimmed, non-finite
/// ones black. RGBA8, alpha 255.
pub fn flow_to_color(flow: &[[f32; 2]], max_radius: Option<f32>) -> Vec<[u8; 4]> {
    let finite = |f: &[f32; 2]| f[0].is_finite() && f[1].is_finite();
    let max = max_radius.unwrap_or_else(|| color_radius(flow));
    let max = if max > 0.0 { max } else { 1.0 };
    let colours = wheel();
    let n = colours.len();
    flow.iter()
        .map(|f| {
            if !finite(f) {
                return [0, 0, 0, 255];
            }
            let (u, v) = (f[0] / max, f[1] / max);
            let rad = u.hypot(v);
            let a = (-v).atan2(-u) / std::f32::consts::PI;
            let fk = (a + 1.0) / 2.0 * (n - 1) as f32;
            let k0 = fk.floor() as usize % n;
            let k1 = (k0 + 1) % n;
            let t = fk - fk.floor();
            let mut px = [0u8; 4];
            for c in 0..3 {
                let col = ((1.0 - t) * colours[k0][c] + t * colours[k1][c]) / 255.0;
                let col = if rad <= 1.0 {
                    1.0 - rad * (1.0 - col)
                } else {
                    col * 0.75
                };
                px[c] = (255.0 * col).round().clamp(0.0, 255.0) as u8;
            }
            px[3] = 255;
            px
        })
        .collect()
}
