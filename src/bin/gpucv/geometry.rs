//! The geometric commands: `resize`, `warp` and `undistort` (per-pixel filters, through
//! `run_filter`) and `rectify` (both views of a calibrated stereo pair, with the matrices).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::geometry::{stereo_rectify, Interp, StereoRig};
use gpucv::io::{self, HostImage};
use gpucv::{Border, Error, Gpu, GpuImage, Gray, Result};

use crate::args::{parse_size, Io};
use crate::files::{check_output_any, Planes};
use crate::filters::{run_filter, Op};

#[derive(Args)]
pub struct ResizeArgs {
    #[command(flatten)]
    io: Io,
    /// Output size.
    #[arg(long, value_parser = parse_size, conflicts_with = "scale", required_unless_present = "scale")]
    size: Option<(u32, u32)>,
    /// Scale factor for both axes (output = round(input * S)).
    #[arg(long, allow_negative_numbers = true)]
    scale: Option<f64>,
    /// Interpolation.
    #[arg(long, default_value = "linear", value_parser = parse_interp)]
    interp: Interp,
}

impl ResizeArgs {
    pub fn run(self) -> Result<()> {
        run_filter(
            &self.io,
            &Op::Resize {
                size: self
                    .size
                    .map_or_else(|| Size::Scale(self.scale.unwrap_or(1.0)), Size::Pixels),
                interp: self.interp,
            },
        )
    }
}

#[derive(Args)]
pub struct WarpArgs {
    #[command(flatten)]
    io: Io,
    /// 2x3 affine matrix, row-major: a,b,c,d,e,f.
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "homography",
        required_unless_present = "homography"
    )]
    affine: Option<String>,
    /// 3x3 homography, row-major: h1,...,h9.
    #[arg(long, allow_hyphen_values = true)]
    homography: Option<String>,
    /// Output size (default: the input's).
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// The matrix maps output pixels to input pixels (WARP_INVERSE_MAP).
    #[arg(long)]
    inverse: bool,
    /// Interpolation (nearest, linear, cubic).
    #[arg(long, default_value = "linear", value_parser = parse_interp)]
    interp: Interp,
}

impl WarpArgs {
    pub fn run(self) -> Result<()> {
        let matrix = warp_matrix(self.affine.as_deref(), self.homography.as_deref())?;
        run_filter(
            &self.io,
            &Op::Warp {
                matrix,
                size: self.size,
                inverse: self.inverse,
                interp: self.interp,
                border: self.io.border,
            },
        )
    }
}

#[derive(Args)]
pub struct UndistortArgs {
    /// Input image.
    input: PathBuf,
    /// Output image.
    #[arg(short, long)]
    output: PathBuf,
    /// Camera file (see the README: K, distortion k1,k2,p1,p2[,k3]).
    #[arg(long)]
    camera: PathBuf,
    /// Interpolation (nearest, linear, cubic).
    #[arg(long, default_value = "linear", value_parser = parse_interp)]
    interp: Interp,
}

impl UndistortArgs {
    pub fn run(self) -> Result<()> {
        let camera = gpucv::geometry::Camera::read(&self.camera)?;
        run_filter(
            &Io {
                input: self.input,
                output: self.output,
                border: Border::Constant(0.0),
            },
            &Op::Undistort {
                camera,
                interp: self.interp,
            },
        )
    }
}

#[derive(Args)]
pub struct RectifyArgs {
    /// Left view.
    left: PathBuf,
    /// Right view (same size).
    right: PathBuf,
    /// Stereo calibration file (JSON or OpenCV YAML: K1, D1, K2, D2, R, T).
    #[arg(long)]
    calib: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
    /// Image format of the rectified views: png or pfm.
    #[arg(long, default_value = "png")]
    format: String,
    /// Interpolation (nearest, linear, cubic).
    #[arg(long, default_value = "linear", value_parser = parse_interp)]
    interp: Interp,
}

impl RectifyArgs {
    pub fn run(self) -> Result<()> {
        rectify(
            &self.left,
            &self.right,
            &self.calib,
            &self.output,
            &self.format,
            self.interp,
        )
    }
}

fn parse_interp(s: &str) -> std::result::Result<Interp, String> {
    Interp::parse(s)
        .ok_or_else(|| format!("unknown interpolation {s:?}: use nearest, linear, cubic or area"))
}

/// The output size of `gpucv resize`.
#[derive(Clone, Copy)]
pub enum Size {
    Pixels((u32, u32)),
    Scale(f64),
}

impl Size {
    pub fn pixels(self, w: u32, h: u32) -> Result<(u32, u32)> {
        match self {
            Size::Pixels(s) => Ok(s),
            Size::Scale(s) => {
                let (nw, nh) = ((f64::from(w) * s).round(), (f64::from(h) * s).round());
                if !(s.is_finite() && s > 0.0)
                    || nw < 1.0
                    || nh < 1.0
                    || nw > 65536.0
                    || nh > 65536.0
                {
                    return Err(Error::InvalidParameter {
                        name: "scale",
                        message: format!("the scale must be positive and give 1 to 65536 pixels per side, got {s} ({nw}x{nh})"),
                    });
                }
                Ok((nw as u32, nh as u32))
            }
        }
    }
}

