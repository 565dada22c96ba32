//! Image files: PNG, JPEG, TIFF, PNM (PGM/PPM/PBM/PAM), BMP and WebP through the `image`
//! crate, PFM (float) by hand, and writes that never leave a half-written file (a temporary
//! file renamed into place).
//!
//! Every input is read to gpucv's 0..255 float scale at its own precision: 8-bit files give
//! integers, 16-bit PNG, TIFF and PNM give `v * 255 / 65535` (no rounding to 8 bits), PFM and
//! float TIFF keep their values. [`Depth`] says which a file held, so that colour to grey can
//! follow OpenCV on 8-bit input bit for bit ([`HostImage::to_gray`]). Outputs are 8-bit
//! (PNG, JPEG, TIFF, PNM, BMP, WebP lossless) or float PFM.
//!
//! PFM: header `Pf` (grey) or `PF` (RGB), then `W H`, then the scale (negative means
//! little-endian), then rows from the bottom up.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::color::Luma;
use crate::error::{Error, Result};

/// The sample precision of a decoded file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Depth {
    /// 8 bits a sample (and 1-bit PBM): the values are integers 0..=255.
    U8,
    /// 16 bits a sample, scaled to 0..255 without rounding.
    U16,
    /// Float samples (PFM, 32-bit TIFF), as stored.
    F32,
}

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

    /// The grey image of this one, as `cv2.cvtColor(..., COLOR_RGB2GRAY)` gives on the file's
    /// own samples: fixed-point and rounded to integers for 8-bit colour ([`Luma::gray8`]), in f32
    /// otherwise. A grey image is returned as it is.
    pub fn to_gray(&self, depth: Depth, luma: Luma) -> HostImage {
        match self {
            HostImage::Gray { .. } => self.clone(),
            HostImage::Rgba {
                width,
                height,
                data,
            } => HostImage::Gray {
                width: *width,
                height: *height,
                data: data
                    .iter()
                    .map(|p| match depth {
                        Depth::U8 => f32::from(luma.gray8(p[0] as u8, p[1] as u8, p[2] as u8)),
                        _ => luma.gray_f32(p[0], p[1], p[2]),
                    })
                    .collect(),
            },
        }
    }

    /// The grey plane's values, or the colour's grey by [`HostImage::to_gray`].
    pub fn gray_values(&self, depth: Depth, luma: Luma) -> Vec<f32> {
        match self.to_gray(depth, luma) {
            HostImage::Gray { data, .. } => data,
            HostImage::Rgba { .. } => unreachable!("to_gray returns grey"),
        }
    }
}

fn is_pfm(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// Reads PNG, JPEG, TIFF, PNM, BMP, WebP (by content) or PFM.
pub fn read_image(path: &Path) -> Result<HostImage> {
    read_image_with_depth(path).map(|(img, _)| img)
}

/// Reads an image and says how precise its samples were.
pub fn read_image_with_depth(path: &Path) -> Result<(HostImage, Depth)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    decode_with_depth(&bytes).map_err(|m| Error::io(path, m))
}

/// Reads an image as grey: a colour file is converted as `cv2.cvtColor(COLOR_RGB2GRAY)` on
/// its own samples (see [`HostImage::to_gray`]).
pub fn read_gray(path: &Path, luma: Luma) -> Result<HostImage> {
    let (img, depth) = read_image_with_depth(path)?;
    Ok(img.to_gray(depth, luma))
}

/// Decodes PNG, JPEG, TIFF, PNM, BMP, WebP or PFM bytes.
pub fn decode(bytes: &[u8]) -> std::result::Result<HostImage, String> {
    decode_with_depth(bytes).map(|(img, _)| img)
}

/// The most pixels gpucv decodes (64 Mpx, e.g. 8192 x 8192: 1 GiB as four f32 channels). The
/// header's size is checked before decoding and the decoder's allocations are capped at 1 GiB,
/// so that a file claiming more is refused before memory is taken.
pub const MAX_PIXELS: u64 = 1 << 26;

