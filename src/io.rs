//! Image files: PNG, JPEG and TIFF through the `image` crate, PFM (float) by hand, and
//! writes that never leave a half-written file (a temporary file renamed into place).
//!
//! PFM: header `Pf` (grey) or `PF` (RGB), then `W H`, then the scale (negative means
//! little-endian), then rows from the bottom up.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A decoded image on the host, on gpucv's 0..255 float scale.
#[derive(Clone, Debug, PartialEq)]
pub enum HostImage {
    /// One channel.
    Gray {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Row-major values.
        data: Vec<f32>,
    },
    /// RGBA (alpha 255 when the file has none).
    Rgba {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Row-major pixels.
        data: Vec<[f32; 4]>,
    },
}

impl HostImage {
    /// (width, height).
    pub fn size(&self) -> (u32, u32) {
        match self {
            HostImage::Gray { width, height, .. } | HostImage::Rgba { width, height, .. } => {
                (*width, *height)
            }
        }
    }
}

fn is_pfm(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// Reads PNG, JPEG, TIFF (by content) or PFM.
pub fn read_image(path: &Path) -> Result<HostImage> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    if bytes.starts_with(b"Pf") || bytes.starts_with(b"PF") {
        return read_pfm(&bytes).map_err(|m| Error::io(path, format!("not a valid PFM file: {m}")));
    }
    decode(&bytes).map_err(|m| Error::io(path, m))
}

/// Decodes PNG, JPEG or TIFF bytes.
pub fn decode(bytes: &[u8]) -> std::result::Result<HostImage, String> {
    let img = image::load_from_memory(bytes)
        .map_err(|e| format!("cannot decode as PNG, JPEG, TIFF or PFM: {e}"))?;
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        return Err("the image is empty (0 pixels)".into());
    }
    Ok(match img.color() {
        image::ColorType::L8 | image::ColorType::La8 => HostImage::Gray {
            width,
            height,
            data: img
                .to_luma8()
                .into_raw()
                .into_iter()
                .map(f32::from)
                .collect(),
        },
        image::ColorType::L16 | image::ColorType::La16 => HostImage::Gray {
            width,
            height,
            data: img
                .to_luma32f()
                .into_raw()
                .into_iter()
                .map(|v| v * 255.0)
                .collect(),
        },
        _ => HostImage::Rgba {
            width,
            height,
            data: img
                .to_rgba8()
                .pixels()
                .map(|p| p.0.map(f32::from))
                .collect(),
        },
    })
}

fn read_pfm(bytes: &[u8]) -> std::result::Result<HostImage, String> {
    // Three whitespace-separated header tokens after the magic, then one whitespace byte.
    let mut pos = 2;
    let mut tokens = Vec::new();
    while tokens.len() < 3 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated header".into());
        }
        tokens.push(String::from_utf8_lossy(&bytes[start..pos]).to_string());
    }
    pos += 1;
    let width: u32 = tokens[0].parse().map_err(|_| "bad width")?;
    let height: u32 = tokens[1].parse().map_err(|_| "bad height")?;
    let scale: f32 = tokens[2].parse().map_err(|_| "bad scale")?;
    if width == 0 || height == 0 {
        return Err("zero-sized image".into());
    }
    let channels = if bytes[1] == b'F' { 3 } else { 1 };
    let n = width as usize * height as usize * channels;
    let body = bytes.get(pos..pos + n * 4).ok_or("truncated pixel data")?;
    let little = scale < 0.0;
    let mut vals: Vec<f32> = body
        .chunks_exact(4)
        .map(|c| {
            let a = [c[0], c[1], c[2], c[3]];
            if little {
                f32::from_le_bytes(a)
            } else {
                f32::from_be_bytes(a)
            }
        })
        .collect();
    // Rows are stored bottom to top.
    let row = width as usize * channels;
    let mut flipped = Vec::with_capacity(n);
    for r in (0..height as usize).rev() {
        flipped.extend_from_slice(&vals[r * row..(r + 1) * row]);
    }
    vals = flipped;
    Ok(if channels == 1 {
        HostImage::Gray {
            width,
            height,
            data: vals,
        }
    } else {
        HostImage::Rgba {
            width,
            height,
            data: vals
                .chunks_exact(3)
                .map(|p| [p[0], p[1], p[2], 255.0])
                .collect(),
        }
    })
}

