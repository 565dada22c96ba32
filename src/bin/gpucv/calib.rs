//! `gpucv calibrate`: a camera from chessboard views (cv2.findChessboardCorners,
//! cornerSubPix, calibrateCamera); `gpucv stereo-calibrate`: a stereo rig from views of the
//! board in both cameras (cv2.stereoCalibrate with each camera's intrinsics fixed).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::calib::{board_points, calibrate_camera, stereo_calibrate, Calibration, SubPix};
use gpucv::{Error, Gpu, GpuImage, Gray, Result};
use serde_json::json;

use crate::args::parse_size;
use crate::files::{check_output_any, Planes};

#[derive(Args)]
pub struct CalibrateArgs {
    /// Views of the chessboard (all of one size).
    #[arg(required = true)]
    images: Vec<PathBuf>,
    /// Inner corners of the board, COLSxROWS (cv2's patternSize), e.g. 9x6.
    #[arg(long, value_parser = parse_size)]
    board: (u32, u32),
    /// The side of a square, in the units the translations are wanted in.
    #[arg(long, default_value_t = 1.0)]
    square: f64,
    /// Half the corner refinement's window (cornerSubPix's winSize).
    #[arg(long, default_value_t = 11)]
    window: u32,
    /// Leave out views where the board is not found whole (each named on stderr) instead of
    /// failing.
    #[arg(long)]
    skip_missing: bool,
    /// The camera file (JSON: K, dist, size, rms), as `undistort --camera` reads it.
    #[arg(short, long)]
    output: PathBuf,
}

/// A view's refined board corners, or `None` where the board is not seen whole.
type Corners = Option<Vec<[f64; 2]>>;

/// The refined corners of the board in each view, or the views that have none.
fn board_views(
    gpu: &Gpu,
    images: &[PathBuf],
    board: (u32, u32),
    window: u32,
) -> Result<(Vec<Corners>, (u32, u32))> {
    let mut size = None;
    let mut out = Vec::new();
    for path in images {
        let img = Planes::read(path)?;
        match size {
            None => size = Some((img.width, img.height)),
            Some(s) if s != (img.width, img.height) => {
                return Err(Error::InvalidParameter {
                    name: "images",
                    message: format!(
                        "{} is {}x{}, the first view {}x{}: views must be of one size",
                        path.display(),
                        img.width,
                        img.height,
                        s.0,
                        s.1
                    ),
                })
            }
            _ => {}
        }
        let grey = GpuImage::<Gray>::from_slice(gpu, img.width, img.height, &img.luma())?;
        let found = match gpu.find_chessboard_corners(&grey, board)? {
            Some(c) => Some(
                gpu.corner_sub_pix(&grey, &c, &SubPix::new(window))?
                    .iter()
                    .map(|p| [f64::from(p[0]), f64::from(p[1])])
                    .collect(),
            ),
            None => None,
        };
        out.push(found);
    }
    Ok((out, size.expect("at least one image")))
}

fn missing(path: &Path, board: (u32, u32)) -> String {
    format!(
        "no {}x{} chessboard found in {}",
        board.0,
        board.1,
        path.display()
    )
}

fn too_few(views: usize) -> Error {
    Error::InvalidParameter {
        name: "images",
        message: format!("calibration needs at least 3 views with the board, got {views}"),
    }
}

fn camera_json(c: &Calibration) -> serde_json::Value {
    let d = c.camera.dist;
    json!({ "K": c.camera.k, "dist": [d.k1, d.k2, d.p1, d.p2, d.k3] })
}

fn check_square(square: f64) -> Result<()> {
    if !(square.is_finite() && square > 0.0) {
        return Err(Error::InvalidParameter {
            name: "--square",
            message: format!("--square must be a positive length, got {square}"),
        });
    }
    Ok(())
}

