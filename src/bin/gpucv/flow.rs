//! Optical flow on the command line: `flow` (dense flow between two frames by dense inverse
//! search or pyramidal Lucas-Kanade, as a Middlebury .flo) and `track` (sparse corner tracks
//! over a sequence, as CSV).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::files::{check_output, check_output_any, Planes};

#[derive(Args)]
pub struct FlowArgs {
    /// First frame.
    a: PathBuf,
    /// Second frame (same size).
    b: PathBuf,
    /// Output .flo (u right, v down, pixels).
    #[arg(short, long)]
    output: PathBuf,
    /// dis (dense inverse search, as cv2.DISOpticalFlow) or lk (dense pyramidal Lucas-Kanade).
    #[arg(long, default_value = "dis", value_parser = parse_flow_method)]
    method: FlowMethod,
    /// DIS: ultrafast, fast or medium (OpenCV's presets; default medium).
    #[arg(long, value_parser = parse_preset)]
    preset: Option<gpucv::flow::DisPreset>,
    /// DIS: damping of the patch search's steps, grey levels per pixel (default the preset's:
    /// 1 for medium, 0.5 otherwise; 0 gives OpenCV's flow).
    #[arg(long)]
    damping: Option<f32>,
    /// LK: pyramid levels above the frame (default: from the frame size).
    #[arg(long)]
    levels: Option<u32>,
    /// LK: odd window side (default 15).
    #[arg(long)]
    win: Option<u32>,
    /// LK: iterations per level (default 10).
    #[arg(long)]
    iters: Option<u32>,
    /// Also write the Middlebury colour coding of the flow.
    #[arg(long)]
    color: Option<PathBuf>,
}

/// The methods of `gpucv flow`.
#[derive(Clone, Copy, Debug)]
pub enum FlowMethod {
    Dis,
    Lk,
}

fn parse_flow_method(s: &str) -> std::result::Result<FlowMethod, String> {
    match s {
        "dis" => Ok(FlowMethod::Dis),
        "lk" => Ok(FlowMethod::Lk),
        _ => Err(format!(
            "unknown method {s:?}: use dis (dense inverse search) or lk (Lucas-Kanade)"
        )),
    }
}

fn parse_preset(s: &str) -> std::result::Result<gpucv::flow::DisPreset, String> {
    gpucv::flow::DisPreset::parse(s)
        .ok_or_else(|| format!("unknown preset {s:?}: use ultrafast, fast or medium"))
}

/// How `gpucv flow` computes the field.
enum Method {
    Dis(gpucv::flow::DisParams),
    Lk {
        levels: Option<u32>,
        params: gpucv::flow::DenseParams,
    },
}

impl FlowArgs {
    pub fn run(self) -> Result<()> {
        let lk_only = self.levels.is_some() || self.win.is_some() || self.iters.is_some();
        let method = match self.method {
            FlowMethod::Dis if lk_only => {
                return Err(Error::InvalidParameter {
                    name: "method",
                    message: "--levels, --win and --iters are for --method lk".into(),
                })
            }
            FlowMethod::Lk if self.preset.is_some() || self.damping.is_some() => {
                return Err(Error::InvalidParameter {
                    name: "method",
                    message: "--preset and --damping are for --method dis".into(),
                })
            }
            FlowMethod::Dis => {
                let mut p = self
                    .preset
                    .unwrap_or(gpucv::flow::DisPreset::Medium)
                    .params();
                if let Some(d) = self.damping {
                    p.damping = d;
                }
                Method::Dis(p)
            }
            FlowMethod::Lk => Method::Lk {
                levels: self.levels,
                params: gpucv::flow::DenseParams {
                    win_size: self.win.unwrap_or(15),
                    iters: self.iters.unwrap_or(10),
                    ..Default::default()
                },
            },
        };
        flow(
            &self.a,
            &self.b,
            &self.output,
            &method,
            self.color.as_deref(),
        )
    }
}

#[derive(Args)]
pub struct TrackArgs {
    /// The frames, in order (same size).
    #[arg(required = true, num_args = 2..)]
    frames: Vec<PathBuf>,
    /// CSV of the tracks.
    #[arg(short, long)]
    output: PathBuf,
    /// Tracks at most.
    #[arg(long, default_value_t = 500)]
    max: usize,
    /// Also draw the tracks on every frame, into this folder (frame0000.png ...).
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Follow these points of the first frame (CSV, x,y first on each line, as `gpucv
    /// corners` writes) instead of detected corners; none are added.
    #[arg(long)]
    points: Option<PathBuf>,
    /// Forward-backward check, pixels (0: off).
    #[arg(long, default_value_t = 1.0)]
    fb: f32,
}

impl TrackArgs {
    pub fn run(self) -> Result<()> {
        let fb = self.fb;
        track(
            &self.frames,
            &self.output,
            &gpucv::flow::TrackerParams {
                max_tracks: self.max,
                lk: gpucv::flow::LkParams {
                    forward_backward: (fb != 0.0).then_some(fb),
                    ..Default::default()
                },
                top_up: self.points.is_none(),
                ..Default::default()
            },
            self.overlay.as_deref(),
            self.points.as_deref(),
        )
    }
}

