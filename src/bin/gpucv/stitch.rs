//! `gpucv stitch`: a panorama (planar, cylindrical or spherical) from overlapping views.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use gpucv::io::{self, HostImage};
use gpucv::stitch::{Blend, Stitch, Warp};
use gpucv::{Error, Gpu, GpuImage, Result, Rgba};

use crate::files::check_output_any;

/// How the warped views are combined.
#[derive(Clone, Copy, ValueEnum)]
pub enum BlendMode {
    /// Laplacian pyramids summed under Voronoi seam masks (5 bands).
    Multiband,
    /// The views averaged under their centre weights.
    Feather,
}

/// The surface the views are projected on.
#[derive(Clone, Copy, ValueEnum)]
pub enum WarpMode {
    /// The reference view's plane (homographies).
    Plane,
    /// A cylinder: the views as one camera turning (focal and rotations from the
    /// homographies), for wide horizontal sweeps.
    Cylinder,
    /// A sphere, for sweeps in both directions.
    Sphere,
}

#[derive(Args)]
pub struct StitchArgs {
    /// The views, two or more, overlapping in any order.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// The panorama (PNG keeps the transparent outside; formats without alpha get black).
    #[arg(short, long)]
    output: PathBuf,
    /// The projection surface.
    #[arg(long, value_enum, default_value = "plane")]
    warp: WarpMode,
    /// How overlapping views are combined.
    #[arg(long, value_enum, default_value = "multiband")]
    blend: BlendMode,
    /// Skip the exposure compensation (gains per view).
    #[arg(long)]
    no_exposure: bool,
    /// Skip the wave correction of a cylinder or sphere (the horizon straightened).
    #[arg(long)]
    no_wave_correct: bool,
    /// Fewer RANSAC inliers than this and two views are taken as unrelated.
    #[arg(long, default_value_t = 10)]
    min_inliers: usize,
    /// OpenCV's panoConfidenceThresh: two views are related where their inliers exceed this
    /// times 8 + 0.3 matches.
    #[arg(long, default_value_t = 1.0)]
    confidence: f64,
    /// The features matched between views.
    #[arg(long, value_enum, default_value = "sift")]
    method: crate::features::Method,
}

impl StitchArgs {
    pub fn run(self) -> Result<()> {
        if self.inputs.len() < 2 {
            return Err(Error::InvalidParameter {
                name: "inputs",
                message: format!(
                    "stitching needs at least two images, got {}",
                    self.inputs.len()
                ),
            });
        }
        for i in &self.inputs {
            check_output_any(i, &self.output)?;
        }
        let gpu = Gpu::new()?;
        let mut views = Vec::with_capacity(self.inputs.len());
        for path in &self.inputs {
            let (w, h, px): (u32, u32, Vec<[f32; 4]>) = match io::read_image(path)? {
                HostImage::Gray {
                    width,
                    height,
                    data,
                } => (
                    width,
                    height,
                    data.iter().map(|&v| [v, v, v, 255.0]).collect(),
                ),
                HostImage::Rgba {
                    width,
                    height,
                    data,
                    // Views are taken as opaque: stitching uses alpha as coverage.
                } => (
                    width,
                    height,
                    data.iter().map(|p| [p[0], p[1], p[2], 255.0]).collect(),
                ),
            };
            views.push(GpuImage::<Rgba>::from_slice(&gpu, w, h, &px)?);
        }
        let params = Stitch {
            warp: match self.warp {
                WarpMode::Plane => Warp::Plane,
                WarpMode::Cylinder => Warp::Cylinder,
                WarpMode::Sphere => Warp::Sphere,
            },
            relate: gpucv::features::Relate {
                detector: match self.method {
                    crate::features::Method::Sift => {
                        gpucv::features::Detector::Sift(Default::default())
                    }
                    crate::features::Method::Orb => {
                        gpucv::features::Detector::Orb(Default::default())
                    }
                },
                min_inliers: self.min_inliers,
                ..Default::default()
            },
            blend: match self.blend {
                BlendMode::Multiband => Blend::MultiBand { bands: 5 },
                BlendMode::Feather => Blend::Feather,
            },
            exposure: !self.no_exposure,
            wave_correct: !self.no_wave_correct,
            confidence: self.confidence,
        };
        let pano = gpu.stitch(&views, &params).map_err(|e| match e {
            // Name the files rather than their positions.
            Error::NoOverlap { views, detail } => {
                let names: Vec<String> = views
                    .iter()
                    .map(|&v| self.inputs[v].display().to_string())
                    .collect();
                Error::InvalidParameter {
                    name: "inputs",
                    message: format!(
                        "{} overlap(s) none of the others: {detail}",
                        names.join(", ")
                    ),
                }
            }
            e => e,
        })?;
        let (w, h) = (pano.image.width(), pano.image.height());
        let data = pano.image.download(&gpu)?;
        io::write_image(
            &self.output,
            &HostImage::Rgba {
                width: w,
                height: h,
                data,
            },
        )?;
        let turn = if pano.full_turn { ", a full turn," } else { "" };
        let surface = match (self.warp, pano.focal) {
            (WarpMode::Cylinder, Some(f)) => {
                format!("on a cylinder (focal {f:.1} px{turn}) about")
            }
            (WarpMode::Sphere, Some(f)) => format!("on a sphere (focal {f:.1} px{turn}) about"),
            _ => "in the plane of".to_string(),
        };
        eprintln!(
            "{w}x{h} panorama {surface} view {} ({}), gains {}",
            pano.reference + 1,
            self.inputs[pano.reference].display(),
            pano.gains
                .iter()
                .map(|g| format!("{g:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        Ok(())
    }
}