/// Decodes bytes of any supported format, with the depth of their samples.
pub fn decode_with_depth(bytes: &[u8]) -> std::result::Result<(HostImage, Depth), String> {
    if bytes.starts_with(b"Pf") || bytes.starts_with(b"PF") {
        return read_pfm(bytes)
            .map(|img| (img, Depth::F32))
            .map_err(|m| format!("not a valid PFM file: {m}"));
    }
    let what = "cannot decode as PNG, JPEG, TIFF, PNM, BMP, WebP or PFM";
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| format!("{what}: {e}"))?;
    if reader.format().is_none() {
        return Err(format!("{what}: the format is not recognised"));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(1 << 16);
    limits.max_image_height = Some(1 << 16);
    limits.max_alloc = Some(1 << 30);
    let mut reader = reader;
    reader.limits(limits);
    // The header's size is checked before any pixel is decoded (or memory taken for them).
    let decoder = reader.into_decoder().map_err(|e| format!("{what}: {e}"))?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    if width == 0 || height == 0 {
        return Err("the image is empty (0 pixels)".into());
    }
    if u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(format!(
            "the image is {width}x{height}, more than gpucv takes ({MAX_PIXELS} pixels)"
        ));
    }
    let img = image::DynamicImage::from_decoder(decoder).map_err(|e| format!("{what}: {e}"))?;
    let depth = match img.color() {
        image::ColorType::L8
        | image::ColorType::La8
        | image::ColorType::Rgb8
        | image::ColorType::Rgba8 => Depth::U8,
        image::ColorType::Rgb32F | image::ColorType::Rgba32F => Depth::F32,
        _ => Depth::U16,
    };
    let host = match img.color() {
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
        _ if depth == Depth::U8 => HostImage::Rgba {
            width,
            height,
            data: img
                .to_rgba8()
                .pixels()
                .map(|p| p.0.map(f32::from))
                .collect(),
        },
        // 16-bit and float colour keep their precision.
        _ => HostImage::Rgba {
            width,
            height,
            data: img
                .to_rgba32f()
                .pixels()
                .map(|p| p.0.map(|v| v * 255.0))
                .collect(),
        },
    };
    Ok((host, depth))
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
    if u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(format!(
            "the image is {width}x{height}, more than gpucv takes ({MAX_PIXELS} pixels)"
        ));
    }
    let channels = if bytes[1] == b'F' { 3 } else { 1 };
    let n = width as usize * height as usize * channels;
    let body = bytes
        .get(pos..)
        .and_then(|rest| rest.get(..n * 4))
        .ok_or("truncated pixel data")?;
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

fn to_u16(v: f32) -> u16 {
    // 0..255 back to 0..65535, rounded half to even and saturated.
    (v * (65535.0 / 255.0))
        .round_ties_even()
        .clamp(0.0, 65535.0) as u16
}

/// The output formats gpucv writes besides PFM, by extension.
const OUTPUTS: &str = ".png, .jpg, .tif, .pgm, .ppm, .pnm, .pam, .bmp, .webp or .pfm";

/// Checks that gpucv can write `path`'s format, before any work is done.
pub fn check_output_format(path: &Path) -> Result<()> {
    if is_pfm(path) {
        return Ok(());
    }
    output_format(path).map(drop)
}

fn output_format(path: &Path) -> Result<image::ImageFormat> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "pbm" {
        return Err(Error::io(
            path,
            format!("gpucv reads 1-bit PBM but does not write it: use {OUTPUTS}"),
        ));
    }
    let format = image::ImageFormat::from_path(path)
        .map_err(|_| Error::io(path, format!("unknown output format: use {OUTPUTS}")))?;
    if !matches!(
        format,
        image::ImageFormat::Png
            | image::ImageFormat::Jpeg
            | image::ImageFormat::Tiff
            | image::ImageFormat::Pnm
            | image::ImageFormat::Bmp
            | image::ImageFormat::WebP
    ) {
        return Err(Error::io(
            path,
            format!("unsupported output format: use {OUTPUTS}"),
        ));
    }
    Ok(format)
}

