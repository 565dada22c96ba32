//! The `gpucv` command line: filters on image files, FFT spectra and frequency-domain
//! filtering, `info`, `demo` and `bench`.

mod features;
mod frequency;
mod geometry;
mod stereo;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use gpucv::io::{self, Depth, HostImage};
use gpucv::{
    Border, Error, FloatPixel, Gpu, GpuImage, Gray, Kernel2d, Luma, Recorder, Result, Rgba, Rgba8,
};

#[derive(Parser)]
#[command(
    name = "gpucv",
    version,
    about = "GPU compute-shader computer vision (WGSL on wgpu)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Io {
    /// Input image (PNG, JPEG, TIFF, PNM, BMP, WebP or PFM).
    input: PathBuf,
    /// Output image: float PFM when it ends in .pfm, else 8-bit PNG/JPEG/TIFF.
    #[arg(short, long)]
    output: PathBuf,
    /// Border: reflect101 (default, as OpenCV), replicate, reflect, wrap, constant[:V].
    #[arg(long, default_value = "reflect101", value_parser = parse_border)]
    border: Border,
}

#[derive(Subcommand)]
enum Command {
    /// Adapter, backend, driver, limits and features.
    Info,
    /// Run every pipeline on built-in samples; write the results and print GPU times.
    Demo {
        /// Folder for the results.
        #[arg(short, long, default_value = "gpucv-demo")]
        out: PathBuf,
    },
    /// Time every kernel with GPU timestamps against the adapter's copy bandwidth.
    Bench {
        /// Also write the results as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Image size.
        #[arg(long, default_value = "1920x1080", value_parser = parse_size)]
        size: (u32, u32),
        /// Timed runs per kernel (the median is reported).
        #[arg(long, default_value_t = 20)]
        iters: usize,
        /// Which workloads: quick (one per family, under a minute on lavapipe), all, filters
        /// (at --size), fft (2D FFTs from 256x256 to 4096x4096), stereo, flow (corners,
        /// sparse and dense LK at --size) or geometry.
        #[arg(long, default_value = "quick", value_parser = parse_suite)]
        suite: gpucv::bench::Suite,
        /// FFT sizes, comma-separated (default: 256x256 to 4096x4096, 1920x1080, 1000x1000).
        #[arg(long, value_delimiter = ',', value_parser = parse_size)]
        fft_sizes: Vec<(u32, u32)>,
        /// Stereo cases WxH:DISPARITIES:PATHS, comma-separated (default:
        /// 1024x440:128:4,1920x1080:256:8).
        #[arg(long, value_delimiter = ',', value_parser = parse_stereo_case)]
        stereo: Vec<(u32, u32, u32, u32)>,
    },
    /// Gaussian blur (cv2.GaussianBlur).
    Blur {
        #[command(flatten)]
        io: Io,
        /// Standard deviation in pixels (> 0 unless --ksize is given).
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        sigma: f32,
        /// Odd kernel side up to 31; 0 derives it from sigma (round(8 sigma + 1) | 1).
        #[arg(long, default_value_t = 0)]
        ksize: u32,
    },
    /// 2D correlation with a kernel (cv2.filter2D: not flipped, anchor at the centre); kernels
    /// above 15x15 taps (or wider than 31) run through the FFT.
    Conv {
        #[command(flatten)]
        io: Io,
        /// Kernel file: one row per line, numbers separated by spaces or commas.
        #[arg(long, conflicts_with = "weights")]
        kernel: Option<PathBuf>,
        /// Inline kernel: rows separated by ';', numbers by ',' (e.g. "0,-1,0;-1,5,-1;0,-1,0").
        #[arg(long, allow_hyphen_values = true)]
        weights: Option<String>,
    },
    /// Box filter (cv2.boxFilter).
    Box {
        #[command(flatten)]
        io: Io,
        /// Odd window width (and height unless --height).
        #[arg(long, default_value_t = 3)]
        ksize: u32,
        /// Odd window height.
        #[arg(long)]
        height: Option<u32>,
        /// Sum instead of mean.
        #[arg(long)]
        sum: bool,
    },
    /// Median filter, 3x3 or 5x5 (cv2.medianBlur).
    Median {
        #[command(flatten)]
        io: Io,
        /// 3 or 5.
        #[arg(long, default_value_t = 3)]
        ksize: u32,
    },
    /// Bilateral filter (cv2.bilateralFilter).
    Bilateral {
        #[command(flatten)]
        io: Io,
        /// Window diameter; <= 0 derives it from sigma-space.
        #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
        d: i32,
        /// Colour sigma on the 0..255 scale.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        sigma_color: f32,
        /// Spatial sigma in pixels.
        #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
        sigma_space: f32,
    },
    /// Centred log(1 + |F|) spectrum (fftshift) of an image's grey levels; PFM keeps the
    /// values, PNG is stretched to 0..255.
    Fft {
        /// Input image (colour is converted to grey with Rec. 601 weights).
        input: PathBuf,
        /// Output spectrum.
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the centred phase (radians in PFM; -pi..pi stretched to 0..255 in PNG).
        #[arg(long)]
        phase: Option<PathBuf>,
    },
    /// Correlation through the FFT (cv2.filter2D semantics, any odd kernel size up to 1025),
    /// with a kernel file or a Gaussian of --sigma pixels (cv2.GaussianBlur).
    Fftconv {
        #[command(flatten)]
        io: Io,
        /// Kernel file: one row per line, numbers separated by spaces or commas.
        #[arg(long, conflicts_with = "sigma")]
        kernel: Option<PathBuf>,
        /// Gaussian standard deviation in pixels (kernel side round(8 sigma + 1) | 1).
        #[arg(long, allow_negative_numbers = true)]
        sigma: Option<f64>,
    },
    /// Hybrid image (Oliva et al. 2006): A low-passed plus B high-passed, same size.
    Hybrid {
        /// Image seen from afar (low frequencies).
        a: PathBuf,
        /// Image seen up close (high frequencies).
        b: PathBuf,
        /// Output image.
        #[arg(short, long)]
        output: PathBuf,
        /// Gaussian low-pass of A, in pixels.
        #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
        low_sigma: f64,
        /// Gaussian high-pass of B (B minus its blur), in pixels.
        #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
        high_sigma: f64,
    },
    /// The phase of A's spectrum with the magnitude of B's, transformed back (same size).
    SwapPhase {
        /// Image giving the phase (the result looks like it).
        a: PathBuf,
        /// Image giving the magnitude.
        b: PathBuf,
        /// Output image.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Sobel derivative (cv2.Sobel, float output; colour per channel), or with --magnitude the
    /// L2 gradient magnitude of the grey levels (Rec. 601 for colour).
    Sobel {
        #[command(flatten)]
        io: Io,
        /// x derivative order.
        #[arg(long, default_value_t = 1)]
        dx: u32,
        /// y derivative order.
        #[arg(long, default_value_t = 0)]
        dy: u32,
        /// Aperture: 1, 3, 5, 7, or -1 for Scharr.
        #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
        ksize: i32,
        /// Scale of the result.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        scale: f32,
        /// Write sqrt(dx^2 + dy^2) of the first derivatives instead.
        #[arg(long, conflicts_with_all = ["dx", "dy"])]
        magnitude: bool,
    },
    /// Gaussian (cv2.pyrDown) or Laplacian pyramid: writes DIR/level0 ... level{N-1}.
    Pyramid {
        /// Input image.
        input: PathBuf,
        /// Output folder (created if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// Number of levels, the input included.
        #[arg(long, default_value_t = 4)]
        levels: u32,
        /// Laplacian levels (each Gaussian level minus the next one up-sampled; the last is
        /// the smallest Gaussian level). PNG shows them offset by 128.
        #[arg(long)]
        laplacian: bool,
        /// pfm (float values) or png.
        #[arg(long, default_value = "png", value_parser = features::parse_format)]
        format: features::Format,
        /// Border: reflect101 (default, as OpenCV), replicate or reflect.
        #[arg(long, default_value = "reflect101", value_parser = parse_border)]
        border: Border,
    },
    /// Pyramid blending: A where MASK is white, B where it is black, seamlessly joined.
    Blend {
        /// Image shown where the mask is 1 (white).
        a: PathBuf,
        /// Image shown where the mask is 0 (black).
        b: PathBuf,
        /// Weight of A: 8-bit images are scaled to 0..1, PFM is taken as is.
        mask: PathBuf,
        /// Output image.
        #[arg(short, long)]
        output: PathBuf,
        /// Pyramid levels (default: 6, or what the size allows).
        #[arg(long)]
        levels: Option<u32>,
        /// Border: reflect101 (default), replicate or reflect.
        #[arg(long, default_value = "reflect101", value_parser = parse_border)]
        border: Border,
    },
    /// Canny edges (cv2.Canny): 255 on edges, 0 elsewhere; colour is taken as Rec. 601 grey.
    Canny {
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
    },
    /// Template matching (cv2.matchTemplate): writes the score map and prints the best
    /// positions as `x y score scale`, one per line, best first.
    Match {
        /// Image searched (colour is taken as Rec. 601 grey).
        image: PathBuf,
        /// Template (not larger than the image).
        template: PathBuf,
        /// Score map, (W - w + 1) x (H - h + 1): PFM keeps the scores, PNG is stretched with
        /// the best matches white.
        #[arg(short, long)]
        output: PathBuf,
        /// ncc (TM_CCOEFF_NORMED), ccorr (TM_CCORR_NORMED) or ssd (TM_SQDIFF).
        #[arg(long, default_value = "ncc", value_parser = features::parse_method)]
        method: gpucv::matching::MatchMethod,
        /// How many best positions to print.
        #[arg(long, default_value_t = 1)]
        top: usize,
        /// Smallest distance between two reported positions (default: half the template).
        #[arg(long)]
        min_dist: Option<u32>,
        /// Search this many levels of the image's Gaussian pyramid (objects 1x, 2x, 4x ... the
        /// template's size); the map written is level 0's.
        #[arg(long, default_value_t = 1)]
        levels: u32,
    },
    /// Disparity of a rectified stereo pair: census transform and semi-global matching.
    /// Writes the left view's disparity in pixels (PFM: float32, invalid = +inf).
    Stereo {
        /// Left view.
        left: PathBuf,
        /// Right view (same size).
        right: PathBuf,
        /// Disparity output (.pfm keeps the values; 8-bit formats saturate, invalid = 0).
        #[arg(short, long)]
        output: PathBuf,
        /// Smallest disparity searched.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        min_disp: i32,
        /// Number of disparities searched (up to 512).
        #[arg(long, default_value_t = 128)]
        max_disp: u32,
        /// Census window, WxH with odd sides (at most 64 bits).
        #[arg(long, default_value = "9x7", value_parser = parse_size)]
        census: (u32, u32),
        /// Centre-symmetric census (half the bits: windows up to 129 pixels).
        #[arg(long)]
        symmetric: bool,
        /// Aggregation paths: 4 or 8.
        #[arg(long, default_value_t = 8)]
        paths: u32,
        /// Penalty of a disparity step of one.
        #[arg(long, default_value_t = 10)]
        p1: u32,
        /// Penalty of larger steps.
        #[arg(long, default_value_t = 120)]
        p2: u32,
        /// Divide P2 by the intensity step along each path.
        #[arg(long)]
        p2_gradient: bool,
        /// Subpixel refinement: equiangular (default), parabola or none.
        #[arg(long, default_value = "equiangular", num_args = 0..=1,
              default_missing_value = "equiangular", value_parser = stereo::parse_subpixel)]
        subpixel: gpucv::stereo::Subpixel,
        /// Left-right check tolerance in pixels (on by default).
        #[arg(long, default_value_t = 1.0, num_args = 0..=1, default_missing_value = "1")]
        lr_check: f32,
        /// Turn the left-right check off.
        #[arg(long)]
        no_lr_check: bool,
        /// Uniqueness ratio: best cost <= ratio x the best one more than a disparity away.
        #[arg(long, default_value_t = 0.95)]
        uniqueness: f32,
        /// No 3x3 median.
        #[arg(long)]
        no_median: bool,
        /// Fill invalid pixels from their row's farther neighbour (a dense map).
        #[arg(long)]
        fill: bool,
        /// Also write the disparity through the turbo colour map (invalid black).
        #[arg(long)]
        color: Option<PathBuf>,
        /// Middlebury calib.txt (cam0 focal length, baseline, doffs) for --depth.
        #[arg(long)]
        calib: Option<PathBuf>,
        /// Also write depth f B / (d + doffs) in the baseline's unit (PFM; invalid = +inf).
        #[arg(long)]
        depth: Option<PathBuf>,
        /// The views are not rectified: rectify them first with this stereo calibration
        /// (JSON or OpenCV YAML: K1, D1, K2, D2, R, T; see `gpucv rectify`).
        #[arg(long)]
        rectify: Option<PathBuf>,
    },
    /// Corners to track (cv2.goodFeaturesToTrack): x,y,response per line, best first.
    Corners {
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
    },
    /// Dense optical flow (pyramidal Lucas-Kanade) from A to B, as a Middlebury .flo file.
    Flow {
        /// First frame.
        a: PathBuf,
        /// Second frame (same size).
        b: PathBuf,
        /// Output .flo (u right, v down, pixels).
        #[arg(short, long)]
        output: PathBuf,
        /// Pyramid levels above the frame.
        #[arg(long, default_value_t = 3)]
        levels: u32,
        /// Odd window side.
        #[arg(long, default_value_t = 15)]
        win: u32,
        /// Iterations per level.
        #[arg(long, default_value_t = 10)]
        iters: u32,
        /// Also write the Middlebury colour coding of the flow.
        #[arg(long)]
        color: Option<PathBuf>,
    },
    /// Corner tracks over a sequence (sparse LK with the forward-backward check; new corners
    /// where tracks are lost): writes track,frame,x,y per line.
    Track {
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
    },
    /// Resize (cv2.resize): --size WxH or --scale S; --interp nearest|linear|cubic|area.
    Resize {
        #[command(flatten)]
        io: Io,
        /// Output size.
        #[arg(long, value_parser = parse_size, conflicts_with = "scale", required_unless_present = "scale")]
        size: Option<(u32, u32)>,
        /// Scale factor for both axes (output = round(input * S)).
        #[arg(long, allow_negative_numbers = true)]
        scale: Option<f64>,
        /// Interpolation.
        #[arg(long, default_value = "linear", value_parser = geometry::parse_interp)]
        interp: gpucv::geometry::Interp,
    },
    /// Affine or perspective warp (cv2.warpAffine / cv2.warpPerspective): the matrix maps the
    /// input to the output (--inverse: the output to the input).
    Warp {
        #[command(flatten)]
        io: Io,
        /// 2x3 affine matrix, row-major: a,b,c,d,e,f.
        #[arg(
            long,
            allow_hyphen_values = true,
            conflicts_with = "homography",
            required_unless_present = "homography"
        )]
        affine: Option<String>,
        /// 3x3 homography, row-major: h1,...,h9.
        #[arg(long, allow_hyphen_values = true)]
        homography: Option<String>,
        /// Output size (default: the input's).
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
        /// The matrix maps output pixels to input pixels (WARP_INVERSE_MAP).
        #[arg(long)]
        inverse: bool,
        /// Interpolation (nearest, linear, cubic).
        #[arg(long, default_value = "linear", value_parser = geometry::parse_interp)]
        interp: gpucv::geometry::Interp,
    },
    /// Remove lens distortion (cv2.undistort) with a camera file (JSON or OpenCV YAML: K, dist).
    Undistort {
        /// Input image.
        input: PathBuf,
        /// Output image.
        #[arg(short, long)]
        output: PathBuf,
        /// Camera file (see the README: K, distortion k1,k2,p1,p2[,k3]).
        #[arg(long)]
        camera: PathBuf,
        /// Interpolation (nearest, linear, cubic).
        #[arg(long, default_value = "linear", value_parser = geometry::parse_interp)]
        interp: gpucv::geometry::Interp,
    },
    /// Rectify a calibrated stereo pair (cv2.stereoRectify + initUndistortRectifyMap + remap):
    /// writes DIR/left.EXT, DIR/right.EXT and DIR/rectification.json (R1, R2, P1, P2, Q).
    Rectify {
        /// Left view.
        left: PathBuf,
        /// Right view (same size).
        right: PathBuf,
        /// Stereo calibration file (JSON or OpenCV YAML: K1, D1, K2, D2, R, T).
        #[arg(long)]
        calib: PathBuf,
        /// Output folder.
        #[arg(short, long)]
        output: PathBuf,
        /// Image format of the rectified views: png or pfm.
        #[arg(long, default_value = "png")]
        format: String,
        /// Interpolation (nearest, linear, cubic).
        #[arg(long, default_value = "linear", value_parser = geometry::parse_interp)]
        interp: gpucv::geometry::Interp,
    },
    /// Colour to grey (Rec. 601 as cv2.cvtColor; --rec709 for Rec. 709).
    Gray {
        #[command(flatten)]
        io: Io,
        /// Rec. 709 weights.
        #[arg(long)]
        rec709: bool,
    },
}

