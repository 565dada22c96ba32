//! Pyramids on the command line: `pyramid` (Gaussian or Laplacian levels) and `blend`
//! (pyramid blending of two images through a mask). Colour images are processed plane by
//! plane (R, G, B).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::io::Depth;
use gpucv::{Border, Error, Gpu, GpuImage, Gray, Result};

use crate::args::parse_border;
use crate::files::{check_output, is_pfm, Planes};

/// Output format of `gpucv pyramid`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Pfm,
    Png,
}

fn parse_format(s: &str) -> std::result::Result<Format, String> {
    match s.to_ascii_lowercase().as_str() {
        "pfm" => Ok(Format::Pfm),
        "png" => Ok(Format::Png),
        _ => Err(format!("unknown format {s:?}: use pfm or png")),
    }
}

#[derive(Args)]
pub struct PyramidArgs {
    /// Input image.
    input: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long)]
    output: PathBuf,
    /// Number of levels, the input included.
    #[arg(long, default_value_t = 4)]
    levels: u32,
    /// Laplacian levels (each Gaussian level minus the next one up-sampled; the last is
    /// the smallest Gaussian level). PNG shows them offset by 128.
    #[arg(long)]
    laplacian: bool,
    /// pfm (float values) or png.
    #[arg(long, default_value = "png", value_parser = parse_format)]
    format: Format,
    /// Border: reflect101 (default, as OpenCV), replicate or reflect.
    #[arg(long, default_value = "reflect101", value_parser = parse_border)]
    border: Border,
}

impl PyramidArgs {
    pub fn run(self) -> Result<()> {
        pyramid(
            &self.input,
            self.levels,
            self.laplacian,
            &self.output,
            self.format,
            self.border,
        )
    }
}

#[derive(Args)]
pub struct BlendArgs {
    /// Image shown where the mask is 1 (white).
    a: PathBuf,
    /// Image shown where the mask is 0 (black).
    b: PathBuf,
    /// Weight of A: 8-bit images are scaled to 0..1, PFM is taken as is.
    mask: PathBuf,
    /// Output image.
    #[arg(short, long)]
    output: PathBuf,
    /// Pyramid levels (default: 6, or what the size allows).
    #[arg(long)]
    levels: Option<u32>,
    /// Border: reflect101 (default), replicate or reflect.
    #[arg(long, default_value = "reflect101", value_parser = parse_border)]
    border: Border,
}

impl BlendArgs {
    pub fn run(self) -> Result<()> {
        blend(
            &self.a,
            &self.b,
            &self.mask,
            &self.output,
            self.levels,
            self.border,
        )
    }
}

/// `gpucv pyramid`: DIR/level0 ... level{N-1}, Gaussian or Laplacian. In PNG, Laplacian
/// levels (all but the last) are written offset by 128 (0 is mid-grey), saturated.
fn pyramid(
    input: &Path,
    levels: u32,
    laplacian: bool,
    dir: &Path,
    format: Format,
    border: Border,
) -> Result<()> {
    let img = Planes::read(input)?;
    let max = gpucv::pyramid::max_levels(img.width, img.height);
    if levels == 0 || levels > max {
        return Err(Error::InvalidParameter {
            name: "--levels",
            message: format!(
                "a {}x{} image has 1 to {max} pyramid levels (down to 1x1), not {levels}",
                img.width, img.height
            ),
        });
    }
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Io {
            path: dir.into(),
            message: "the output is a file, not a folder".into(),
        });
    }
    let gpu = Gpu::new()?;
    let mut rec = gpu.recorder();
    let mut per_plane = Vec::new();
    for plane in &img.planes {
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, plane)?;
        per_plane.push(if laplacian {
            rec.laplacian_pyramid(&g, levels, border)?
        } else {
            rec.gaussian_pyramid(&g, levels, border)?
        });
    }
    rec.submit()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.into(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let ext = if format == Format::Pfm { "pfm" } else { "png" };
    for level in 0..levels as usize {
        let first = &per_plane[0][level];
        let offset = if laplacian && format == Format::Png && level + 1 < levels as usize {
            128.0
        } else {
            0.0
        };
        let planes = per_plane
            .iter()
            .map(|p| {
                let mut v = p[level].download(&gpu)?;
                v.iter_mut().for_each(|x| *x += offset);
                Ok(v)
            })
            .collect::<Result<Vec<_>>>()?;
        Planes {
            width: first.width(),
            height: first.height(),
            planes,
            alpha: None,
            depth: Depth::U8,
        }
        .write(&dir.join(format!("level{level}.{ext}")))?;
    }
    Ok(())
}

/// `gpucv blend`: A where MASK is white, B where it is black, joined through Laplacian
/// pyramids. An 8-bit mask is scaled to [0, 1]; a PFM mask is used as given.
fn blend(
    a: &Path,
    b: &Path,
    mask: &Path,
    output: &Path,
    levels: Option<u32>,
    border: Border,
) -> Result<()> {
    for input in [a, b, mask] {
        check_output(input, output)?;
    }
    let (ia, ib, im) = (Planes::read(a)?, Planes::read(b)?, Planes::read(mask)?);
    ia.same_size(&ib, "blend")?;
    ia.same_size(&im, "blend (the mask)")?;
    let max = gpucv::pyramid::max_levels(ia.width, ia.height);
    let levels = match levels {
        Some(n) if n == 0 || n > max => {
            return Err(Error::InvalidParameter {
                name: "--levels",
                message: format!(
                    "a {}x{} image has 1 to {max} pyramid levels, not {n}",
                    ia.width, ia.height
                ),
            })
        }
        Some(n) => n,
        None => max.min(6),
    };
    let mut weight = im.luma();
    if !is_pfm(mask) {
        weight.iter_mut().for_each(|v| *v /= 255.0);
    }
    let (pa, pb) = if ia.planes.len() == ib.planes.len() {
        (ia.planes.clone(), ib.planes.clone())
    } else {
        (ia.as_colour(), ib.as_colour())
    };
    let gpu = Gpu::new()?;
    let (w, h) = (ia.width, ia.height);
    let m = GpuImage::<Gray>::from_slice(&gpu, w, h, &weight)?;
    let mut rec = gpu.recorder();
    let mut outs = Vec::new();
    for (x, y) in pa.iter().zip(&pb) {
        let x = GpuImage::<Gray>::from_slice(&gpu, w, h, x)?;
        let y = GpuImage::<Gray>::from_slice(&gpu, w, h, y)?;
        outs.push(rec.pyramid_blend(&x, &y, &m, levels, border)?);
    }
    rec.submit()?;
    Planes {
        width: w,
        height: h,
        planes: outs
            .iter()
            .map(|o| o.download(&gpu))
            .collect::<Result<_>>()?,
        alpha: None,
        depth: Depth::U8,
    }
    .write(output)
}
