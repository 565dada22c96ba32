//! `gpucv kmeans`: colour quantisation by k-means (cv2.kmeans on the pixels);
//! `gpucv components`: connected components (cv2.connectedComponentsWithStats);
//! `gpucv meanshift`: mean-shift filtering (cv2.pyrMeanShiftFiltering) and segmentation.

use std::path::PathBuf;

use clap::Args;
use gpucv::cluster::{KMeans, KMeansInit, MeanShift};
use gpucv::io::Depth;
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::files::{check_output, check_output_any, Planes};

#[derive(Args)]
pub struct KmeansArgs {
    /// Input image (colour pixels are clustered as cv2 reads them: B, G, R; grey as one value).
    input: PathBuf,
    /// Clusters.
    #[arg(short, long)]
    k: u32,
    /// Attempts from different initial centres; the most compact wins.
    #[arg(long, default_value_t = 3)]
    attempts: u32,
    /// Most iterations an attempt takes (OpenCV keeps it within 2..=100).
    #[arg(long, default_value_t = 10)]
    max_iter: u32,
    /// Stop when no centre moves farther than this (0..255 scale).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    epsilon: f64,
    /// The generator's seed, as cv2.setRNGSeed (0: OpenCV's default state).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Initial centres uniformly in the colour box (cv2.KMEANS_RANDOM_CENTERS) instead of
    /// k-means++.
    #[arg(long)]
    random_centres: bool,
    /// The quantised image: every pixel its cluster's centre.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the label map (a grey image of cluster numbers 0, 1, ...).
    #[arg(long)]
    labels: Option<PathBuf>,
}

impl KmeansArgs {
    pub fn run(self) -> Result<()> {
        check_output(&self.input, &self.output)?;
        if let Some(l) = &self.labels {
            check_output(&self.input, l)?;
            check_output_any(&self.output, l)?;
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "--epsilon",
                message: format!("--epsilon must be 0 or more, got {}", self.epsilon),
            });
        }
        let img = Planes::read(&self.input)?;
        let n = (img.width * img.height) as usize;
        // cv2's order: B, G, R.
        let planes: Vec<&Vec<f32>> = match img.planes.as_slice() {
            [r, g, b] => vec![b, g, r],
            p => vec![&p[0]],
        };
        let dims = planes.len();
        let data: Vec<f32> = (0..n)
            .flat_map(|i| planes.iter().map(move |p| p[i]))
            .collect();
        let gpu = Gpu::new()?;
        let params = KMeans {
            k: self.k,
            max_iter: Some(self.max_iter),
            epsilon: Some(self.epsilon),
            attempts: self.attempts,
            init: if self.random_centres {
                KMeansInit::Random
            } else {
                KMeansInit::PlusPlus
            },
            seed: self.seed,
        };
        let found = gpu.kmeans(&data, dims, &params)?;
        let plane = |d: usize| -> Vec<f32> {
            found
                .labels
                .iter()
                .map(|&l| found.centres[l as usize * dims + d])
                .collect()
        };
        let planes_out = if dims == 3 {
            vec![plane(2), plane(1), plane(0)]
        } else {
            vec![plane(0)]
        };
        Planes {
            width: img.width,
            height: img.height,
            planes: planes_out,
            alpha: img.alpha.clone(),
            depth: Depth::U8,
        }
        .write(&self.output)?;
        if let Some(path) = &self.labels {
            // Fewer than 256 clusters (the kernel's room): one byte a label.
            Planes {
                width: img.width,
                height: img.height,
                planes: vec![found.labels.iter().map(|&l| l as f32).collect()],
                alpha: None,
                depth: Depth::U8,
            }
            .write(path)?;
        }
        println!("compactness {}", found.compactness);
        Ok(())
    }
}

#[derive(Args)]
pub struct ComponentsArgs {
    /// Input image: non-zero pixels are the foreground (colour is taken as Rec. 601 grey).
    input: PathBuf,
    /// The label map: 0 the background, the components 1, 2, ... in the raster order of
    /// their first pixel (16-bit PNG, or PFM past 65,535 labels).
    #[arg(short, long)]
    output: PathBuf,
    /// 4 or 8.
    #[arg(long, default_value_t = 8)]
    connectivity: u32,
    /// Also write each label's statistics as CSV: label,left,top,width,height,area,cx,cy.
    #[arg(long)]
    stats: Option<PathBuf>,
}

impl ComponentsArgs {
    pub fn run(self) -> Result<()> {
        check_output_any(&self.input, &self.output)?;
        if let Some(s) = &self.stats {
            check_output_any(&self.input, s)?;
            check_output_any(&self.output, s)?;
        }
        let img = Planes::read(&self.input)?;
        let gpu = Gpu::new()?;
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
        let found = gpu.connected_components(&g, self.connectivity)?;
        write_labels(
            &self.output,
            img.width,
            img.height,
            &found.labels,
            "--output",
        )?;
        if let Some(path) = &self.stats {
            let mut text = String::from("label,left,top,width,height,area,cx,cy\n");
            for (l, (s, c)) in found.stats.iter().zip(&found.centroids).enumerate() {
                text += &format!(
                    "{l},{},{},{},{},{},{},{}\n",
                    s.left, s.top, s.width, s.height, s.area, c[0], c[1]
                );
            }
            gpucv::io::write_atomic(path, text.as_bytes())?;
        }
        println!("components {}", found.count - 1);
        Ok(())
    }
}