fn parse_border(s: &str) -> std::result::Result<Border, String> {
    Border::parse(s).ok_or_else(|| {
        format!("unknown border {s:?}: use reflect101, replicate, reflect, wrap or constant[:V]")
    })
}

fn parse_suite(s: &str) -> std::result::Result<gpucv::bench::Suite, String> {
    match s {
        "quick" => Ok(gpucv::bench::Suite::Quick),
        "all" => Ok(gpucv::bench::Suite::All),
        "filters" => Ok(gpucv::bench::Suite::Filters),
        "fft" => Ok(gpucv::bench::Suite::Fft),
        "stereo" => Ok(gpucv::bench::Suite::Stereo),
        "flow" => Ok(gpucv::bench::Suite::Flow),
        "geometry" => Ok(gpucv::bench::Suite::Geometry),
        _ => Err(format!(
            "unknown suite {s:?}: use quick, all, filters, fft, stereo, flow or geometry"
        )),
    }
}

fn parse_stereo_case(s: &str) -> std::result::Result<(u32, u32, u32, u32), String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [size, d, p] = parts.as_slice() else {
        return Err(format!(
            "expected WxH:DISPARITIES:PATHS, e.g. 1024x440:128:4, got {s:?}"
        ));
    };
    let (w, h) = parse_size(size)?;
    let d: u32 = d
        .parse()
        .map_err(|_| format!("bad disparity count in {s:?}"))?;
    let p: u32 = p.parse().map_err(|_| format!("bad path count in {s:?}"))?;
    Ok((w, h, d, p))
}

fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 1920x1080")?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in {s:?}"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 {
        return Err(format!("the size {s} has no pixels"));
    }
    Ok((w, h))
}

fn parse_kernel(text: &str, row_sep: char) -> Result<Kernel2d> {
    let rows: Vec<Vec<f32>> = text
        .split(row_sep)
        .map(str::trim)
        .filter(|r| !r.is_empty() && !r.starts_with('#'))
        .map(|r| {
            r.split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| {
                    t.parse::<f32>().map_err(|_| Error::InvalidParameter {
                        name: "kernel",
                        message: format!("{t:?} is not a number"),
                    })
                })
                .collect::<Result<Vec<f32>>>()
        })
        .collect::<Result<_>>()?;
    let h = rows.len() as u32;
    let w = rows.first().map_or(0, |r| r.len()) as u32;
    if rows.iter().any(|r| r.len() as u32 != w) {
        return Err(Error::InvalidParameter {
            name: "kernel",
            message: "every row needs the same number of weights".into(),
        });
    }
    Kernel2d::new(w, h, rows.concat())
}

/// A kernel file: one row per line.
fn read_kernel(path: &Path) -> Result<Kernel2d> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.into(),
        message: format!("cannot read the kernel: {e}"),
    })?;
    parse_kernel(&text, '\n')
}

