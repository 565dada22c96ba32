//! Pyramids, blending, edges and template matching on the command line: `pyramid`, `blend`,
//! `canny`, `match`. Colour images are processed plane by plane (R, G, B).

use std::path::Path;

use gpucv::{Border, Error, Gpu, GpuImage, Gray, Result};

use crate::frequency::{is_pfm, Planes};

/// Output format of `gpucv pyramid`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Pfm,
    Png,
}

pub fn parse_format(s: &str) -> std::result::Result<Format, String> {
    match s.to_ascii_lowercase().as_str() {
        "pfm" => Ok(Format::Pfm),
        "png" => Ok(Format::Png),
        _ => Err(format!("unknown format {s:?}: use pfm or png")),
    }
}

/// `gpucv pyramid`: DIR/level0 ... level{N-1}, Gaussian or Laplacian. In PNG, Laplacian
/// levels (all but the last) are written offset by 128 (0 is mid-grey), saturated.
pub fn pyramid(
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
        }
        .write(&dir.join(format!("level{level}.{ext}")))?;
    }
    Ok(())
}

/// `gpucv blend`: A where MASK is white, B where it is black, joined through Laplacian
/// pyramids. An 8-bit mask is scaled to [0, 1]; a PFM mask is used as given.
pub fn blend(
    a: &Path,
    b: &Path,
    mask: &Path,
    output: &Path,
    levels: Option<u32>,
    border: Border,
) -> Result<()> {
    for input in [a, b, mask] {
        crate::check_output(input, output)?;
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
    }
    .write(output)
}

/// `gpucv canny`: the 0/255 edge map of the image's grey levels (Rec. 601 for colour).
pub fn canny(input: &Path, output: &Path, params: &gpucv::edges::Canny) -> Result<()> {
    crate::check_output(input, output)?;
    params.magnitude_thresholds()?;
    let img = Planes::read(input)?;
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
    let mut rec = gpu.recorder();
    let edges = rec.canny(&g, params)?;
    rec.submit()?;
    Planes {
        width: img.width,
        height: img.height,
        planes: vec![edges.download(&gpu)?],
        alpha: None,
    }
    .write(output)
}
