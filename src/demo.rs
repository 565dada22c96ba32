//! `gpucv demo`: the engine's pipelines on sample images built into the binary, recorded in
//! one submission; every result is written to a folder and every stage's GPU time printed.
//! The stages run once untimed first, so that a driver's first-dispatch shader compilation
//! (lavapipe compiles there) is not counted as kernel time.
//!
//! Samples (CC0, from scikit-image's data): the astronaut photograph (colour, 256x256) and
//! the cameraman (grey, 256x256). Families add their stages to [`run`].

use std::path::{Path, PathBuf};

use crate::border::Border;
use crate::color::Luma;
use crate::error::{Error, Result};
use crate::filter::Kernel2d;
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray, Rgba8};
use crate::io::{self, HostImage};

const ASTRONAUT_PNG: &[u8] = include_bytes!("../tests/data/astronaut_256.png");
const CAMERA_PNG: &[u8] = include_bytes!("../tests/data/camera_256.png");
// Middlebury 2014 "motorcycle" (from scikit-image), rectified, downscaled to 370x250.
const MOTORCYCLE_LEFT_PNG: &[u8] = include_bytes!("../tests/data/motorcycle_left_370.png");
const MOTORCYCLE_RIGHT_PNG: &[u8] = include_bytes!("../tests/data/motorcycle_right_370.png");
// Middlebury "RubberWhale" frames 10 and 11 (from Debian's opencv-doc), 584x388.
const RUBBERWHALE_1_PNG: &[u8] = include_bytes!("../tests/data/rubberwhale1.png");
const RUBBERWHALE_2_PNG: &[u8] = include_bytes!("../tests/data/rubberwhale2.png");

/// One demo stage's result.
#[derive(Clone, Debug)]
pub struct Stage {
    /// What ran.
    pub name: String,
    /// GPU time of its operations, ms (0 without timestamps).
    pub gpu_ms: f64,
    /// The file written.
    pub file: PathBuf,
    /// Whether the stage ran in submissions of its own (SIFT and stitching read results back
    /// between their steps) rather than in the one recording of the others.
    pub separate: bool,
}

enum Output {
    Gray(GpuImage<Gray>),
    /// Stretched from its own range to 0..255 (spectra).
    GrayStretched(GpuImage<Gray>),
    Rgba8(GpuImage<Rgba8>),
    /// A flow field (u, v, ...) in the Middlebury colour coding.
    FlowColour(GpuImage<crate::image::Rgba>),
    /// Tracked points drawn from their start to where they were found, on a grey frame.
    Tracks {
        found: GpuImage<crate::image::Rgba>,
        start: Vec<[f32; 2]>,
    },
}

fn stretched(v: Vec<f32>) -> Vec<f32> {
    let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let s = if hi > lo { 255.0 / (hi - lo) } else { 0.0 };
    v.into_iter().map(|x| (x - lo) * s).collect()
}

