//! `gpucv kmeans`: colour quantisation by k-means (cv2.kmeans on the pixels);
//! `gpucv components`: connected components (cv2.connectedComponentsWithStats).

use std::path::PathBuf;

use clap::Args;
use gpucv::cluster::{KMeans, KMeansInit};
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
        let pfm = crate::files::is_pfm(&self.output);
        if found.count > 65536 && !pfm {
            return Err(Error::InvalidParameter {
                name: "--output",
                message: format!(
                    "{} labels do not fit a 16-bit PNG: write a .pfm",
                    found.count
                ),
            });
        }
        // 16-bit files hold v * 65535 / 255 of the 0..255 scale.
        let scale = if pfm { 1.0 } else { 255.0 / 65535.0 };
        Planes {
            width: img.width,
            height: img.height,
            planes: vec![found.labels.iter().map(|&l| l as f32 * scale).collect()],
            alpha: None,
            depth: if pfm { Depth::F32 } else { Depth::U16 },
        }
        .write(&self.output)?;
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
