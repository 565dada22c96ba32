//! `gpucv stereo`: disparity (and optionally depth and a colour map) from a rectified pair, or
//! from an unrectified one with its stereo calibration (`--rectify`).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::io::{self, HostImage};
use gpucv::stereo::{Calibration, Census, StereoParams, Subpixel};
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::args::parse_size;
use crate::files::{check_output, check_output_any, Planes};

#[derive(Args)]
pub struct StereoArgs {
    /// Left view.
    left: PathBuf,
    /// Right view (same size).
    right: PathBuf,
    /// Disparity output (.pfm keeps the values; 8-bit formats saturate, invalid = 0).
    #[arg(short, long)]
    output: PathBuf,
    /// Smallest disparity searched.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    min_disp: i32,
    /// Number of disparities searched (up to 512).
    #[arg(long, default_value_t = 128)]
    max_disp: u32,
    /// Census window, WxH with odd sides (at most 64 bits).
    #[arg(long, default_value = "9x7", value_parser = parse_size)]
    census: (u32, u32),
    /// Centre-symmetric census (half the bits: windows up to 129 pixels).
    #[arg(long)]
    symmetric: bool,
    /// Census noise threshold in grey levels: differences within it leave a census bit clear
    /// (0: the classic census).
    #[arg(long, default_value_t = gpucv::stereo::Census::DEFAULT_THRESHOLD)]
    census_threshold: u32,
    /// Aggregation paths: 4 or 8.
    #[arg(long, default_value_t = 8)]
    paths: u32,
    /// Penalty of a disparity step of one.
    #[arg(long, default_value_t = 10)]
    p1: u32,
    /// Penalty of larger steps.
    #[arg(long, default_value_t = 120)]
    p2: u32,
    /// Divide P2 by the intensity step along each path.
    #[arg(long)]
    p2_gradient: bool,
    /// Subpixel refinement: equiangular (default), parabola or none.
    #[arg(long, default_value = "equiangular", num_args = 0..=1,
          default_missing_value = "equiangular", value_parser = parse_subpixel)]
    subpixel: gpucv::stereo::Subpixel,
    /// Left-right check tolerance in pixels (on by default: 0 for the dense map, 1 with
    /// --sparse).
    #[arg(long, num_args = 0..=1, default_missing_value = "1")]
    lr_check: Option<f32>,
    /// Turn the left-right check off.
    #[arg(long, conflicts_with = "lr_check")]
    no_lr_check: bool,
    /// Uniqueness ratio: best cost <= ratio x the best one more than a disparity away
    /// (default 0.9 for the dense map, 0.95 with --sparse).
    #[arg(long)]
    uniqueness: Option<f32>,
    /// No 3x3 median.
    #[arg(long)]
    no_median: bool,
    /// The strict sparse output: no hole filling, the left-right check within 1 px and
    /// uniqueness 0.95; invalid pixels stay +inf (by default holes are filled from their row's
    /// farther neighbour, a dense map).
    #[arg(long)]
    sparse: bool,
    /// Also write the disparity through the turbo colour map (invalid black).
    #[arg(long)]
    color: Option<PathBuf>,
    /// Middlebury calib.txt (cam0 focal length, baseline, doffs) for --depth.
    #[arg(long)]
    calib: Option<PathBuf>,
    /// Also write depth f B / (d + doffs) in the baseline's unit (PFM; invalid = +inf).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// The views are not rectified: rectify them first with this stereo calibration
    /// (JSON or OpenCV YAML: K1, D1, K2, D2, R, T; see `gpucv rectify`).
    #[arg(long)]
    rectify: Option<PathBuf>,
}

impl StereoArgs {
    pub fn run(self) -> Result<()> {
        stereo(
            &self.left,
            &self.right,
            &self.output,
            &self.params(),
            &Outputs {
                color: self.color.as_deref(),
                calib: self.calib.as_deref(),
                depth: self.depth.as_deref(),
                rectify: self.rectify.as_deref(),
            },
        )
    }

    /// The parameters from the command line's values.
    fn params(&self) -> StereoParams {
        let base = if self.sparse {
            StereoParams::sparse()
        } else {
            StereoParams::default()
        };
        StereoParams {
            min_disparity: self.min_disp,
            num_disparities: self.max_disp,
            census: Census {
                width: self.census.0,
                height: self.census.1,
                symmetric: self.symmetric,
                threshold: self.census_threshold,
            },
            paths: self.paths,
            p1: self.p1,
            p2: self.p2,
            p2_gradient: self.p2_gradient,
            subpixel: self.subpixel,
            uniqueness: self.uniqueness.unwrap_or(base.uniqueness),
            lr_check: if self.no_lr_check {
                None
            } else {
                self.lr_check.or(base.lr_check)
            },
            median: !self.no_median,
            band_bytes: None,
            ..base
        }
    }
}

fn parse_subpixel(s: &str) -> std::result::Result<Subpixel, String> {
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
struct Outputs<'a> {
    color: Option<&'a Path>,
    calib: Option<&'a Path>,
    depth: Option<&'a Path>,
    /// A stereo calibration: rectify the views before matching.
    rectify: Option<&'a Path>,
}

fn stereo(
    left: &Path,
    right: &Path,
    output: &Path,
    params: &StereoParams,
    outs: &Outputs<'_>,
) -> Result<()> {
    for out in [Some(output), outs.color, outs.depth].into_iter().flatten() {
        check_output(left, out)?;
        check_output(right, out)?;
        for c in [outs.rectify, outs.calib].into_iter().flatten() {
            check_output_any(c, out)?;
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