/// The absolute path an output will have, if its folder exists.
fn resolve_output(p: &Path) -> Option<PathBuf> {
    let parent = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    Some(parent.canonicalize().ok()?.join(p.file_name()?))
}

/// Refuses an output that is the input, or a format gpucv cannot write, before any work.
fn check_output(input: &Path, output: &Path) -> Result<()> {
    io::check_output_format(output)?;
    check_output_any(input, output)
}

/// Refuses an output (of any format) that is the input or lies in a missing folder.
fn check_output_any(input: &Path, output: &Path) -> Result<()> {
    match (input.canonicalize().ok(), resolve_output(output)) {
        (Some(i), Some(o)) if i == o => Err(Error::Io {
            path: output.into(),
            message: "the output would overwrite the input; choose another output path".into(),
        }),
        (_, None) => Err(Error::Io {
            path: output.into(),
            message: "the output folder does not exist".into(),
        }),
        _ => Ok(()),
    }
}

/// One filter of the command line; runs on grey images or on each channel of colour ones.
enum Op {
    Resize {
        size: geometry::Size,
        interp: gpucv::geometry::Interp,
    },
    Warp {
        matrix: geometry::Matrix,
        size: Option<(u32, u32)>,
        inverse: bool,
        interp: gpucv::geometry::Interp,
        border: Border,
    },
    Undistort {
        camera: gpucv::geometry::Camera,
        interp: gpucv::geometry::Interp,
    },
    Blur {
        ksize: u32,
        sigma: f32,
        border: Border,
    },
    Conv {
        kernel: Kernel2d,
        border: Border,
    },
    Box {
        kw: u32,
        kh: u32,
        normalize: bool,
        border: Border,
    },
    Median {
        ksize: u32,
    },
    Bilateral {
        d: i32,
        sigma_color: f32,
        sigma_space: f32,
        border: Border,
    },
    Gray {
        luma: Luma,
    },
    Sobel {
        dx: u32,
        dy: u32,
        ksize: i32,
        scale: f32,
        border: Border,
    },
    Magnitude {
        ksize: i32,
        scale: f32,
        border: Border,
    },
}

