//! `gpucv corners`: corners to track (goodFeaturesToTrack) as CSV.

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::{Gpu, GpuImage, Gray, Result};

use crate::files::{check_output_any, Planes};

#[derive(Args)]
pub struct CornersArgs {
    /// Input image (colour is taken as Rec. 601 grey).
    input: PathBuf,
    /// CSV output (default: stdout).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// At most this many corners (0: all).
    #[arg(long, default_value_t = 1000)]
    max: usize,
    /// Drop corners weaker than this fraction of the strongest.
    #[arg(long, default_value_t = 0.01)]
    quality: f32,
    /// Smallest distance between corners, pixels.
    #[arg(long, default_value_t = 10.0)]
    min_dist: f32,
    /// Structure-tensor window: 3, 5 or 7.
    #[arg(long, default_value_t = 3)]
    block: u32,
    /// Harris response with this k instead of Shi-Tomasi's minimum eigenvalue.
    #[arg(long)]
    harris: Option<f32>,
}

impl CornersArgs {
    pub fn run(self) -> Result<()> {
        corners(
            &self.input,
            self.output.as_deref(),
            &gpucv::features::GoodFeatures {
                max_corners: self.max,
                quality_level: self.quality,
                min_distance: self.min_dist,
                block_size: self.block,
                response: match self.harris {
                    Some(k) => gpucv::features::Response::Harris { k },
                    None => gpucv::features::Response::MinEigen,
                },
            },
        )
    }
}

/// `gpucv corners`: goodFeaturesToTrack on the image's grey levels; `x,y,response` lines (a
/// CSV with a header) to the file or, without one, to stdout.
fn corners(
    input: &Path,
    output: Option<&Path>,
    params: &gpucv::features::GoodFeatures,
) -> Result<()> {
    if let Some(o) = output {
        check_output_any(input, o)?;
    }
    let img = Planes::read(input)?;
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
    let found = gpu.good_features_to_track(&g, params)?;
    let mut text = String::from("x,y,response\n");
    for c in &found {
        text.push_str(&format!("{},{},{}\n", c.x, c.y, c.response));
    }
    match output {
        Some(o) => gpucv::io::write_atomic(o, text.as_bytes()),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// The detectors of `gpucv features`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Method {
    /// cv2.SIFT_create's SIFT: 128 floats a keypoint.
    Sift,
    /// cv2.ORB_create's ORB (FAST-9, Harris ranking, 8 levels): 32 bytes a keypoint, from
    /// gpucv's own sampling pattern.
    Orb,
}

#[derive(Args)]
pub struct FeaturesArgs {
    /// Input image (colour is taken as Rec. 601 grey).
    input: PathBuf,
    /// Keypoint CSV output, `x,y,size,angle,response,octave` (default: stdout).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Descriptor CSV output: one row of values per keypoint, in the keypoints' order.
    #[arg(long)]
    descriptors: Option<PathBuf>,
    /// The detector and descriptor.
    #[arg(long, value_enum, default_value = "sift")]
    method: Method,
    /// Keep the strongest N keypoints (and those tied with the last); SIFT: 0 keeps all
    /// (the default), ORB: 500 by default.
    #[arg(long)]
    max: Option<usize>,
    /// SIFT: layers per octave (nOctaveLayers).
    #[arg(long, default_value_t = 3)]
    layers: u32,
    /// SIFT: contrast threshold (contrastThreshold).
    #[arg(long, default_value_t = 0.04)]
    contrast_threshold: f32,
    /// SIFT: edge threshold (edgeThreshold).
    #[arg(long, default_value_t = 10.0)]
    edge_threshold: f32,
    /// SIFT: blur of each octave's first image.
    #[arg(long, default_value_t = 1.6)]
    sigma: f32,
    /// SIFT: RootSIFT descriptors (L1-normalised, square-rooted).
    #[arg(long)]
    root_sift: bool,
    /// SIFT: describe these keypoints (a CSV as this command writes it, `x,y,size,angle,
    /// response,octave` with a header, from any detector) instead of detecting, as
    /// cv2.SIFT.compute; the keypoints are written back as read.
    #[arg(long)]
    keypoints: Option<PathBuf>,
}

/// The header of `gpucv features`'s keypoint CSV.
const KEYPOINT_HEADER: &str = "x,y,size,angle,response,octave";

/// Keypoints of a CSV as `gpucv features` writes it (a header, then
/// `x,y,size,angle,response,octave` a line); a bad line is an error naming it.
fn read_keypoints(path: &Path) -> Result<Vec<gpucv::features::KeyPoint>> {
    let text = std::fs::read_to_string(path).map_err(|e| gpucv::Error::Io {
        path: path.into(),
        message: e.to_string(),
    })?;
    let bad = |line: usize, why: &str| gpucv::Error::Io {
        path: path.into(),
        message: format!("line {line}: {why}"),
    };
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == KEYPOINT_HEADER => {}
        _ => return Err(bad(1, &format!("expected the header {KEYPOINT_HEADER}"))),
    }
    let mut out = Vec::new();
    for (i, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 6 {
            return Err(bad(i + 1, &format!("{} fields, expected 6", f.len())));
        }
        let num = |k: usize| -> Result<f32> {
            f[k].parse::<f32>()
                .map_err(|_| bad(i + 1, &format!("{:?} is not a number", f[k])))
        };
        out.push(gpucv::features::KeyPoint {
            x: num(0)?,
            y: num(1)?,
            size: num(2)?,
            angle: num(3)?,
            response: num(4)?,
            octave: f[5]
                .parse::<i32>()
                .map_err(|_| bad(i + 1, &format!("the octave {:?} is not an integer", f[5])))?,
        });
    }
    Ok(out)
}