/// Runs every stage, writes the results into `out_dir` (created if needed).
pub fn run(gpu: &Gpu, out_dir: &Path) -> Result<Vec<Stage>> {
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(out_dir, format!("cannot create the output folder: {e}")))?;
    let astronaut = image::load_from_memory(ASTRONAUT_PNG)
        .map_err(|e| Error::io("<built-in astronaut>", e))?
        .to_rgba8();
    let camera = image::load_from_memory(CAMERA_PNG)
        .map_err(|e| Error::io("<built-in camera>", e))?
        .to_luma8();
    let colour = GpuImage::<Rgba8>::from_rgba8(gpu, &astronaut)?;
    let grey = GpuImage::<Gray>::from_gray8(gpu, &camera)?;
    let view = |bytes: &[u8], name: &str| -> Result<GpuImage<Gray>> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| Error::io(name, e))?
            .to_luma8();
        GpuImage::<Gray>::from_gray8(gpu, &img)
    };
    let pair = (
        view(MOTORCYCLE_LEFT_PNG, "<built-in motorcycle left>")?,
        view(MOTORCYCLE_RIGHT_PNG, "<built-in motorcycle right>")?,
    );
    let frames = (
        view(RUBBERWHALE_1_PNG, "<built-in RubberWhale 1>")?,
        view(RUBBERWHALE_2_PNG, "<built-in RubberWhale 2>")?,
    );
    // The corners to track come first (goodFeaturesToTrack reads its candidates back).
    let corners: Vec<[f32; 2]> = gpu
        .good_features_to_track(
            &frames.0,
            &crate::features::GoodFeatures {
                max_corners: 400,
                min_distance: 8.0,
                ..Default::default()
            },
        )?
        .iter()
        .map(|c| [c.x, c.y])
        .collect();
    let corner_img = GpuImage::<crate::image::Complex>::from_slice(
        gpu,
        corners.len().max(1) as u32,
        1,
        &if corners.is_empty() {
            vec![[0.0; 2]]
        } else {
            corners.clone()
        },
    )?;
    let flow_in = FlowInput {
        frames: &frames,
        corners: &corner_img,
        start: &corners,
    };

    // Drivers that compile shaders at their first dispatch (lavapipe) would count that in the
    // first submission's timestamps: one untimed run first, then the timed one.
    gpu.recorder_with(|rec| record(rec, &colour, &grey, &pair, &flow_in).map(drop))?;
    let mut rec = gpu.recorder();
    let stages = record(&mut rec, &colour, &grey, &pair, &flow_in)?;
    let report = rec.submit()?;
    let mut results = Vec::new();
    let mut op = 0;
    for (name, count, file, output) in stages {
        let gpu_ms = report
            .ops
            .get(op..op + count)
            .map_or(0.0, |o| o.iter().map(|t| t.gpu_ms).sum());
        op += count;
        let path = out_dir.join(file);
        let host = match output {
            Output::Gray(img) => HostImage::Gray {
                width: img.width(),
                height: img.height(),
                data: img.download(gpu)?,
            },
            Output::GrayStretched(img) => HostImage::Gray {
                width: img.width(),
                height: img.height(),
                data: stretched(img.download(gpu)?),
            },
            Output::FlowColour(flow) => {
                let field: Vec<[f32; 2]> =
                    flow.download(gpu)?.iter().map(|p| [p[0], p[1]]).collect();
                HostImage::Rgba {
                    width: flow.width(),
                    height: flow.height(),
                    data: crate::flow::flow_to_color(&field, None)
                        .iter()
                        .map(|p| p.map(f32::from))
                        .collect(),
                }
            }
            Output::Tracks { found, start } => {
                let (w, h) = (frames.0.width(), frames.0.height());
                let mut canvas: Vec<[u8; 4]> = frames
                    .1
                    .download(gpu)?
                    .iter()
                    .map(|&v| {
                        let g = v.clamp(0.0, 255.0) as u8;
                        [g, g, g, 255]
                    })
                    .collect();
                let tracks: Vec<crate::flow::Track> = found
                    .download(gpu)?
                    .iter()
                    .zip(&start)
                    .enumerate()
                    .filter(|(_, (f, _))| f[2] != 0.0)
                    .map(|(i, (f, s))| crate::flow::Track {
                        id: i as u64,
                        points: vec![(0, s[0], s[1]), (1, f[0], f[1])],
                    })
                    .collect();
                crate::flow::draw_tracks(&mut canvas, w, h, &tracks, 1, 1);
                HostImage::Rgba {
                    width: w,
                    height: h,
                    data: canvas.iter().map(|p| p.map(f32::from)).collect(),
                }
            }
            Output::Rgba8(img) => HostImage::Rgba {
                width: img.width(),
                height: img.height(),
                data: img
                    .download(gpu)?
                    .into_iter()
                    .map(|p| p.map(f32::from))
                    .collect(),
            },
        };
        io::write_image(&path, &host)?;
        results.push(Stage {
            name: name.to_string(),
            gpu_ms,
            file: path,
            separate: false,
        });
    }
    results.extend(feature_stages(gpu, &camera, &astronaut, out_dir)?);
    Ok(results)
}