impl Op {
    fn apply<P: FloatPixel>(
        &self,
        rec: &mut Recorder<'_>,
        img: &GpuImage<P>,
    ) -> Result<GpuImage<P>> {
        match self {
            Op::Blur {
                ksize,
                sigma,
                border,
            } => rec.gaussian_blur(img, *ksize, *sigma, *border),
            Op::Conv { kernel, border } => rec.filter2d(img, kernel, *border),
            Op::Box {
                kw,
                kh,
                normalize,
                border,
            } => rec.box_filter(img, *kw, *kh, *normalize, *border),
            Op::Median { ksize } => rec.median_blur(img, *ksize),
            Op::Bilateral {
                d,
                sigma_color,
                sigma_space,
                border,
            } => rec.bilateral_filter(img, *d, *sigma_color, *sigma_space, *border),
            Op::Sobel {
                dx,
                dy,
                ksize,
                scale,
                border,
            } => rec.sobel(img, *dx, *dy, *ksize, *scale, *border),
            Op::Resize { size, interp } => {
                let (w, h) = size.pixels(img.width(), img.height())?;
                rec.resize(img, w, h, *interp)
            }
            Op::Warp {
                matrix,
                size,
                inverse,
                interp,
                border,
            } => {
                let size = size.unwrap_or((img.width(), img.height()));
                match matrix {
                    geometry::Matrix::Affine(m) => {
                        rec.warp_affine(img, m, size, *interp, *border, *inverse)
                    }
                    geometry::Matrix::Homography(h) => {
                        rec.warp_perspective(img, h, size, *interp, *border, *inverse)
                    }
                }
            }
            Op::Undistort { camera, interp } => rec.undistort(img, camera, *interp),
            Op::Gray { .. } | Op::Magnitude { .. } => {
                unreachable!("these change the pixel type")
            }
        }
    }

    /// The luma weights, for an operation that works on the grey levels of a colour image.
    fn gray_input(&self) -> Option<Luma> {
        match self {
            Op::Gray { luma } => Some(*luma),
            Op::Magnitude { .. } => Some(Luma::Rec601),
            _ => None,
        }
    }

    fn record(&self, rec: &mut Recorder<'_>, img: Img) -> Result<Img> {
        Ok(match (self, img) {
            (Op::Gray { .. }, Img::Gray(g)) => Img::Gray(g),
            (Op::Gray { luma }, Img::Rgba(c)) => Img::Gray(rec.to_gray(&c, *luma)?),
            (
                Op::Magnitude {
                    ksize,
                    scale,
                    border,
                },
                img,
            ) => {
                let g = match img {
                    Img::Gray(g) => g,
                    Img::Rgba(c) => rec.to_gray(&c, Luma::Rec601)?,
                };
                let dx = rec.sobel(&g, 1, 0, *ksize, *scale, *border)?;
                let dy = rec.sobel(&g, 0, 1, *ksize, *scale, *border)?;
                Img::Gray(rec.gradient_magnitude(&dx, &dy, gpucv::derivative::Norm::L2)?)
            }
            (_, Img::Gray(g)) => Img::Gray(self.apply(rec, &g)?),
            (_, Img::Rgba(c)) => Img::Rgba(self.apply(rec, &c)?),
        })
    }
}

