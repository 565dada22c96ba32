//! The viewer's pipelines: each records gpucv operations on the current frame(s) into one
//! submission and returns its stages (intermediate and final images, kept on the GPU) with
//! the GPU time of every operation. Adding a kernel family to the viewer is one variant of
//! [`Pipeline`], its parameters in [`Params`] (and their sliders in `app.rs`), and one arm of
//! [`run`].

use gpucv::edges::Canny;
use gpucv::flow::{DenseParams, DisPreset, LkParams};

/// The DIS presets by the viewer's index, as the saved parameters name them.
const PRESET_NAMES: [&str; 3] = ["ultrafast", "fast", "medium"];
/// The stitching surfaces by the viewer's index.
const WARP_NAMES: [&str; 3] = ["plane", "cylinder", "sphere"];
use gpucv::matching::{MatchMethod, Template};
use gpucv::stereo::StereoParams;
use gpucv::{Border, Gpu, GpuImage, Gray, Result, Rgba, Rgba8};

/// One pipeline of the viewer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pipeline {
    Blur,
    Median,
    Bilateral,
    Spectrum,
    Hybrid,
    Pyramid,
    Sobel,
    Canny,
    Match,
    Stereo,
    Tracks,
    DenseFlow,
    Stitch,
}

impl Pipeline {
    /// Every pipeline, in menu order.
    pub const ALL: [Pipeline; 13] = [
        Pipeline::Blur,
        Pipeline::Median,
        Pipeline::Bilateral,
        Pipeline::Spectrum,
        Pipeline::Hybrid,
        Pipeline::Pyramid,
        Pipeline::Sobel,
        Pipeline::Canny,
        Pipeline::Match,
        Pipeline::Stereo,
        Pipeline::Tracks,
        Pipeline::DenseFlow,
        Pipeline::Stitch,
    ];

    /// The name in the menu (and on the command line, lower case).
    pub fn name(self) -> &'static str {
        match self {
            Pipeline::Blur => "Gaussian blur",
            Pipeline::Median => "Median",
            Pipeline::Bilateral => "Bilateral",
            Pipeline::Spectrum => "FFT spectrum",
            Pipeline::Hybrid => "Hybrid image",
            Pipeline::Pyramid => "Pyramid",
            Pipeline::Sobel => "Sobel",
            Pipeline::Canny => "Canny",
            Pipeline::Match => "Template matching",
            Pipeline::Stereo => "Stereo disparity",
            Pipeline::Tracks => "Sparse LK tracks",
            Pipeline::DenseFlow => "Dense flow",
            Pipeline::Stitch => "Stitching",
        }
    }

    /// Parses a name: the menu name or its first word, any case.
    pub fn parse(s: &str) -> Option<Pipeline> {
        let s = s.to_ascii_lowercase();
        Pipeline::ALL.into_iter().find(|p| {
            let n = p.name().to_ascii_lowercase();
            n == s || n.split_whitespace().next() == Some(s.as_str()) || n.replace(' ', "-") == s
        })
    }

    /// Whether it needs two views (a stereo pair, or two frames of a sequence).
    pub fn needs_two(self) -> bool {
        matches!(
            self,
            Pipeline::Stereo
                | Pipeline::Tracks
                | Pipeline::DenseFlow
                | Pipeline::Hybrid
                | Pipeline::Stitch
        )
    }
}

/// The parameters of every pipeline (what the sliders change).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub blur_sigma: f32,
    pub median_ksize: u32,
    pub bilateral_d: u32,
    pub bilateral_sigma_color: f32,
    pub bilateral_sigma_space: f32,
    pub spectrum_gain: f32,
    pub hybrid_low: f32,
    pub hybrid_high: f32,
    pub pyramid_level: u32,
    pub sobel_gain: f32,
    pub canny_low: f32,
    pub canny_high: f32,
    pub canny_l2: bool,
    pub match_size: u32,
    pub stereo_disparities: u32,
    pub stereo_p1: u32,
    pub stereo_p2: u32,
    /// The strict sparse disparity (`StereoParams::sparse`: holes left invalid) instead of
    /// the dense default.
    pub stereo_sparse: bool,
    /// Focal length times baseline, for the depth under the cursor (Z = fB / d).
    pub stereo_fb: f32,
    pub tracks_max: u32,
    /// Dense flow by dense inverse search (else dense Lucas-Kanade), with the DIS preset
    /// (0 ultrafast, 1 fast, 2 medium).
    pub flow_dis: bool,
    pub flow_preset: u32,
    pub flow_levels: u32,
    pub flow_win: u32,
    pub flow_iters: u32,
    pub flow_max_radius: f32,
    /// The stitching surface (0 plane, 1 cylinder, 2 sphere) and blend.
    pub stitch_warp: u32,
    pub stitch_multiband: bool,
    pub stitch_exposure: bool,
}