fn encoded_bytes(path: &Path, img: &HostImage, depth: Depth) -> Result<Vec<u8>> {
    use image::codecs::pnm::{PnmEncoder, PnmSubtype, SampleEncoding};
    let format = output_format(path)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    // A .pgm holds grey (colour is converted as cv2.cvtColor); a .ppm holds RGB.
    let converted;
    let img = match img {
        HostImage::Rgba { .. } if ext == "pgm" => {
            converted = img.to_gray(Depth::F32, Luma::Rec601);
            &converted
        }
        HostImage::Gray {
            width,
            height,
            data,
        } if ext == "ppm" => {
            converted = HostImage::Rgba {
                width: *width,
                height: *height,
                data: data.iter().map(|&v| [v, v, v, 255.0]).collect(),
            };
            &converted
        }
        _ => img,
    };
    // 16 bits where the format holds them and the caller asks; 8 bits otherwise.
    let wide = depth != Depth::U8
        && matches!(
            format,
            image::ImageFormat::Png | image::ImageFormat::Tiff | image::ImageFormat::Pnm
        );
    let internal = || Error::io(path, "internal: size mismatch");
    let dynamic = match img {
        HostImage::Gray {
            width,
            height,
            data,
        } if wide => image::DynamicImage::ImageLuma16(
            image::ImageBuffer::from_raw(
                *width,
                *height,
                data.iter().map(|&v| to_u16(v)).collect(),
            )
            .ok_or_else(internal)?,
        ),
        HostImage::Gray {
            width,
            height,
            data,
        } => image::DynamicImage::ImageLuma8(
            image::GrayImage::from_raw(*width, *height, data.iter().map(|&v| to_u8(v)).collect())
                .ok_or_else(internal)?,
        ),
        HostImage::Rgba {
            width,
            height,
            data,
        } => {
            let opaque = data.iter().all(|p| to_u8(p[3]) == 255);
            let rgb = opaque || matches!(format, image::ImageFormat::Jpeg) || ext == "ppm";
            match (rgb, wide) {
                (true, false) => image::DynamicImage::ImageRgb8(
                    image::RgbImage::from_raw(
                        *width,
                        *height,
                        data.iter()
                            .flat_map(|p| [to_u8(p[0]), to_u8(p[1]), to_u8(p[2])])
                            .collect(),
                    )
                    .ok_or_else(internal)?,
                ),
                (false, false) => image::DynamicImage::ImageRgba8(
                    image::RgbaImage::from_raw(
                        *width,
                        *height,
                        data.iter().flat_map(|p| p.map(to_u8)).collect(),
                    )
                    .ok_or_else(internal)?,
                ),
                (true, true) => image::DynamicImage::ImageRgb16(
                    image::ImageBuffer::from_raw(
                        *width,
                        *height,
                        data.iter()
                            .flat_map(|p| [to_u16(p[0]), to_u16(p[1]), to_u16(p[2])])
                            .collect(),
                    )
                    .ok_or_else(internal)?,
                ),
                (false, true) => image::DynamicImage::ImageRgba16(
                    image::ImageBuffer::from_raw(
                        *width,
                        *height,
                        data.iter().flat_map(|p| p.map(to_u16)).collect(),
                    )
                    .ok_or_else(internal)?,
                ),
            }
        }
    };
    if wide && format == image::ImageFormat::Pnm {
        return Ok(pnm16_bytes(&dynamic, ext == "pam"));
    }
    let mut cursor = std::io::Cursor::new(Vec::new());
    let encoded = match (format, ext.as_str()) {
        // Binary P5 / P6 where the extension names them; P7 (PAM) for colour with alpha.
        (image::ImageFormat::Pnm, "pgm") => dynamic.write_with_encoder(
            PnmEncoder::new(&mut cursor).with_subtype(PnmSubtype::Graymap(SampleEncoding::Binary)),
        ),
        (image::ImageFormat::Pnm, "ppm") => dynamic.write_with_encoder(
            PnmEncoder::new(&mut cursor).with_subtype(PnmSubtype::Pixmap(SampleEncoding::Binary)),
        ),
        (image::ImageFormat::Pnm, "pam") => dynamic.write_with_encoder(
            PnmEncoder::new(&mut cursor).with_subtype(PnmSubtype::ArbitraryMap),
        ),
        _ => dynamic.write_to(&mut cursor, format),
    };
    encoded.map_err(|e| Error::io(path, format!("cannot encode: {e}")))?;
    Ok(cursor.into_inner())
}

/// 16-bit binary PNM (the `image` crate writes 8-bit only): P5 for grey, P6 for RGB, P7 for
/// `.pam` (with alpha where the image has it), samples big-endian with maxval 65535.
fn pnm16_bytes(img: &image::DynamicImage, pam: bool) -> Vec<u8> {
    let (w, h) = (img.width(), img.height());
    let (samples, channels): (Vec<u16>, u32) = match img {
        image::DynamicImage::ImageLuma16(b) => (b.as_raw().clone(), 1),
        image::DynamicImage::ImageRgba16(b) if pam => (b.as_raw().clone(), 4),
        other => (other.to_rgb16().into_raw(), 3),
    };
    let mut out = if pam {
        let tupl = match channels {
            1 => "GRAYSCALE",
            3 => "RGB",
            _ => "RGB_ALPHA",
        };
        format!(
            "P7\nWIDTH {w}\nHEIGHT {h}\nDEPTH {channels}\nMAXVAL 65535\nTUPLTYPE {tupl}\nENDHDR\n"
        )
    } else {
        format!("P{}\n{w} {h}\n65535\n", if channels == 1 { 5 } else { 6 })
    }
    .into_bytes();
    for v in samples {
        out.extend_from_slice(&v.to_be_bytes());
    }
    out
}

/// Writes float PFM when `path` ends in `.pfm`, otherwise 8-bit PNG, JPEG, TIFF, PNM, BMP or
/// (lossless) WebP by extension, values rounded half to even and saturated to 0..255. The file
/// appears complete or not at all.
pub fn write_image(path: &Path, img: &HostImage) -> Result<()> {
    write_image_as(path, img, Depth::U8)
}

/// As [`write_image`], at the given sample depth where the format holds it: `Depth::U16`
/// writes 16-bit PNG, TIFF and PNM (`v * 65535 / 255`, rounded and saturated), as `cv2.imwrite`
/// does for a uint16 array; JPEG, BMP and WebP stay 8-bit. PFM is always float.
pub fn write_image_as(path: &Path, img: &HostImage, depth: Depth) -> Result<()> {
    let bytes = if is_pfm(path) {
        pfm_bytes(img)
    } else {
        encoded_bytes(path, img, depth)?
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

#[cfg(test)]
mod overflow_tests {
    #[test]
    fn pfm_headers_claiming_huge_sizes_are_errors() {
        for header in [
            "PF\n4294967295 4294967295\n-1\n",
            "Pf\n4294967295 4294967295\n1\n",
        ] {
            assert!(super::read_pfm(header.as_bytes()).is_err(), "{header:?}");
        }
    }
}