enum Img {
    Gray(GpuImage<Gray>),
    Rgba(GpuImage<Rgba>),
}

fn is_pfm(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// Reads the input, records the filter (one submission), writes the output atomically.
fn run_filter(args: &Io, op: &Op) -> Result<()> {
    check_output(&args.input, &args.output)?;
    let (host, depth) = io::read_image_with_depth(&args.input)?;
    let gpu = Gpu::new()?;
    let mut rec = gpu.recorder();
    let input = match &host {
        HostImage::Gray {
            width,
            height,
            data,
        } => Img::Gray(GpuImage::<Gray>::from_slice(&gpu, *width, *height, data)?),
        // 8-bit colour travels packed (4 bytes a pixel); it is unpacked on the GPU, or turned
        // to grey there with OpenCV's fixed-point weights when the operation takes grey.
        HostImage::Rgba {
            width,
            height,
            data,
        } if depth == Depth::U8 => {
            let px: Vec<[u8; 4]> = data.iter().map(|p| p.map(|v| v as u8)).collect();
            let packed = GpuImage::<Rgba8>::from_slice(&gpu, *width, *height, &px)?;
            match op.gray_input() {
                Some(luma) => Img::Gray(rec.to_gray8(&packed, luma)?),
                None => Img::Rgba(rec.unpack_rgba8(&packed)?),
            }
        }
        HostImage::Rgba {
            width,
            height,
            data,
        } => Img::Rgba(GpuImage::<Rgba>::from_slice(&gpu, *width, *height, data)?),
    };
    let result = match op.record(&mut rec, input)? {
        Img::Gray(g) => {
            rec.submit()?;
            HostImage::Gray {
                width: g.width(),
                height: g.height(),
                data: g.download(&gpu)?,
            }
        }
        // Float and 16-bit outputs download the floats; 8-bit ones are packed on the GPU.
        Img::Rgba(c) if is_pfm(&args.output) || depth != Depth::U8 => {
            rec.submit()?;
            HostImage::Rgba {
                width: c.width(),
                height: c.height(),
                data: c.download(&gpu)?,
            }
        }
        Img::Rgba(c) => {
            let packed = rec.pack_rgba8(&c)?;
            rec.submit()?;
            HostImage::Rgba {
                width: c.width(),
                height: c.height(),
                data: packed
                    .download(&gpu)?
                    .into_iter()
                    .map(|p| p.map(f32::from))
                    .collect(),
            }
        }
    };
    io::write_image_as(&args.output, &result, depth)
}

fn info() -> Result<()> {
    let gpu = Gpu::new()?;
    if let Some(i) = gpu.adapter_info() {
        println!("adapter:  {}", i.name);
        println!("type:     {:?}", i.device_type);
        println!("backend:  {:?}", i.backend);
        println!("driver:   {} {}", i.driver, i.driver_info);
        if let Some((major, minor)) = gpucv::mesa_version(&i.driver_info) {
            println!("mesa:     {major}.{minor}");
        }
        println!("vendor:   0x{:04x}, device 0x{:04x}", i.vendor, i.device);
    }
    match gpu.subgroup_sizes() {
        Some((lo, hi)) => println!("subgroups: {lo} to {hi} lanes"),
        None => println!("subgroups: none (the workgroup-memory variants run instead)"),
    }
    println!(
        "kernel shape: {} (chosen by the adapter's type; GPUCV_SHAPE=cpu|subgroup|workgroup forces one)",
        gpu.shape().name()
    );
    if let Some(note) = gpu.shape_note() {
        println!("  note: {note}");
    }
    match gpu.loop_budget() {
        Some(n) => println!(
            "long loops: split over dispatches at {n} iterations (the driver may cut loops at 65,535)"
        ),
        None => println!("long loops: run to their end in one dispatch"),
    }
    let l = gpu.limits();
    println!("limits:");
    println!(
        "  max_buffer_size                      {}",
        l.max_buffer_size
    );
    println!(
        "  max_storage_buffer_binding_size      {}",
        l.max_storage_buffer_binding_size
    );
    println!(
        "  max_compute_workgroup_storage_size   {}",
        l.max_compute_workgroup_storage_size
    );
    println!(
        "  max_compute_invocations_per_workgroup {}",
        l.max_compute_invocations_per_workgroup
    );
    println!(
        "  max_compute_workgroups_per_dimension {}",
        l.max_compute_workgroups_per_dimension
    );
    println!(
        "  min_storage_buffer_offset_alignment  {}",
        l.min_storage_buffer_offset_alignment
    );
    println!("features: {:?}", gpu.device().features());
    println!(
        "timestamps: {}",
        if gpu.has_timestamps() {
            "yes (per-operation GPU times)"
        } else {
            "no"
        }
    );
    Ok(())
}

fn demo(out: &Path) -> Result<()> {
    let gpu = Gpu::new()?;
    println!("gpucv demo on {}", gpu.adapter_name());
    let stages = gpucv::demo::run(&gpu, out)?;
    for s in &stages {
        println!(
            "{:<48} {:>8.3} ms GPU  {}",
            s.name,
            s.gpu_ms,
            s.file.display()
        );
    }
    let total: f64 = stages.iter().map(|s| s.gpu_ms).sum();
    println!(
        "{} stages in one submission, {:.3} ms GPU; results in {}",
        stages.len(),
        total,
        out.display()
    );
    Ok(())
}

fn bench(
    json: Option<&Path>,
    size: (u32, u32),
    iters: usize,
    suite: gpucv::bench::Suite,
    fft_sizes: &[(u32, u32)],
    stereo: &[(u32, u32, u32, u32)],
) -> Result<()> {
    if let Some(j) = json {
        if resolve_output(j).is_none() {
            return Err(Error::Io {
                path: j.into(),
                message: "the output folder does not exist".into(),
            });
        }
    }
    let gpu = Gpu::new()?;
    let fft_sizes = if fft_sizes.is_empty() {
        &gpucv::bench::FFT_SIZES[..]
    } else {
        fft_sizes
    };
    let stereo = if stereo.is_empty() {
        &gpucv::bench::STEREO_CASES[..]
    } else {
        stereo
    };
    let result = gpucv::bench::run_suite(&gpu, size.0, size.1, iters, suite, fft_sizes, stereo)?;
    print!("{}", result.table());
    if let Some(j) = json {
        let text = serde_json::to_string_pretty(&result.to_json()).map_err(|e| Error::Io {
            path: j.into(),
            message: e.to_string(),
        })?;
        io::write_atomic(j, text.as_bytes())?;
    }
    Ok(())
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Info => info(),
        Command::Demo { out } => demo(&out),
        Command::Bench {
            json,
            size,
            iters,
            suite,
            fft_sizes,
            stereo,
        } => bench(json.as_deref(), size, iters, suite, &fft_sizes, &stereo),
        Command::Blur { io, sigma, ksize } => run_filter(
            &io,
            &Op::Blur {
                ksize,
                sigma,
                border: io.border,
            },
        ),
        Command::Conv {
            io,
            kernel,
            weights,
        } => {
            let kernel = match (kernel, weights) {
                (Some(path), None) => read_kernel(&path)?,
                (None, Some(w)) => parse_kernel(&w, ';')?,
                _ => {
                    return Err(Error::InvalidParameter {
                        name: "kernel",
                        message: "give --kernel FILE or --weights ROWS".into(),
                    })
                }
            };
            let spatial = kernel.width() <= gpucv::filter::MAX_KERNEL
                && kernel.height() <= gpucv::filter::MAX_KERNEL
                && kernel.width() * kernel.height() <= gpucv::fft::SPATIAL_MAX_TAPS;
            if spatial {
                run_filter(
                    &io,
                    &Op::Conv {
                        kernel,
                        border: io.border,
                    },
                )
            } else {
                frequency::convolve(&io.input, &io.output, &kernel, io.border)
            }
        }
        Command::Fft {
            input,
            output,
            phase,
        } => frequency::spectrum(&input, &output, phase.as_deref()),
        Command::Fftconv { io, kernel, sigma } => {
            let kernel = match (kernel, sigma) {
                (Some(path), None) => read_kernel(&path)?,
                (None, Some(s)) => frequency::gaussian_2d(s)?,
                _ => {
                    return Err(Error::InvalidParameter {
                        name: "kernel",
                        message: "give --kernel FILE or --sigma S".into(),
                    })
                }
            };
            frequency::convolve(&io.input, &io.output, &kernel, io.border)
        }
        Command::Hybrid {
            a,
            b,
            output,
            low_sigma,
            high_sigma,
        } => frequency::hybrid(&a, &b, &output, low_sigma, high_sigma),
        Command::SwapPhase { a, b, output } => frequency::swap_phase(&a, &b, &output),
        Command::Box {
            io,
            ksize,
            height,
            sum,
        } => run_filter(
            &io,
            &Op::Box {
                kw: ksize,
                kh: height.unwrap_or(ksize),
                normalize: !sum,
                border: io.border,
            },
        ),
        Command::Median { io, ksize } => run_filter(&io, &Op::Median { ksize }),
        Command::Bilateral {
            io,
            d,
            sigma_color,
            sigma_space,
        } => run_filter(
            &io,
            &Op::Bilateral {
                d,
                sigma_color,
                sigma_space,
                border: io.border,
            },
        ),
        Command::Sobel {
            io,
            dx,
            dy,
            ksize,
            scale,
            magnitude,
        } => run_filter(
            &io,
            &if magnitude {
                Op::Magnitude {
                    ksize,
                    scale,
                    border: io.border,
                }
            } else {
                Op::Sobel {
                    dx,
                    dy,
                    ksize,
                    scale,
                    border: io.border,
                }
            },
        ),
        Command::Pyramid {
            input,
            output,
            levels,
            laplacian,
            format,
            border,
        } => features::pyramid(&input, levels, laplacian, &output, format, border),
        Command::Blend {
            a,
            b,
            mask,
            output,
            levels,
            border,
        } => features::blend(&a, &b, &mask, &output, levels, border),
        Command::Canny {
            input,
            output,
            low,
            high,
            l2,
            ksize,
            blur,
        } => features::canny(
            &input,
            &output,
            &gpucv::edges::Canny {
                low,
                high,
                aperture: ksize,
                l2,
                blur,
            },
        ),
        Command::Match {
            image,
            template,
            output,
            method,
            top,
            min_dist,
            levels,
        } => features::match_template(&image, &template, &output, method, top, min_dist, levels),
        Command::Stereo {
            left,
            right,
            output,
            min_disp,
            max_disp,
            census,
            symmetric,
            paths,
            p1,
            p2,
            p2_gradient,
            subpixel,
            lr_check,
            no_lr_check,
            uniqueness,
            no_median,
            fill,
            color,
            calib,
            depth,
            rectify,
        } => stereo::stereo(
            &left,
            &right,
            &output,
            &stereo::params(
                min_disp,
                max_disp,
                census,
                symmetric,
                paths,
                p1,
                p2,
                p2_gradient,
                subpixel,
                uniqueness,
                (!no_lr_check).then_some(lr_check),
                !no_median,
                fill,
            ),
            &stereo::Outputs {
                color: color.as_deref(),
                calib: calib.as_deref(),
                depth: depth.as_deref(),
                rectify: rectify.as_deref(),
            },
        ),
        Command::Corners {
            input,
            output,
            max,
            quality,
            min_dist,
            block,
            harris,
        } => features::corners(
            &input,
            output.as_deref(),
            &gpucv::features::GoodFeatures {
                max_corners: max,
                quality_level: quality,
                min_distance: min_dist,
                block_size: block,
                response: match harris {
                    Some(k) => gpucv::features::Response::Harris { k },
                    None => gpucv::features::Response::MinEigen,
                },
            },
        ),
        Command::Flow {
            a,
            b,
            output,
            levels,
            win,
            iters,
            color,
        } => features::flow(
            &a,
            &b,
            &output,
            &gpucv::flow::DenseParams {
                max_level: levels,
                win_size: win,
                iters,
                ..Default::default()
            },
            color.as_deref(),
        ),
        Command::Track {
            frames,
            output,
            max,
            overlay,
            points,
            fb,
        } => features::track(
            &frames,
            &output,
            &gpucv::flow::TrackerParams {
                max_tracks: max,
                lk: gpucv::flow::LkParams {
                    forward_backward: (fb != 0.0).then_some(fb),
                    ..Default::default()
                },
                top_up: points.is_none(),
                ..Default::default()
            },
            overlay.as_deref(),
            points.as_deref(),
        ),
        Command::Resize {
            io,
            size,
            scale,
            interp,
        } => run_filter(
            &io,
            &Op::Resize {
                size: size.map_or_else(
                    || geometry::Size::Scale(scale.unwrap_or(1.0)),
                    geometry::Size::Pixels,
                ),
                interp,
            },
        ),
        Command::Warp {
            io,
            affine,
            homography,
            size,
            inverse,
            interp,
        } => geometry::warp_matrix(affine.as_deref(), homography.as_deref()).and_then(|m| {
            run_filter(
                &io,
                &Op::Warp {
                    matrix: m,
                    size,
                    inverse,
                    interp,
                    border: io.border,
                },
            )
        }),
        Command::Undistort {
            input,
            output,
            camera,
            interp,
        } => gpucv::geometry::Camera::read(&camera).and_then(|cam| {
            run_filter(
                &Io {
                    input,
                    output,
                    border: Border::Constant(0.0),
                },
                &Op::Undistort {
                    camera: cam,
                    interp,
                },
            )
        }),
        Command::Rectify {
            left,
            right,
            calib,
            output,
            format,
            interp,
        } => geometry::rectify(&left, &right, &calib, &output, &format, interp),
        Command::Gray { io, rec709 } => run_filter(
            &io,
            &Op::Gray {
                luma: if rec709 { Luma::Rec709 } else { Luma::Rec601 },
            },
        ),
    }
}

fn main() -> ExitCode {
    // Mesa's Vulkan drivers probe Wayland when they load; without XDG_RUNTIME_DIR libwayland
    // prints an error line on every run. A folder with no display socket makes the probe fail
    // quietly, which is all a headless tool needs. Done first, while this is the only thread.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
    {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp
                    | clap::error::ErrorKind::DisplayVersion
                    | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            let _ = e.print();
            return if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
        Err(e) => {
            // One line: clap's first line, without the usage block.
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            eprintln!("gpucv: {first} (see gpucv --help)");
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gpucv: {e}");
            ExitCode::from(1)
        }
    }
}