impl FeaturesArgs {
    pub fn run(self) -> Result<()> {
        for o in [&self.output, &self.descriptors].into_iter().flatten() {
            check_output_any(&self.input, o)?;
            if let Some(k) = &self.keypoints {
                check_output_any(k, o)?;
            }
        }
        if self.keypoints.is_some() && self.max.is_some() {
            return Err(gpucv::Error::InvalidParameter {
                name: "--keypoints",
                message: "--max selects detected keypoints; --keypoints describes all it is given"
                    .into(),
            });
        }
        if self.keypoints.is_some() && matches!(self.method, Method::Orb) {
            return Err(gpucv::Error::InvalidParameter {
                name: "--keypoints",
                message: "--keypoints describes with SIFT (--method sift)".into(),
            });
        }
        let given = match &self.keypoints {
            Some(k) => Some(read_keypoints(k)?),
            None => None,
        };
        if let (Some(a), Some(b)) = (&self.output, &self.descriptors) {
            if a == b {
                return Err(gpucv::Error::InvalidParameter {
                    name: "--descriptors",
                    message: "the keypoints and the descriptors need two different files".into(),
                });
            }
        }
        let img = Planes::read(&self.input)?;
        let gpu = Gpu::new()?;
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
        let (keypoints, rows): (Vec<gpucv::features::KeyPoint>, Vec<String>) = match self.method {
            Method::Sift => {
                let params = gpucv::features::Sift {
                    nfeatures: self.max.unwrap_or(0),
                    n_octave_layers: self.layers,
                    contrast_threshold: self.contrast_threshold,
                    edge_threshold: self.edge_threshold,
                    sigma: self.sigma,
                    root_sift: self.root_sift,
                };
                let f = match given {
                    Some(keypoints) => {
                        let descriptors = gpu.sift_compute(&g, &keypoints, &params)?;
                        gpucv::features::SiftFeatures {
                            keypoints,
                            descriptors,
                        }
                    }
                    None => gpu.sift(&g, &params)?,
                };
                let rows = (0..f.keypoints.len())
                    .map(|i| row_of(f.descriptor(i).iter()))
                    .collect();
                (f.keypoints, rows)
            }
            Method::Orb => {
                let f = gpu.orb(
                    &g,
                    &gpucv::features::Orb {
                        nfeatures: self.max.unwrap_or(500),
                        ..Default::default()
                    },
                )?;
                let rows = (0..f.keypoints.len())
                    .map(|i| row_of(f.descriptor(i).iter()))
                    .collect();
                (f.keypoints, rows)
            }
        };
        let mut text = format!("{KEYPOINT_HEADER}\n");
        for k in &keypoints {
            text.push_str(&format!(
                "{},{},{},{},{},{}\n",
                k.x, k.y, k.size, k.angle, k.response, k.octave
            ));
        }
        if let Some(d) = &self.descriptors {
            let mut text = String::new();
            for r in &rows {
                text.push_str(r);
                text.push('\n');
            }
            gpucv::io::write_atomic(d, text.as_bytes())?;
        }
        match &self.output {
            Some(o) => gpucv::io::write_atomic(o, text.as_bytes()),
            None => {
                print!("{text}");
                Ok(())
            }
        }
    }
}

#[derive(Args)]
pub struct HomographyArgs {
    /// The first view (colour is taken as Rec. 601 grey).
    a: PathBuf,
    /// The second view.
    b: PathBuf,
    /// JSON output: {"H": [[...], [...], [...]], "inliers": N, "matches": M}.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The features matched.
    #[arg(long, value_enum, default_value = "sift")]
    method: Method,
    /// Lowe's ratio test: keep a match nearer than this times the second nearest.
    #[arg(long, default_value_t = 0.75)]
    ratio: f32,
    /// RANSAC's reprojection threshold, pixels of the second view.
    #[arg(long, default_value_t = 3.0)]
    threshold: f64,
    /// LO-RANSAC (cv2's USAC_DEFAULT): each new best model locally optimised; more accurate
    /// under noise than plain RANSAC (cv2.RANSAC, the default).
    #[arg(long, conflicts_with = "magsac")]
    lo: bool,
    /// MAGSAC++ (cv2's USAC_MAGSAC): models ranked by a loss marginalised over noise scales,
    /// each new best polished by weighted least squares; the most accurate under noise.
    #[arg(long)]
    magsac: bool,
    /// Fewer inliers than this and the views are taken as unrelated (exit 1).
    #[arg(long, default_value_t = 10)]
    min_inliers: usize,
}