/// SIFT on the cameraman (keypoints drawn as circles of their size with a radius along their
/// angle) and a panorama stitched back from two overlapping crops of the astronaut, the second
/// 15% brighter. Each runs once untimed first, as the recorded stages do.
fn feature_stages(
    gpu: &Gpu,
    camera: &image::GrayImage,
    astronaut: &image::RgbaImage,
    out_dir: &Path,
) -> Result<Vec<Stage>> {
    use crate::features::Sift;
    use crate::stitch::Stitch;
    let grey = GpuImage::<Gray>::from_gray8(gpu, camera)?;
    gpu.sift(&grey, &Sift::default())?;
    let mut timings = Vec::new();
    let found = gpu.sift_timed(&grey, &Sift::default(), &mut timings)?;
    let (w, h) = camera.dimensions();
    let mut canvas: Vec<[f32; 4]> = camera
        .as_raw()
        .iter()
        .map(|&v| {
            let g = f32::from(v);
            [g, g, g, 255.0]
        })
        .collect();
    for k in &found.keypoints {
        draw_keypoint(&mut canvas, w, h, k);
    }
    let sift_file = out_dir.join("camera_sift.png");
    io::write_image(
        &sift_file,
        &HostImage::Rgba {
            width: w,
            height: h,
            data: canvas,
        },
    )?;
    let sift_stage = Stage {
        name: format!("SIFT, {} keypoints, camera", found.keypoints.len()),
        gpu_ms: timings.iter().map(|t| t.gpu_ms).sum(),
        file: sift_file,
        separate: true,
    };

    let (aw, ah) = astronaut.dimensions();
    let crop = |x0: u32, x1: u32, gain: f32| -> Result<GpuImage<crate::image::Rgba>> {
        let px: Vec<[f32; 4]> = (0..ah)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| {
                let p = astronaut.get_pixel(x, y).0;
                let c = |i: usize| (f32::from(p[i]) * gain).min(255.0).round();
                [c(0), c(1), c(2), 255.0]
            })
            .collect();
        GpuImage::from_slice(gpu, x1 - x0, ah, &px)
    };
    let views = [crop(0, aw * 2 / 3, 1.0)?, crop(aw / 3, aw, 1.15)?];
    gpu.stitch(&views, &Stitch::default())?;
    let mut timings = Vec::new();
    let pano = gpu.stitch_timed(&views, &Stitch::default(), &mut timings)?;
    let pano_file = out_dir.join("astronaut_panorama.png");
    io::write_image(
        &pano_file,
        &HostImage::Rgba {
            width: pano.image.width(),
            height: pano.image.height(),
            data: pano.image.download(gpu)?,
        },
    )?;
    let pano_stage = Stage {
        name: "panorama of 2 views (SIFT, RANSAC, gains, multi-band), astronaut".into(),
        gpu_ms: timings.iter().map(|t| t.gpu_ms).sum(),
        file: pano_file,
        separate: true,
    };
    Ok(vec![sift_stage, pano_stage])
}

/// A keypoint drawn in yellow: the circle of its size and a radius along its angle.
fn draw_keypoint(canvas: &mut [[f32; 4]], w: u32, h: u32, k: &crate::features::KeyPoint) {
    let r = (k.size / 2.0).max(1.0);
    let mut plot = |x: f32, y: f32| {
        let (xi, yi) = (x.round() as i64, y.round() as i64);
        if xi >= 0 && yi >= 0 && xi < i64::from(w) && yi < i64::from(h) {
            canvas[(yi as u64 * u64::from(w) + xi as u64) as usize] = [255.0, 220.0, 0.0, 255.0];
        }
    };
    let steps = (r * 8.0).ceil() as usize;
    for i in 0..steps {
        let t = i as f32 / steps as f32 * std::f32::consts::TAU;
        plot(k.x + r * t.cos(), k.y + r * t.sin());
    }
    let a = k.angle.to_radians();
    for i in 0..=r.ceil() as usize {
        plot(k.x + i as f32 * a.cos(), k.y + i as f32 * a.sin());
    }
}