impl Params {
    /// The parameters as a JSON object, one field each (what "Save" writes beside the image).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "blur_sigma": self.blur_sigma,
            "median_ksize": self.median_ksize,
            "bilateral_d": self.bilateral_d,
            "bilateral_sigma_color": self.bilateral_sigma_color,
            "bilateral_sigma_space": self.bilateral_sigma_space,
            "spectrum_gain": self.spectrum_gain,
            "hybrid_low": self.hybrid_low,
            "hybrid_high": self.hybrid_high,
            "pyramid_level": self.pyramid_level,
            "sobel_gain": self.sobel_gain,
            "canny_low": self.canny_low,
            "canny_high": self.canny_high,
            "canny_l2": self.canny_l2,
            "match_size": self.match_size,
            "stereo_disparities": self.stereo_disparities,
            "stereo_p1": self.stereo_p1,
            "stereo_p2": self.stereo_p2,
            "stereo_sparse": self.stereo_sparse,
            "stereo_fb": self.stereo_fb,
            "tracks_max": self.tracks_max,
            "flow_method": if self.flow_dis { "dis" } else { "lk" },
            "flow_preset": PRESET_NAMES[self.flow_preset.min(2) as usize],
            "flow_levels": self.flow_levels,
            "flow_win": self.flow_win,
            "flow_iters": self.flow_iters,
            "flow_max_radius": self.flow_max_radius,
            "stitch_warp": WARP_NAMES[self.stitch_warp.min(2) as usize],
            "stitch_blend": if self.stitch_multiband { "multiband" } else { "feather" },
            "stitch_exposure": self.stitch_exposure,
        })
    }
}

impl Default for Params {
    fn default() -> Self {
        Params {
            blur_sigma: 2.0,
            median_ksize: 5,
            bilateral_d: 5,
            bilateral_sigma_color: 30.0,
            bilateral_sigma_space: 3.0,
            spectrum_gain: 20.0,
            hybrid_low: 6.0,
            hybrid_high: 3.0,
            pyramid_level: 2,
            sobel_gain: 1.0,
            canny_low: 50.0,
            canny_high: 150.0,
            canny_l2: true,
            match_size: 32,
            stereo_disparities: 64,
            stereo_p1: 10,
            stereo_p2: 120,
            stereo_sparse: false,
            stereo_fb: 1000.0,
            tracks_max: 300,
            flow_dis: true,
            flow_preset: 2,
            flow_levels: 3,
            flow_win: 15,
            flow_iters: 10,
            flow_max_radius: 4.0,
            stitch_warp: 0,
            stitch_multiband: true,
            stitch_exposure: true,
        }
    }
}

/// A loaded view: its GPU copies (colour on the 0..255 scale, grey) and its grey values on
/// the host (for templates and the value under the cursor of the input).
pub struct Frame {
    pub name: String,
    pub rgba: GpuImage<Rgba>,
    pub gray: GpuImage<Gray>,
    pub gray_host: Vec<f32>,
}

impl Frame {
    pub fn size(&self) -> (u32, u32) {
        (self.gray.width(), self.gray.height())
    }
}

/// What a stage's values mean, for the readout under the cursor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Meaning {
    Intensity,
    EdgeStrength,
    Score,
    /// Disparity in pixels; depth = fb / d.
    Disparity {
        fb: f32,
    },
    /// Flow vectors (u, v) in the stage's raw image, with dense LK's confidence third.
    Flow {
        confidence: bool,
    },
}

/// The image of a stage, as shown.
pub enum StageImage {
    Gray {
        img: GpuImage<Gray>,
        scale: f32,
        offset: f32,
    },
    Rgba {
        img: GpuImage<Rgba>,
        scale: f32,
    },
    Rgba8(GpuImage<Rgba8>),
}