#[derive(Args)]
pub struct MeanshiftArgs {
    /// Input colour image (8-bit; cv2.pyrMeanShiftFiltering takes three channels).
    input: PathBuf,
    /// The spatial window's radius.
    #[arg(long)]
    sp: f64,
    /// The colour window's radius.
    #[arg(long)]
    sr: f64,
    /// Pyramid levels above the image (0 to 8).
    #[arg(long, default_value_t = 1)]
    max_level: u32,
    /// Most mean-shift steps a pixel takes (1..=100).
    #[arg(long, default_value_t = 5)]
    max_iter: u32,
    /// Stop when a step's |dx| + |dy| + squared colour change is at most this.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    epsilon: f64,
    /// The filtered ("posterised") image.
    #[arg(short, long)]
    output: PathBuf,
    /// Also segment the filtered image: regions whose neighbouring colours differ by at most
    /// --tolerance in every channel (4-connected), as a label map (16-bit PNG, or PFM past
    /// 65,535 labels; labels from 1 in raster order); prints `segments N`.
    #[arg(long)]
    labels: Option<PathBuf>,
    /// The segments' colour tolerance.
    #[arg(long, default_value_t = 1)]
    tolerance: u32,
}

impl MeanshiftArgs {
    pub fn run(self) -> Result<()> {
        check_output(&self.input, &self.output)?;
        if let Some(l) = &self.labels {
            check_output_any(&self.input, l)?;
            check_output_any(&self.output, l)?;
        }
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "--epsilon",
                message: format!("--epsilon must be 0 or more, got {}", self.epsilon),
            });
        }
        if !(1..=100).contains(&self.max_iter) {
            return Err(Error::InvalidParameter {
                name: "--max-iter",
                message: format!("--max-iter takes 1 to 100, got {}", self.max_iter),
            });
        }
        let img = Planes::read(&self.input)?;
        if img.planes.len() != 3 {
            return Err(Error::InvalidParameter {
                name: "input",
                message: format!(
                    "mean shift takes a colour image; {} is grey",
                    self.input.display()
                ),
            });
        }
        let byte = |v: f32| v.round().clamp(0.0, 255.0) as u8;
        let n = (img.width * img.height) as usize;
        let px: Vec<[u8; 4]> = (0..n)
            .map(|i| {
                [
                    byte(img.planes[0][i]),
                    byte(img.planes[1][i]),
                    byte(img.planes[2][i]),
                    255,
                ]
            })
            .collect();
        let gpu = Gpu::new()?;
        let src = GpuImage::<gpucv::Rgba8>::from_slice(&gpu, img.width, img.height, &px)?;
        let params = MeanShift {
            max_level: self.max_level,
            max_iter: Some(self.max_iter),
            epsilon: Some(self.epsilon),
            ..MeanShift::new(self.sp, self.sr)
        };
        let mut rec = gpu.recorder();
        let filtered = rec.mean_shift(&src, &params)?;
        rec.submit()?;
        let out = filtered.download(&gpu)?;
        let plane = |c: usize| out.iter().map(|p| f32::from(p[c])).collect();
        Planes {
            width: img.width,
            height: img.height,
            planes: vec![plane(0), plane(1), plane(2)],
            alpha: img.alpha.clone(),
            depth: Depth::U8,
        }
        .write(&self.output)?;
        if let Some(path) = &self.labels {
            let found = gpu.mean_shift_segments(&filtered, self.tolerance, 4)?;
            write_labels(path, img.width, img.height, &found.labels, "--labels")?;
            println!("segments {}", found.count - 1);
        }
        Ok(())
    }
}

/// A label map as a 16-bit PNG (labels up to 65,535) or a PFM.
fn write_labels(
    path: &std::path::Path,
    w: u32,
    h: u32,
    labels: &[u32],
    flag: &'static str,
) -> Result<()> {
    let pfm = crate::files::is_pfm(path);
    let most = labels.iter().copied().max().unwrap_or(0);
    if most > 65535 && !pfm {
        return Err(Error::InvalidParameter {
            name: flag,
            message: format!("{most} labels do not fit a 16-bit PNG: write a .pfm"),
        });
    }
    // 16-bit files hold v * 65535 / 255 of the 0..255 scale.
    let scale = if pfm { 1.0 } else { 255.0 / 65535.0 };
    Planes {
        width: w,
        height: h,
        planes: vec![labels.iter().map(|&l| l as f32 * scale).collect()],
        alpha: None,
        depth: if pfm { Depth::F32 } else { Depth::U16 },
    }
    .write(path)
}