/// The matrix of `gpucv warp`.
pub enum Matrix {
    Affine([[f64; 3]; 2]),
    Homography([[f64; 3]; 3]),
}

fn numbers(s: &str, n: usize, what: &'static str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::InvalidParameter {
            name: what,
            message: format!("expected {n} comma-separated numbers, got {s:?}"),
        })?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(Error::InvalidParameter {
            name: what,
            message: format!("expected {n} finite numbers, got {}", v.len()),
        });
    }
    Ok(v)
}

fn warp_matrix(affine: Option<&str>, homography: Option<&str>) -> Result<Matrix> {
    match (affine, homography) {
        (Some(a), _) => {
            let v = numbers(a, 6, "affine")?;
            Ok(Matrix::Affine([[v[0], v[1], v[2]], [v[3], v[4], v[5]]]))
        }
        (None, Some(h)) => {
            let v = numbers(h, 9, "homography")?;
            Ok(Matrix::Homography([
                [v[0], v[1], v[2]],
                [v[3], v[4], v[5]],
                [v[6], v[7], v[8]],
            ]))
        }
        (None, None) => Err(Error::InvalidParameter {
            name: "matrix",
            message: "give --affine or --homography".into(),
        }),
    }
}

/// `gpucv rectify`: both views rectified in one submission, written with the matrices.
fn rectify(
    left: &Path,
    right: &Path,
    calib: &Path,
    dir: &Path,
    format: &str,
    interp: Interp,
) -> Result<()> {
    let ext = match format.to_ascii_lowercase().as_str() {
        "png" => "png",
        "pfm" => "pfm",
        _ => {
            return Err(Error::InvalidParameter {
                name: "format",
                message: format!("unknown format {format:?}: use png or pfm"),
            })
        }
    };
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Io {
            path: dir.into(),
            message: "the output is a file, not a folder".into(),
        });
    }
    let outs = [
        dir.join(format!("left.{ext}")),
        dir.join(format!("right.{ext}")),
        dir.join("rectification.json"),
    ];
    // A folder that does not exist yet cannot hold the inputs.
    if dir.is_dir() {
        for out in &outs {
            for input in [left, right, calib] {
                check_output_any(input, out)?;
            }
        }
    }
    let (l, r) = (Planes::read(left)?, Planes::read(right)?);
    l.same_size(&r, "rectify")?;
    let rig = StereoRig::read(calib, Some((l.width, l.height)))?;
    if rig.size != (l.width, l.height) {
        return Err(Error::SizeMismatch(format!(
            "the calibration is for {}x{} images, the views are {}x{}",
            rig.size.0, rig.size.1, l.width, l.height
        )));
    }
    let rect = stereo_rectify(&rig)?;
    let gpu = Gpu::new()?;
    let mut rec = gpu.recorder();
    let mut outputs = Vec::new();
    for (k, (planes, cam)) in [(&l, &rig.left), (&r, &rig.right)].into_iter().enumerate() {
        let mut done = Vec::new();
        for p in &planes.planes {
            let img = GpuImage::<Gray>::from_slice(&gpu, planes.width, planes.height, p)?;
            done.push(rec.undistort_rectify(
                &img,
                cam,
                &rect.view(k, rig.size),
                interp,
                Border::Constant(0.0),
            )?);
        }
        outputs.push(done);
    }
    rec.submit()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.into(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let (w, h) = rig.size;
    for (planes, out) in outputs.iter().zip(&outs) {
        let data: Vec<Vec<f32>> = planes
            .iter()
            .map(|p| p.download(&gpu))
            .collect::<Result<_>>()?;
        let img = if data.len() == 1 {
            HostImage::Gray {
                width: w,
                height: h,
                data: data.into_iter().next().unwrap_or_default(),
            }
        } else {
            HostImage::Rgba {
                width: w,
                height: h,
                data: (0..(w * h) as usize)
                    .map(|i| [data[0][i], data[1][i], data[2][i], 255.0])
                    .collect(),
            }
        };
        io::write_image(out, &img)?;
    }
    let m = |rows: &[&[f64]]| -> String {
        let r: Vec<String> = rows
            .iter()
            .map(|row| {
                format!(
                    "[{}]",
                    row.iter()
                        .map(|v| format!("{v:.12e}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .collect();
        format!("[{}]", r.join(", "))
    };
    let json = format!(
        "{{\n  \"size\": [{w}, {h}],\n  \"R1\": {},\n  \"R2\": {},\n  \"P1\": {},\n  \"P2\": {},\n  \"Q\": {}\n}}\n",
        m(&rect.r1.iter().map(|r| &r[..]).collect::<Vec<_>>()),
        m(&rect.r2.iter().map(|r| &r[..]).collect::<Vec<_>>()),
        m(&rect.p1.iter().map(|r| &r[..]).collect::<Vec<_>>()),
        m(&rect.p2.iter().map(|r| &r[..]).collect::<Vec<_>>()),
        m(&rect.q.iter().map(|r| &r[..]).collect::<Vec<_>>()),
    );
    io::write_atomic(&outs[2], json.as_bytes())
}