/// One stage of a pipeline's result.
pub struct Stage {
    pub name: &'static str,
    pub image: StageImage,
    /// The values the readout reports (grey values, or flow (u, v, ..) for flow stages).
    pub values: Values,
    pub meaning: Meaning,
}

/// The raw values behind a stage, on the GPU.
pub enum Values {
    Gray(GpuImage<Gray>),
    Rgba(GpuImage<Rgba>),
}

/// A pipeline's result.
pub struct Output {
    pub stages: Vec<Stage>,
    /// GPU time per operation (label, ms), in recording order; empty where the device has
    /// no timestamps ([`gpucv::Gpu::has_timestamps`]).
    pub timings: Vec<(String, f64)>,
    /// Wall-clock milliseconds from the start of the recording to the results on the GPU
    /// (recording, pipeline compilation on first use, submission and the work itself).
    pub wall_ms: f64,
}

impl Output {
    /// The time the viewer shows: the GPU time of the operations, or the wall-clock time of
    /// the run where there are no timestamps; and which of the two it is.
    pub fn shown_ms(&self) -> (f64, &'static str) {
        if self.timings.is_empty() {
            (self.wall_ms, "wall")
        } else {
            (self.timings.iter().map(|t| t.1).sum(), "GPU")
        }
    }
}

fn gray_stage(
    name: &'static str,
    img: GpuImage<Gray>,
    scale: f32,
    offset: f32,
    meaning: Meaning,
) -> Stage {
    Stage {
        name,
        values: Values::Gray(img.clone()),
        image: StageImage::Gray { img, scale, offset },
        meaning,
    }
}

/// A stereo calibration for unrectified pairs: the rig and its rectification.
pub struct Rectify {
    pub rig: gpucv::geometry::StereoRig,
    pub rect: gpucv::geometry::Rectification,
}

