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