impl HomographyArgs {
    pub fn run(self) -> Result<()> {
        let (gpu, ga, gb) = two_views(&self.a, &self.b, self.output.as_deref())?;
        let ransac = gpucv::geometry::Ransac {
            threshold: self.threshold,
            local_optimization: self.lo,
            magsac: self.magsac,
            ..Default::default()
        };
        let params = relate_params(self.method, self.ratio, ransac, self.min_inliers);
        let rel = gpu.relate_views(&ga, &gb, &params)?;
        report_model(
            "H",
            &rel.h,
            rel.inlier_count(),
            rel.matches.len(),
            self.output.as_deref(),
        )
    }
}

/// Both views read and uploaded as grey (after the output is checked against them).
fn two_views(
    a: &std::path::Path,
    b: &std::path::Path,
    output: Option<&std::path::Path>,
) -> Result<(Gpu, GpuImage<Gray>, GpuImage<Gray>)> {
    if let Some(o) = output {
        check_output_any(a, o)?;
        check_output_any(b, o)?;
    }
    let (a, b) = (Planes::read(a)?, Planes::read(b)?);
    let gpu = Gpu::new()?;
    let ga = GpuImage::<Gray>::from_slice(&gpu, a.width, a.height, &a.luma())?;
    let gb = GpuImage::<Gray>::from_slice(&gpu, b.width, b.height, &b.luma())?;
    Ok((gpu, ga, gb))
}

fn relate_params(
    method: Method,
    ratio: f32,
    ransac: gpucv::geometry::Ransac,
    min_inliers: usize,
) -> gpucv::features::Relate {
    gpucv::features::Relate {
        detector: match method {
            Method::Sift => gpucv::features::Detector::Sift(Default::default()),
            Method::Orb => gpucv::features::Detector::Orb(Default::default()),
        },
        ratio,
        ransac,
        min_inliers,
    }
}

/// A fitted matrix as three lines and `inliers N`, and as JSON `{name: .., "inliers",
/// "matches"}` where asked (written whole or not at all).
fn report_model(
    name: &str,
    m: &[[f64; 3]; 3],
    inliers: usize,
    matches: usize,
    output: Option<&std::path::Path>,
) -> Result<()> {
    for row in m {
        println!("{} {} {}", row[0], row[1], row[2]);
    }
    println!("inliers {inliers}");
    if let Some(o) = output {
        let json = serde_json::json!({
            name: m,
            "inliers": inliers,
            "matches": matches,
        });
        let text =
            serde_json::to_string_pretty(&json).map_err(|e| gpucv::Error::InvalidParameter {
                name: "output",
                message: e.to_string(),
            })?;
        gpucv::io::write_atomic(o, text.as_bytes())?;
    }
    Ok(())
}

#[derive(Args)]
pub struct FundamentalArgs {
    /// The first view.
    a: PathBuf,
    /// The second view.
    b: PathBuf,
    /// JSON output: {"F": [[...], [...], [...]], "inliers": N, "matches": M}.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The features matched.
    #[arg(long, value_enum, default_value = "sift")]
    method: Method,
    /// Lowe's ratio test: keep a match nearer than this times the second nearest.
    #[arg(long, default_value_t = 0.75)]
    ratio: f32,
    /// RANSAC's threshold: the largest distance of a point to its epipolar line, pixels.
    #[arg(long, default_value_t = 3.0)]
    threshold: f64,
    /// RANSAC's confidence, as cv2.findFundamentalMat's.
    #[arg(long, default_value_t = 0.99)]
    confidence: f64,
    /// LO-RANSAC (cv2's USAC_DEFAULT): each new best model locally optimised; more accurate
    /// under noise than plain RANSAC (cv2.FM_RANSAC, the default).
    #[arg(long, conflicts_with = "magsac")]
    lo: bool,
    /// MAGSAC++ (cv2's USAC_MAGSAC): models ranked by a loss marginalised over noise scales,
    /// each new best polished by weighted least squares; the most accurate under noise.
    #[arg(long)]
    magsac: bool,
    /// Fewer inliers than this (8 at least) and the views are taken as unrelated (exit 1).
    #[arg(long, default_value_t = 15)]
    min_inliers: usize,
}

impl FundamentalArgs {
    pub fn run(self) -> Result<()> {
        let (gpu, ga, gb) = two_views(&self.a, &self.b, self.output.as_deref())?;
        let ransac = gpucv::geometry::Ransac {
            threshold: self.threshold,
            confidence: self.confidence,
            local_optimization: self.lo,
            magsac: self.magsac,
            ..gpucv::geometry::Ransac::fundamental()
        };
        let params = relate_params(self.method, self.ratio, ransac, self.min_inliers);
        let rel = gpu.relate_views_epipolar(&ga, &gb, &params)?;
        let inliers = rel.inliers.iter().filter(|&&i| i).count();
        report_model(
            "F",
            &rel.f,
            inliers,
            rel.matches.len(),
            self.output.as_deref(),
        )
    }
}

/// One descriptor as a CSV row.
fn row_of<T: ToString>(values: impl Iterator<Item = T>) -> String {
    values.map(|v| v.to_string()).collect::<Vec<_>>().join(",")
}
