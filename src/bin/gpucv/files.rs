//! The command line's reading and writing: images as float planes (`Planes`), the checks that
//! refuse an output before any work (the input itself, a missing folder, a format gpucv cannot
//! write), and kernels from files or inline weights.

use std::path::{Path, PathBuf};

use gpucv::io::{self, Depth, HostImage};
use gpucv::{Error, Kernel2d, Luma, Result};

/// An image as separate float planes.
pub struct Planes {
    pub width: u32,
    pub height: u32,
    pub planes: Vec<Vec<f32>>,
    pub alpha: Option<Vec<f32>>,
    /// The precision the samples came with; outputs are written at it where the format can.
    pub depth: Depth,
}

impl Planes {
    pub fn read(path: &Path) -> Result<Planes> {
        let (img, depth) = io::read_image_with_depth(path)?;
        Ok(match img {
            HostImage::Gray {
                width,
                height,
                data,
            } => Planes {
                width,
                height,
                planes: vec![data],
                alpha: None,
                depth,
            },
            HostImage::Rgba {
                width,
                height,
                data,
            } => Planes {
                width,
                height,
                planes: (0..3)
                    .map(|c| data.iter().map(|p| p[c]).collect())
                    .collect(),
                alpha: Some(data.iter().map(|p| p[3]).collect()),
                depth,
            },
        })
    }

    /// Rec. 601 grey of a colour image, as cv2.cvtColor(COLOR_RGB2GRAY) on the file's own
    /// samples (OpenCV's fixed-point integers for 8-bit files); the plane itself of a grey one.
    pub fn luma(&self) -> Vec<f32> {
        match self.planes.as_slice() {
            [r, g, b] => r
                .iter()
                .zip(g)
                .zip(b)
                .map(|((&r, &g), &b)| match self.depth {
                    Depth::U8 => f32::from(Luma::Rec601.gray8(r as u8, g as u8, b as u8)),
                    _ => Luma::Rec601.gray_f32(r, g, b),
                })
                .collect(),
            p => p[0].clone(),
        }
    }

    /// Three planes, repeating a grey one, for mixing with a colour image.
    pub fn as_colour(&self) -> Vec<Vec<f32>> {
        if self.planes.len() == 3 {
            self.planes.clone()
        } else {
            vec![self.planes[0].clone(); 3]
        }
    }

    pub fn same_size(&self, other: &Planes, what: &str) -> Result<()> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(Error::SizeMismatch(format!(
                "{what} needs two images of the same size, got {}x{} and {}x{}",
                self.width, self.height, other.width, other.height
            )));
        }
        Ok(())
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        let img = match self.planes.as_slice() {
            [g] => HostImage::Gray {
                width: self.width,
                height: self.height,
                data: g.clone(),
            },
            [r, g, b] => HostImage::Rgba {
                width: self.width,
                height: self.height,
                data: (0..r.len())
                    .map(|i| {
                        let a = self.alpha.as_ref().map_or(255.0, |a| a[i]);
                        [r[i], g[i], b[i], a]
                    })
                    .collect(),
            },
            _ => unreachable!("one or three planes"),
        };
        io::write_image_as(path, &img, self.depth)
    }
}

pub fn is_pfm(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// The absolute path an output will have, if its folder exists.
pub fn resolve_output(p: &Path) -> Option<PathBuf> {
    let parent = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    Some(parent.canonicalize().ok()?.join(p.file_name()?))
}

/// Refuses an output that is the input, or a format gpucv cannot write, before any work.
pub fn check_output(input: &Path, output: &Path) -> Result<()> {
    io::check_output_format(output)?;
    check_output_any(input, output)
}

/// Refuses an output (of any format) that is the input or lies in a missing folder.
pub fn check_output_any(input: &Path, output: &Path) -> Result<()> {
    match (input.canonicalize().ok(), resolve_output(output)) {
        (Some(i), Some(o)) if i == o => Err(Error::Io {
            path: output.into(),
            message: "the output would overwrite the input; choose another output path".into(),
        }),
        (_, None) => Err(Error::Io {
            path: output.into(),
            message: "the output folder does not exist".into(),
        }),
        _ => Ok(()),
    }
}

/// A kernel as text (see [`Kernel2d::parse`]).
pub fn parse_kernel(text: &str, row_sep: char) -> Result<Kernel2d> {
    Kernel2d::parse(text, row_sep)
}

/// A kernel file: one row per line.
pub fn read_kernel(path: &Path) -> Result<Kernel2d> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.into(),
        message: format!("cannot read the kernel: {e}"),
    })?;
    parse_kernel(&text, '\n')
}