fn pfm_bytes(img: &HostImage) -> Vec<u8> {
    let (w, h) = img.size();
    let (magic, channels) = match img {
        HostImage::Gray { .. } => ("Pf", 1),
        HostImage::Rgba { .. } => ("PF", 3),
    };
    let mut out = format!("{magic}\n{w} {h}\n-1.0\n").into_bytes();
    for y in (0..h as usize).rev() {
        for x in 0..w as usize {
            let i = y * w as usize + x;
            match img {
                HostImage::Gray { data, .. } => out.extend_from_slice(&data[i].to_le_bytes()),
                HostImage::Rgba { data, .. } => {
                    for v in &data[i][..channels] {
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                }
            }
        }
    }
    out
}

fn to_u8(v: f32) -> u8 {
    // Round half to even and saturate, as OpenCV's saturate_cast<uchar>.
    v.round_ties_even().clamp(0.0, 255.0) as u8
}

fn encoded_bytes(path: &Path, img: &HostImage) -> Result<Vec<u8>> {
    let format = image::ImageFormat::from_path(path)
        .map_err(|_| Error::io(path, "unknown output format: use .png, .jpg, .tif or .pfm"))?;
    if !matches!(
        format,
        image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::Tiff
    ) {
        return Err(Error::io(
            path,
            "unsupported output format: use .png, .jpg, .tif or .pfm",
        ));
    }
    let dynamic = match img {
        HostImage::Gray {
            width,
            height,
            data,
        } => image::DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(*width, *height, data.iter().map(|&v| to_u8(v)).collect())
                .ok_or_else(|| Error::io(path, "internal: size mismatch"))?,
        ),
        HostImage::Rgba {
            width,
            height,
            data,
        } => {
            let opaque = data.iter().all(|p| to_u8(p[3]) == 255);
            if opaque || format == image::ImageFormat::Jpeg {
                image::DynamicImage::ImageRgb8(
                    image::RgbImage::from_raw(
                        *width,
                        *height,
                        data.iter()
                            .flat_map(|p| [to_u8(p[0]), to_u8(p[1]), to_u8(p[2])])
                            .collect(),
                    )
                    .ok_or_else(|| Error::io(path, "internal: size mismatch"))?,
                )
            } else {
                image::DynamicImage::ImageRgba8(
                    image::RgbaImage::from_raw(
                        *width,
                        *height,
                        data.iter().flat_map(|p| p.map(to_u8)).collect(),
                    )
                    .ok_or_else(|| Error::io(path, "internal: size mismatch"))?,
                )
            }
        }
    };
    let mut cursor = std::io::Cursor::new(Vec::new());
    dynamic
        .write_to(&mut cursor, format)
        .map_err(|e| Error::io(path, format!("cannot encode: {e}")))?;
    Ok(cursor.into_inner())
}

/// Writes float PFM when `path` ends in `.pfm`, otherwise 8-bit PNG, JPEG or TIFF (by
/// extension, values rounded and saturated to 0..255). The file appears complete or not at all.
pub fn write_image(path: &Path, img: &HostImage) -> Result<()> {
    let bytes = if is_pfm(path) {
        pfm_bytes(img)
    } else {
        encoded_bytes(path, img)?
    };
    write_atomic(path, &bytes)
}

/// Writes `bytes` to a temporary file beside `path`, then renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::io(path, "the output path names no file"))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, format!("cannot write: {e}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_round_trips_and_flips_rows() {
        let img = HostImage::Gray {
            width: 3,
            height: 2,
            data: vec![0.5, 1.0, -2.0, 3.25, 1e-7, 255.0],
        };
        let bytes = pfm_bytes(&img);
        // The first stored row is the image's bottom row.
        let header_len = b"Pf\n3 2\n-1.0\n".len();
        assert_eq!(
            f32::from_le_bytes(bytes[header_len..header_len + 4].try_into().unwrap()),
            3.25
        );
        assert_eq!(read_pfm(&bytes).unwrap(), img);
    }
}