/// `gpucv flow`: dense flow from A to B as a Middlebury .flo (and optionally its colour
/// coding).
fn flow(a: &Path, b: &Path, output: &Path, method: &Method, color: Option<&Path>) -> Result<()> {
    for input in [a, b] {
        check_output_any(input, output)?;
        if let Some(c) = color {
            check_output(input, c)?;
        }
    }
    let (ia, ib) = (Planes::read(a)?, Planes::read(b)?);
    ia.same_size(&ib, "flow")?;
    let gpu = Gpu::new()?;
    let ga = GpuImage::<Gray>::from_slice(&gpu, ia.width, ia.height, &ia.luma())?;
    let gb = GpuImage::<Gray>::from_slice(&gpu, ib.width, ib.height, &ib.luma())?;
    let mut rec = gpu.recorder();
    let f = match method {
        Method::Dis(p) => rec.dis_flow(&ga, &gb, p)?,
        Method::Lk { levels, params } => {
            let max_level = levels.unwrap_or_else(|| {
                gpucv::flow::DenseParams::levels_for(ia.width, ia.height, params.win_size)
            });
            rec.dense_flow(
                &ga,
                &gb,
                &gpucv::flow::DenseParams {
                    max_level,
                    ..*params
                },
            )?
        }
    };
    rec.submit()?;
    let field: Vec<[f32; 2]> = f.download(&gpu)?.iter().map(|p| [p[0], p[1]]).collect();
    gpucv::flow::write_flo(output, ia.width, ia.height, &field)?;
    if let Some(c) = color {
        let px = gpucv::flow::flow_to_color(&field, None);
        gpucv::io::write_image(
            c,
            &gpucv::io::HostImage::Rgba {
                width: ia.width,
                height: ia.height,
                data: px.iter().map(|p| p.map(f32::from)).collect(),
            },
        )?;
    }
    Ok(())
}

/// `gpucv track`: corners tracked over the frames in order; `track,frame,x,y` lines (CSV with
/// a header), and with `overlay` each frame with the live tracks drawn, as
/// DIR/frame0000.png ...
fn track(
    frames: &[PathBuf],
    output: &Path,
    params: &gpucv::flow::TrackerParams,
    overlay: Option<&Path>,
    points: Option<&Path>,
) -> Result<()> {
    if params
        .lk
        .forward_backward
        .is_some_and(|l| !(l.is_finite() && l > 0.0))
    {
        return Err(Error::InvalidParameter {
            name: "fb",
            message: "the forward-backward limit must be a positive number of pixels (0: off)"
                .into(),
        });
    }
    if frames.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "frames",
            message: "give at least two frames".into(),
        });
    }
    for f in frames.iter().map(|f| f.as_path()).chain(points) {
        check_output_any(f, output)?;
    }
    if let Some(dir) = overlay {
        if dir.exists() && !dir.is_dir() {
            return Err(Error::Io {
                path: dir.into(),
                message: "the overlay output is a file, not a folder".into(),
            });
        }
    }
    let seeds = points.map(read_points).transpose()?;
    let gpu = Gpu::new()?;
    let mut tracker = gpucv::flow::Tracker::new(*params);
    if let Some(s) = &seeds {
        tracker.seed(s);
    }
    let mut size = None;
    let mut greys = Vec::new();
    for f in frames {
        let img = Planes::read(f)?;
        match size {
            None => size = Some((img.width, img.height)),
            Some(s) if s != (img.width, img.height) => {
                return Err(Error::SizeMismatch(format!(
                    "track needs frames of one size: {} is {}x{}, the first {}x{}",
                    f.display(),
                    img.width,
                    img.height,
                    s.0,
                    s.1
                )))
            }
            _ => {}
        }
        let luma = img.luma();
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &luma)?;
        tracker.step(&gpu, g)?;
        if overlay.is_some() {
            greys.push(luma);
        }
    }
    let mut text = String::from("track,frame,x,y\n");
    for t in &tracker.tracks {
        for &(frame, x, y) in &t.points {
            text.push_str(&format!("{},{frame},{x},{y}\n", t.id));
        }
    }
    gpucv::io::write_atomic(output, text.as_bytes())?;
    if let (Some(dir), Some((w, h))) = (overlay, size) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.into(),
            message: format!("cannot create the folder: {e}"),
        })?;
        for (k, luma) in greys.iter().enumerate() {
            let mut rgba: Vec<[u8; 4]> = luma
                .iter()
                .map(|&v| {
                    let g = v.clamp(0.0, 255.0) as u8;
                    [g, g, g, 255]
                })
                .collect();
            gpucv::flow::draw_tracks(&mut rgba, w, h, &tracker.tracks, k, 10);
            gpucv::io::write_image(
                &dir.join(format!("frame{k:04}.png")),
                &gpucv::io::HostImage::Rgba {
                    width: w,
                    height: h,
                    data: rgba.iter().map(|p| p.map(f32::from)).collect(),
                },
            )?;
        }
    }
    Ok(())
}

/// Points from a CSV file: x and y first on each line (more columns ignored); a first line
/// that does not parse is taken as a header.
fn read_points(path: &Path) -> Result<Vec<[f32; 2]>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.into(),
        message: format!("cannot read the points: {e}"),
    })?;
    gpucv::flow::parse_points(&text).map_err(|e| Error::Io {
        path: path.into(),
        message: match e {
            Error::InvalidParameter { message, .. } => message,
            other => other.to_string(),
        },
    })
}
