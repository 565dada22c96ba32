//! `gpucv stereo`: disparity (and optionally depth and a colour map) from a rectified pair, or
//! from an unrectified one with its stereo calibration (`--rectify`).

use std::path::Path;

use gpucv::io::{self, HostImage};
use gpucv::stereo::{Calibration, Census, StereoParams, Subpixel};
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::frequency::Planes;

pub fn parse_subpixel(s: &str) -> std::result::Result<Subpixel, String> {
    match s.to_ascii_lowercase().as_str() {
        "none" | "off" => Ok(Subpixel::None),
        "parabola" => Ok(Subpixel::Parabola),
        "equiangular" | "on" => Ok(Subpixel::Equiangular),
        _ => Err(format!(
            "unknown subpixel mode {s:?}: use equiangular, parabola or none"
        )),
    }
}

/// What the command writes besides the disparity.
pub struct Outputs<'a> {
    pub color: Option<&'a Path>,
    pub calib: Option<&'a Path>,
    pub depth: Option<&'a Path>,
    /// A stereo calibration: rectify the views before matching.
    pub rectify: Option<&'a Path>,
}

pub fn stereo(
    left: &Path,
    right: &Path,
    output: &Path,
    params: &StereoParams,
    outs: &Outputs<'_>,
) -> Result<()> {
    for out in [Some(output), outs.color, outs.depth].into_iter().flatten() {
        crate::check_output(left, out)?;
        crate::check_output(right, out)?;
        for c in [outs.rectify, outs.calib].into_iter().flatten() {
            crate::check_output_any(c, out)?;
        }
    }
    let calib = match (outs.calib, outs.depth) {
        (Some(c), Some(_)) => {
            let text = std::fs::read_to_string(c).map_err(|e| Error::Io {
                path: c.into(),
                message: format!("cannot read the calibration: {e}"),
            })?;
            Some(Calibration::parse(&text)?)
        }
        (None, Some(_)) => {
            return Err(Error::InvalidParameter {
                name: "--depth",
                message: "depth needs the calibration: give --calib calib.txt".into(),
            })
        }
        _ => None,
    };
    let (l, r) = (Planes::read(left)?, Planes::read(right)?);
    l.same_size(&r, "stereo")?;
    let gpu = Gpu::new()?;
    let rig = match outs.rectify {
        Some(p) => {
            let rig = gpucv::geometry::StereoRig::read(p, Some((l.width, l.height)))?;
            if rig.size != (l.width, l.height) {
                return Err(Error::SizeMismatch(format!(
                    "the calibration is for {}x{} images, the views are {}x{}",
                    rig.size.0, rig.size.1, l.width, l.height
                )));
            }
            Some((rig, gpucv::geometry::stereo_rectify(&rig)?))
        }
        None => None,
    };
    let mut gl = GpuImage::<Gray>::from_slice(&gpu, l.width, l.height, &l.luma())?;
    let mut gr = GpuImage::<Gray>::from_slice(&gpu, r.width, r.height, &r.luma())?;
    let mut rec = gpu.recorder();
    if let Some((rig, rect)) = &rig {
        let view = |k| rect.view(k, rig.size);
        let (interp, border) = (
            gpucv::geometry::Interp::Bilinear,
            gpucv::Border::Constant(0.0),
        );
        gl = rec.undistort_rectify(&gl, &rig.left, &view(0), interp, border)?;
        gr = rec.undistort_rectify(&gr, &rig.right, &view(1), interp, border)?;
    }
    let disp = rec.stereo_sgm(&gl, &gr, params)?;
    let lo = params.min_disparity as f32;
    let hi = lo + params.num_disparities as f32 - 1.0;
    let colour = match outs.color {
        Some(_) => Some(rec.colormap_turbo(&disp, lo, hi)?),
        None => None,
    };
    let depth = match &calib {
        Some(c) => Some(rec.disparity_to_depth(&disp, c)?),
        None => None,
    };
    rec.submit()?;
    let (w, h) = (l.width, l.height);
    let gray = |data: Vec<f32>| HostImage::Gray {
        width: w,
        height: h,
        data,
    };
    io::write_image(output, &gray(disp.download(&gpu)?))?;
    if let (Some(path), Some(c)) = (outs.color, colour) {
        let px = c.download(&gpu)?;
        io::write_image(
            path,
            &HostImage::Rgba {
                width: w,
                height: h,
                data: px.into_iter().map(|p| p.map(f32::from)).collect(),
            },
        )?;
    }
    if let (Some(path), Some(z)) = (outs.depth, depth) {
        io::write_image(path, &gray(z.download(&gpu)?))?;
    }
    Ok(())
}

/// The parameters from the command line's values.
#[allow(clippy::too_many_arguments)]
pub fn params(
    min_disp: i32,
    max_disp: u32,
    census: (u32, u32),
    symmetric: bool,
    paths: u32,
    p1: u32,
    p2: u32,
    p2_gradient: bool,
    subpixel: Subpixel,
    uniqueness: f32,
    lr_check: Option<f32>,
    median: bool,
    fill: bool,
) -> StereoParams {
    StereoParams {
        min_disparity: min_disp,
        num_disparities: max_disp,
        census: Census {
            width: census.0,
            height: census.1,
            symmetric,
        },
        paths,
        p1,
        p2,
        p2_gradient,
        subpixel,
        uniqueness,
        lr_check,
        median,
        fill_holes: fill,
        band_bytes: None,
    }
}