/// Runs `pipeline` on `frames` (the current view, and the next one or the right view when it
/// needs two): one submission. With `rectify`, stereo pairs are rectified first.
pub fn run(
    gpu: &Gpu,
    pipeline: Pipeline,
    p: &Params,
    a: &Frame,
    b: Option<&Frame>,
    rectify: Option<&Rectify>,
) -> Result<Output> {
    let start = std::time::Instant::now();
    let mut rec = gpu.recorder();
    let border = Border::Reflect101;
    let mut stages = Vec::new();
    let mut stitch_timings: Vec<(String, f64)> = Vec::new();
    let two = || {
        b.ok_or_else(|| gpucv::Error::InvalidParameter {
            name: "input",
            message: format!(
                "{} needs two views: open a stereo pair or a sequence",
                pipeline.name()
            ),
        })
    };
    match pipeline {
        Pipeline::Blur => {
            let out = rec.gaussian_blur(&a.rgba, 0, p.blur_sigma, border)?;
            stages.push(Stage {
                name: "blurred",
                values: Values::Rgba(out.clone()),
                image: StageImage::Rgba {
                    img: out,
                    scale: 1.0,
                },
                meaning: Meaning::Intensity,
            });
        }
        Pipeline::Median => {
            let out = rec.median_blur(&a.rgba, p.median_ksize)?;
            stages.push(Stage {
                name: "median",
                values: Values::Rgba(out.clone()),
                image: StageImage::Rgba {
                    img: out,
                    scale: 1.0,
                },
                meaning: Meaning::Intensity,
            });
        }
        Pipeline::Bilateral => {
            let out = rec.bilateral_filter(
                &a.rgba,
                p.bilateral_d as i32,
                p.bilateral_sigma_color,
                p.bilateral_sigma_space,
                border,
            )?;
            stages.push(Stage {
                name: "bilateral",
                values: Values::Rgba(out.clone()),
                image: StageImage::Rgba {
                    img: out,
                    scale: 1.0,
                },
                meaning: Meaning::Intensity,
            });
        }
        Pipeline::Spectrum => {
            let mag = rec.log_spectrum(&a.gray)?;
            let phase = rec.phase_spectrum(&a.gray)?;
            stages.push(gray_stage(
                "log magnitude",
                mag,
                p.spectrum_gain,
                0.0,
                Meaning::Intensity,
            ));
            stages.push(gray_stage(
                "phase",
                phase,
                255.0 / (2.0 * std::f32::consts::PI),
                127.5,
                Meaning::Intensity,
            ));
        }
        Pipeline::Hybrid => {
            let b = two()?;
            let out = rec.hybrid_image(
                &a.gray,
                &b.gray,
                f64::from(p.hybrid_low),
                f64::from(p.hybrid_high),
            )?;
            stages.push(gray_stage("hybrid", out, 1.0, 0.0, Meaning::Intensity));
        }
        Pipeline::Pyramid => {
            let levels = rec.gaussian_pyramid(&a.rgba, p.pyramid_level + 1, border)?;
            for (k, l) in levels.into_iter().enumerate().skip(1) {
                stages.push(Stage {
                    name: [
                        "level 0", "level 1", "level 2", "level 3", "level 4", "level 5", "level 6",
                    ][k.min(6)],
                    values: Values::Rgba(l.clone()),
                    image: StageImage::Rgba { img: l, scale: 1.0 },
                    meaning: Meaning::Intensity,
                });
            }
            // The last level first: it is what the slider picks.
            stages.reverse();
        }
        Pipeline::Sobel => {
            let dx = rec.sobel(&a.gray, 1, 0, 3, 1.0, border)?;
            let dy = rec.sobel(&a.gray, 0, 1, 3, 1.0, border)?;
            let mag = rec.gradient_magnitude(&dx, &dy, gpucv::derivative::Norm::L2)?;
            stages.push(gray_stage(
                "magnitude",
                mag,
                p.sobel_gain * 0.25,
                0.0,
                Meaning::EdgeStrength,
            ));
            stages.push(gray_stage(
                "dx",
                dx,
                p.sobel_gain * 0.25,
                127.5,
                Meaning::EdgeStrength,
            ));
            stages.push(gray_stage(
                "dy",
                dy,
                p.sobel_gain * 0.25,
                127.5,
                Meaning::EdgeStrength,
            ));
        }
        Pipeline::Canny => {
            let low = p.canny_low.min(p.canny_high);
            let edges = rec.canny(
                &a.gray,
                &Canny::new(f64::from(low), f64::from(p.canny_high)).l2(p.canny_l2),
            )?;
            stages.push(gray_stage("edges", edges, 1.0, 0.0, Meaning::EdgeStrength));
            let dx = rec.sobel(&a.gray, 1, 0, 3, 1.0, border)?;
            let dy = rec.sobel(&a.gray, 0, 1, 3, 1.0, border)?;
            let mag = rec.gradient_magnitude(&dx, &dy, gpucv::derivative::Norm::L2)?;
            stages.push(gray_stage(
                "gradient magnitude",
                mag,
                0.25,
                0.0,
                Meaning::EdgeStrength,
            ));
        }
        Pipeline::Match => {
            let (w, h) = a.size();
            let s = p.match_size.min(w).min(h).max(4);
            let (x0, y0) = ((w - s) / 2, (h - s) / 2);
            let patch: Vec<f32> = (0..s)
                .flat_map(|y| {
                    let row = ((y0 + y) * w + x0) as usize;
                    a.gray_host[row..row + s as usize].to_vec()
                })
                .collect();
            let t = Template::from_slice(gpu, s, s, &patch)?;
            let score = rec.match_template(&a.gray, &t, MatchMethod::CcoeffNormed)?;
            stages.push(gray_stage("NCC score", score, 127.5, 127.5, Meaning::Score));
        }
        Pipeline::Stereo => {
            let b = two()?;
            let params = StereoParams {
                num_disparities: p.stereo_disparities,
                p1: p.stereo_p1,
                p2: p.stereo_p2,
                ..if p.stereo_sparse {
                    StereoParams::sparse()
                } else {
                    StereoParams::default()
                }
            };
            let (left, right) = match rectify {
                Some(r) => {
                    let (interp, border) =
                        (gpucv::geometry::Interp::Bilinear, Border::Constant(0.0));
                    let l = rec.undistort_rectify(
                        &a.gray,
                        &r.rig.left,
                        &r.rect.view(0, r.rig.size),
                        interp,
                        border,
                    )?;
                    let rr = rec.undistort_rectify(
                        &b.gray,
                        &r.rig.right,
                        &r.rect.view(1, r.rig.size),
                        interp,
                        border,
                    )?;
                    (l, rr)
                }
                None => (a.gray.clone(), b.gray.clone()),
            };
            let disp = rec.stereo_sgm(&left, &right, &params)?;
            let hi = params.num_disparities as f32 - 1.0;
            let colour = rec.colormap_turbo(&disp, 0.0, hi)?;
            stages.push(Stage {
                name: "disparity (turbo)",
                values: Values::Gray(disp.clone()),
                image: StageImage::Rgba8(colour),
                meaning: Meaning::Disparity { fb: p.stereo_fb },
            });
            stages.push(gray_stage(
                "disparity (grey)",
                disp,
                255.0 / hi.max(1.0),
                0.0,
                Meaning::Disparity { fb: p.stereo_fb },
            ));
            if rectify.is_some() {
                stages.push(gray_stage(
                    "rectified left",
                    left,
                    1.0,
                    0.0,
                    Meaning::Intensity,
                ));
                stages.push(gray_stage(
                    "rectified right",
                    right,
                    1.0,
                    0.0,
                    Meaning::Intensity,
                ));
            }
        }
        Pipeline::DenseFlow => {
            let b = two()?;
            let flow = if p.flow_dis {
                let preset = [DisPreset::UltraFast, DisPreset::Fast, DisPreset::Medium]
                    [p.flow_preset.min(2) as usize];
                rec.dis_flow(&a.gray, &b.gray, &preset.params())?
            } else {
                rec.dense_flow(
                    &a.gray,
                    &b.gray,
                    &DenseParams {
                        max_level: p.flow_levels,
                        win_size: p.flow_win | 1,
                        iters: p.flow_iters,
                        ..Default::default()
                    },
                )?
            };
            let colour = rec.flow_color(&flow, p.flow_max_radius)?;
            stages.push(Stage {
                name: "flow (colour wheel)",
                values: Values::Rgba(flow.clone()),
                image: StageImage::Rgba {
                    img: colour,
                    scale: 1.0,
                },
                meaning: Meaning::Flow {
                    confidence: !p.flow_dis,
                },
            });
        }
        Pipeline::Stitch => {
            // Stitching reads its features back between submissions: it runs on its own
            // (its GPU time joins the timings), and the panorama is this run's one stage.
            let b = two()?;
            let params = gpucv::stitch::Stitch {
                warp: [
                    gpucv::stitch::Warp::Plane,
                    gpucv::stitch::Warp::Cylinder,
                    gpucv::stitch::Warp::Sphere,
                ][p.stitch_warp.min(2) as usize],
                blend: if p.stitch_multiband {
                    gpucv::stitch::Blend::MultiBand { bands: 5 }
                } else {
                    gpucv::stitch::Blend::Feather
                },
                exposure: p.stitch_exposure,
                ..Default::default()
            };
            let mut ops = Vec::new();
            let pano = gpu.stitch_timed(&[a.rgba.clone(), b.rgba.clone()], &params, &mut ops)?;
            stitch_timings = ops.into_iter().map(|o| (o.label, o.gpu_ms)).collect();
            stages.push(Stage {
                name: "panorama",
                values: Values::Rgba(pano.image.clone()),
                image: StageImage::Rgba {
                    img: pano.image,
                    scale: 1.0,
                },
                meaning: Meaning::Intensity,
            });
        }
        Pipeline::Tracks => {
            // The frame itself; the tracks are drawn over it by the app (see `track`).
            stages.push(Stage {
                name: "frame",
                values: Values::Gray(a.gray.clone()),
                image: StageImage::Rgba {
                    img: a.rgba.clone(),
                    scale: 1.0,
                },
                meaning: Meaning::Intensity,
            });
        }
    }
    let report = rec.submit()?;
    stitch_timings.extend(report.ops.into_iter().map(|o| (o.label, o.gpu_ms)));
    Ok(Output {
        stages,
        timings: stitch_timings,
        wall_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

/// Sparse LK between two frames for the tracks pipeline: the tracker's parameters.
pub fn tracker_params(p: &Params) -> gpucv::flow::TrackerParams {
    gpucv::flow::TrackerParams {
        max_tracks: p.tracks_max as usize,
        lk: LkParams {
            forward_backward: Some(1.0),
            ..LkParams::default()
        },
        ..Default::default()
    }
}