type Staged = Vec<(&'static str, usize, &'static str, Output)>;

/// The optical-flow stages' inputs: two frames and the corners of the first.
struct FlowInput<'a> {
    frames: &'a (GpuImage<Gray>, GpuImage<Gray>),
    corners: &'a GpuImage<crate::image::Complex>,
    start: &'a [[f32; 2]],
}

/// Records every stage; returns (name, operations recorded, file name, output) per stage.
fn record(
    rec: &mut crate::Recorder<'_>,
    colour: &GpuImage<Rgba8>,
    grey: &GpuImage<Gray>,
    (left, right): &(GpuImage<Gray>, GpuImage<Gray>),
    flow_in: &FlowInput<'_>,
) -> Result<Staged> {
    // One recording and one submit; intermediates stay on the GPU.
    // (stage name, number of operations it recorded, output file name, output)
    let mut stages: Staged = Vec::new();
    let mut mark = rec.len();
    let mut step = |rec: &crate::Recorder<'_>| {
        let n = rec.len() - mark;
        mark = rec.len();
        n
    };

    let photo = rec.unpack_rgba8(colour)?;
    let original = rec.pack_rgba8(&photo)?;
    stages.push((
        "input: astronaut (unpack/pack)",
        step(rec),
        "astronaut.png",
        Output::Rgba8(original),
    ));
    let blurred = rec.gaussian_blur(&photo, 0, 2.0, Border::Reflect101)?;
    let out = rec.pack_rgba8(&blurred)?;
    stages.push((
        "gaussian blur, sigma 2 (17x17), colour",
        step(rec),
        "astronaut_gaussian.png",
        Output::Rgba8(out),
    ));
    let smooth = rec.bilateral_filter(&photo, 9, 40.0, 4.0, Border::Reflect101)?;
    let out = rec.pack_rgba8(&smooth)?;
    stages.push((
        "bilateral d=9, sigma_color 40, sigma_space 4",
        step(rec),
        "astronaut_bilateral.png",
        Output::Rgba8(out),
    ));
    let median = rec.median_blur(&photo, 5)?;
    let out = rec.pack_rgba8(&median)?;
    stages.push((
        "median 5x5, colour",
        step(rec),
        "astronaut_median.png",
        Output::Rgba8(out),
    ));
    let gray = rec.to_gray(&photo, Luma::Rec601)?;
    stages.push((
        "colour to grey (Rec. 601)",
        step(rec),
        "astronaut_gray.png",
        Output::Gray(gray.clone()),
    ));

    let sharpen = Kernel2d::new(3, 3, vec![0.0, -1.0, 0.0, -1.0, 5.0, -1.0, 0.0, -1.0, 0.0])?;
    let sharp = rec.filter2d(grey, &sharpen, Border::Reflect101)?;
    stages.push((
        "filter2d 3x3 sharpen, camera",
        step(rec),
        "camera_sharpen.png",
        Output::Gray(sharp),
    ));
    let boxed = rec.box_filter(grey, 7, 7, true, Border::Reflect101)?;
    stages.push((
        "box 7x7, camera",
        step(rec),
        "camera_box7.png",
        Output::Gray(boxed),
    ));
    let emboss = Kernel2d::new(3, 3, vec![-2.0, -1.0, 0.0, -1.0, 1.0, 1.0, 0.0, 1.0, 2.0])?;
    let embossed = rec.filter2d(grey, &emboss, Border::Replicate)?;
    stages.push((
        "filter2d 3x3 emboss, camera",
        step(rec),
        "camera_emboss.png",
        Output::Gray(embossed),
    ));

    let gx = rec.sobel(grey, 1, 0, 3, 1.0, Border::Reflect101)?;
    let gy = rec.sobel(grey, 0, 1, 3, 1.0, Border::Reflect101)?;
    let magnitude = rec.gradient_magnitude(&gx, &gy, crate::derivative::Norm::L2)?;
    stages.push((
        "Sobel 3x3 gradient magnitude, camera",
        step(rec),
        "camera_sobel_magnitude.png",
        Output::GrayStretched(magnitude),
    ));

    let pyramid = rec.gaussian_pyramid(grey, 4, Border::Reflect101)?;
    stages.push((
        "Gaussian pyramid, 4 levels, camera (level 2)",
        step(rec),
        "camera_pyramid_level2.png",
        Output::Gray(pyramid[2].clone()),
    ));
    let mask: Vec<f32> = (0..grey.width() * grey.height())
        .map(|i| {
            if i % grey.width() < grey.width() / 2 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mask = GpuImage::<Gray>::from_slice(rec.gpu(), grey.width(), grey.height(), &mask)?;
    let blend = rec.pyramid_blend(grey, &gray, &mask, 6, Border::Reflect101)?;
    stages.push((
        "pyramid blend, camera | astronaut, 6 levels",
        step(rec),
        "blend_camera_astronaut.png",
        Output::Gray(blend),
    ));
    let edges = rec.canny(grey, &crate::edges::Canny::new(50.0, 150.0).l2(true))?;
    stages.push((
        "Canny (50, 150), L2, camera",
        step(rec),
        "camera_canny.png",
        Output::Gray(edges),
    ));

    let spectrum = rec.log_spectrum(grey)?;
    stages.push((
        "FFT: centred log(1 + |F|) spectrum, camera",
        step(rec),
        "camera_spectrum.png",
        Output::GrayStretched(spectrum),
    ));
    // A 41x41 disc (lens blur): far beyond the spatial kernel, through the FFT.
    let disc: Vec<f32> = (0..41 * 41)
        .map(|i| {
            let (x, y) = (i % 41 - 20, i / 41 - 20);
            if x * x + y * y <= 400 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let sum: f32 = disc.iter().sum();
    let disc = Kernel2d::new(41, 41, disc.iter().map(|v| v / sum).collect())?;
    let bokeh = rec.fft_convolve(grey, &disc, Border::Reflect101)?;
    stages.push((
        "FFT convolution, 41x41 disc, camera",
        step(rec),
        "camera_disc41_fft.png",
        Output::Gray(bokeh),
    ));
    let hybrid = rec.hybrid_image(grey, &gray, 6.0, 3.0)?;
    stages.push((
        "hybrid: camera low-pass 6 + astronaut high-pass 3",
        step(rec),
        "hybrid_camera_astronaut.png",
        Output::Gray(hybrid),
    ));

    let params = crate::stereo::StereoParams {
        num_disparities: 48,
        ..Default::default()
    };
    let disparity = rec.stereo_sgm(left, right, &params)?;
    let coloured = rec.colormap_turbo(&disparity, 0.0, 47.0)?;
    stages.push((
        "stereo: census 9x7, SGM 8 paths, 48 disparities, holes filled, motorcycle",
        step(rec),
        "motorcycle_disparity.png",
        Output::Rgba8(coloured),
    ));

    let (f1, f2) = flow_in.frames;
    let flow = rec.dis_flow(f1, f2, &crate::flow::DisPreset::Medium.params())?;
    stages.push((
        "dense flow (DIS medium), RubberWhale (Middlebury colours)",
        step(rec),
        "rubberwhale_flow.png",
        Output::FlowColour(flow),
    ));
    let found = rec.lk_track(f1, f2, flow_in.corners, &crate::flow::LkParams::default())?;
    stages.push((
        "sparse LK, 400 corners, RubberWhale",
        step(rec),
        "rubberwhale_tracks.png",
        Output::Tracks {
            found,
            start: flow_in.start.to_vec(),
        },
    ));

    Ok(stages)
}
