//! `gpucv canny`: Canny edges of an image's grey levels.

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::io::Depth;
use gpucv::{Gpu, GpuImage, Gray, Result};

use crate::files::{check_output, Planes};

#[derive(Args)]
pub struct CannyArgs {
    /// Input image (8-bit levels; floats are rounded and saturated to 0..255).
    input: PathBuf,
    /// Output edge map.
    #[arg(short, long)]
    output: PathBuf,
    /// Lower hysteresis threshold (gradient magnitude on the 8-bit scale).
    #[arg(long, allow_negative_numbers = true)]
    low: f64,
    /// Upper hysteresis threshold (not below --low).
    #[arg(long, allow_negative_numbers = true)]
    high: f64,
    /// L2 gradient magnitude (OpenCV's L2gradient=True).
    #[arg(long)]
    l2: bool,
    /// Sobel aperture: 3, 5 or 7.
    #[arg(long, default_value_t = 3)]
    ksize: u32,
    /// Gaussian pre-blur sigma in pixels (none by default, as cv2.Canny).
    #[arg(long, allow_negative_numbers = true)]
    blur: Option<f32>,
}

impl CannyArgs {
    pub fn run(self) -> Result<()> {
        canny(
            &self.input,
            &self.output,
            &gpucv::edges::Canny {
                low: self.low,
                high: self.high,
                aperture: self.ksize,
                l2: self.l2,
                blur: self.blur,
            },
        )
    }
}

/// `gpucv canny`: the 0/255 edge map of the image's grey levels (Rec. 601 for colour).
fn canny(input: &Path, output: &Path, params: &gpucv::edges::Canny) -> Result<()> {
    check_output(input, output)?;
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
        depth: Depth::U8,
    }
    .write(output)
}