impl CalibrateArgs {
    pub fn run(self) -> Result<()> {
        for input in &self.images {
            check_output_any(input, &self.output)?;
        }
        check_square(self.square)?;
        let gpu = Gpu::new()?;
        let (views, size) = board_views(&gpu, &self.images, self.board, self.window)?;
        let mut image = Vec::new();
        for (path, v) in self.images.iter().zip(views) {
            match v {
                Some(c) => image.push(c),
                None if self.skip_missing => {
                    eprintln!("gpucv: skipped: {}", missing(path, self.board))
                }
                None => {
                    return Err(Error::InvalidParameter {
                        name: "images",
                        message: missing(path, self.board),
                    })
                }
            }
        }
        if image.len() < 3 {
            return Err(too_few(image.len()));
        }
        let board = board_points(self.board, self.square);
        let object = vec![board; image.len()];
        let cal = calibrate_camera(&object, &image, size)?;
        let mut doc = camera_json(&cal);
        doc["size"] = json!([size.0, size.1]);
        doc["rms"] = json!(cal.rms);
        doc["views"] = json!(image.len());
        let text = serde_json::to_string_pretty(&doc).expect("JSON of numbers") + "\n";
        gpucv::io::write_atomic(&self.output, text.as_bytes())?;
        println!("rms {}", cal.rms);
        Ok(())
    }
}

#[derive(Args)]
pub struct StereoCalibrateArgs {
    /// The left camera's views of the board.
    #[arg(long, num_args = 1.., required = true)]
    left: Vec<PathBuf>,
    /// The right camera's views, in the same order.
    #[arg(long, num_args = 1.., required = true)]
    right: Vec<PathBuf>,
    /// Inner corners of the board, COLSxROWS, e.g. 9x6.
    #[arg(long, value_parser = parse_size)]
    board: (u32, u32),
    /// The side of a square, in the units T is wanted in.
    #[arg(long, default_value_t = 1.0)]
    square: f64,
    /// Half the corner refinement's window (cornerSubPix's winSize).
    #[arg(long, default_value_t = 11)]
    window: u32,
    /// Leave out pairs where either view lacks the board (named on stderr) instead of failing.
    #[arg(long)]
    skip_missing: bool,
    /// The rig file (JSON: left and right K and dist, R, T, E, F, size, rms), as
    /// `rectify --calib` reads it.
    #[arg(short, long)]
    output: PathBuf,
}

impl StereoCalibrateArgs {
    pub fn run(self) -> Result<()> {
        for input in self.left.iter().chain(&self.right) {
            check_output_any(input, &self.output)?;
        }
        check_square(self.square)?;
        if self.left.len() != self.right.len() {
            return Err(Error::InvalidParameter {
                name: "--right",
                message: format!(
                    "{} left views and {} right: give them in pairs",
                    self.left.len(),
                    self.right.len()
                ),
            });
        }
        let gpu = Gpu::new()?;
        let (lv, lsize) = board_views(&gpu, &self.left, self.board, self.window)?;
        let (rv, rsize) = board_views(&gpu, &self.right, self.board, self.window)?;
        if lsize != rsize {
            return Err(Error::InvalidParameter {
                name: "--right",
                message: format!(
                    "the left views are {}x{}, the right {}x{}",
                    lsize.0, lsize.1, rsize.0, rsize.1
                ),
            });
        }
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for (i, (l, r)) in lv.into_iter().zip(rv).enumerate() {
            match (l, r) {
                (Some(l), Some(r)) => {
                    left.push(l);
                    right.push(r);
                }
                (l, _) => {
                    let path = if l.is_none() {
                        &self.left[i]
                    } else {
                        &self.right[i]
                    };
                    if self.skip_missing {
                        eprintln!("gpucv: skipped the pair: {}", missing(path, self.board));
                    } else {
                        return Err(Error::InvalidParameter {
                            name: "images",
                            message: missing(path, self.board),
                        });
                    }
                }
            }
        }
        if left.len() < 3 {
            return Err(too_few(left.len()));
        }
        let object = vec![board_points(self.board, self.square); left.len()];
        let cal_l = calibrate_camera(&object, &left, lsize)?;
        let cal_r = calibrate_camera(&object, &right, lsize)?;
        let rig = stereo_calibrate(&object, &left, &right, &cal_l.camera, &cal_r.camera)?;
        let doc = json!({
            "left": camera_json(&cal_l),
            "right": camera_json(&cal_r),
            "R": rig.r,
            "T": rig.t,
            "E": rig.e,
            "F": rig.f,
            "size": [lsize.0, lsize.1],
            "rms": rig.rms,
            "rms_left": cal_l.rms,
            "rms_right": cal_r.rms,
            "views": left.len(),
        });
        let text = serde_json::to_string_pretty(&doc).expect("JSON of numbers") + "\n";
        gpucv::io::write_atomic(&self.output, text.as_bytes())?;
        println!("rms {}", rig.rms);
        Ok(())
    }
}
