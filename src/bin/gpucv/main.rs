//! The `gpucv` command line: filters on image files, FFT spectra and frequency-domain
//! filtering, `info`, `demo` and `bench`.
//!
//! This file holds the top-level parser, the list of commands and the dispatch. Each family
//! of commands lives in a module of its own with its arguments and the function that runs
//! it: `filters` (blur, conv, box, median, bilateral, sobel, gray), `frequency` (fft, fftconv,
//! hybrid, swap-phase), `pyramid` (pyramid, blend), `edges` (canny), `matching` (match),
//! `features` (corners), `flow` (flow, track), `stereo`, `geometry` (resize, warp, undistort,
//! rectify) and `tools` (info, demo, bench). `args` holds the arguments and value parsers
//! several commands share, `files` the image reading, output checks and kernel files.

mod args;
mod calib;
mod cluster;
mod edges;
mod features;
mod files;
mod filters;
mod flow;
mod frequency;
mod geometry;
mod hough;
mod matching;
mod pyramid;
mod stereo;
mod stitch;
mod tools;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use gpucv::Result;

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

#[derive(Subcommand)]
enum Command {
    /// Adapter, backend, driver, limits and features.
    Info,
    /// Run every pipeline on built-in samples; write the results and print GPU times.
    Demo(tools::DemoArgs),
    /// Time every kernel with GPU timestamps against the adapter's copy bandwidth.
    Bench(tools::BenchArgs),
    /// Gaussian blur (cv2.GaussianBlur).
    Blur(filters::BlurArgs),
    /// 2D correlation with a kernel (cv2.filter2D: not flipped, anchor at the centre); kernels
    /// above 15x15 taps (or wider than 31) run through the FFT.
    Conv(filters::ConvArgs),
    /// Box filter (cv2.boxFilter).
    Box(filters::BoxArgs),
    /// Median filter, 3x3 or 5x5 (cv2.medianBlur).
    Median(filters::MedianArgs),
    /// Bilateral filter (cv2.bilateralFilter).
    Bilateral(filters::BilateralArgs),
    /// Centred log(1 + |F|) spectrum (fftshift) of an image's grey levels; PFM keeps the
    /// values, PNG is stretched to 0..255.
    Fft(frequency::FftArgs),
    /// Correlation through the FFT (cv2.filter2D semantics, any odd kernel size up to 1025),
    /// with a kernel file or a Gaussian of --sigma pixels (cv2.GaussianBlur).
    Fftconv(frequency::FftconvArgs),
    /// Hybrid image (Oliva et al. 2006): A low-passed plus B high-passed, same size.
    Hybrid(frequency::HybridArgs),
    /// The phase of A's spectrum with the magnitude of B's, transformed back (same size).
    SwapPhase(frequency::SwapPhaseArgs),
    /// Sobel derivative (cv2.Sobel, float output; colour per channel), or with --magnitude the
    /// L2 gradient magnitude of the grey levels (Rec. 601 for colour).
    Sobel(filters::SobelArgs),
    /// Gaussian (cv2.pyrDown) or Laplacian pyramid: writes DIR/level0 ... level{N-1}.
    Pyramid(pyramid::PyramidArgs),
    /// Pyramid blending: A where MASK is white, B where it is black, seamlessly joined.
    Blend(pyramid::BlendArgs),
    /// Canny edges (cv2.Canny): 255 on edges, 0 elsewhere; colour is taken as Rec. 601 grey.
    Canny(edges::CannyArgs),
    /// Hough lines of an edge map (cv2.HoughLines): `rho theta_radians votes` per line,
    /// strongest first; --segments for cv2.HoughLinesP's `x1 y1 x2 y2`.
    Lines(hough::LinesArgs),
    /// Circles of an image (cv2.HoughCircles, HOUGH_GRADIENT): `x y radius` per line,
    /// strongest first.
    Circles(hough::CirclesArgs),
    /// Colour quantisation by k-means (cv2.kmeans on the pixels, k-means++): writes the
    /// quantised image and prints `compactness C`.
    Kmeans(cluster::KmeansArgs),
    /// Connected components of the non-zero pixels (cv2.connectedComponentsWithStats): writes
    /// the label map and prints `components N` (the background not counted).
    Components(cluster::ComponentsArgs),
    /// Mean-shift filtering of a colour image (cv2.pyrMeanShiftFiltering): writes the
    /// filtered image; --labels also segments it and prints `segments N`.
    Meanshift(cluster::MeanshiftArgs),
    /// Template matching (cv2.matchTemplate): writes the score map and prints the best
    /// positions as `x y score scale`, one per line, best first.
    Match(matching::MatchArgs),
    /// Disparity of a rectified stereo pair: census transform and semi-global matching.
    /// Writes the left view's disparity in pixels (PFM: float32, invalid = +inf).
    Stereo(stereo::StereoArgs),
    /// Corners to track (cv2.goodFeaturesToTrack): x,y,response per line, best first.
    Corners(features::CornersArgs),
    /// Scale-invariant keypoints and descriptors (cv2.SIFT): x,y,size,angle,response,octave
    /// per line, sorted by position.
    Features(features::FeaturesArgs),
    /// The homography mapping A onto B from SIFT matches (ratio test, RANSAC): three lines of
    /// H, then `inliers N`.
    Homography(features::HomographyArgs),
    /// The fundamental matrix of two views of a scene with depth, from SIFT matches (ratio
    /// test, RANSAC on 7-point samples): three lines of F, then `inliers N`.
    Fundamental(features::FundamentalArgs),
    /// A panorama from overlapping views (plane, cylinder or sphere): SIFT matches, RANSAC
    /// homographies, a spanning tree from a reference view, the cameras' focal length and
    /// rotations adjusted, exposure gains, multi-band or feather blending.
    Stitch(stitch::StitchArgs),
    /// Dense optical flow (dense inverse search or Lucas-Kanade) from A to B, as a Middlebury
    /// .flo file.
    Flow(flow::FlowArgs),
    /// Corner tracks over a sequence (sparse LK with the forward-backward check; new corners
    /// where tracks are lost): writes track,frame,x,y per line.
    Track(flow::TrackArgs),
    /// Resize (cv2.resize): --size WxH or --scale S; --interp nearest|linear|cubic|area.
    Resize(geometry::ResizeArgs),
    /// Affine or perspective warp (cv2.warpAffine / cv2.warpPerspective): the matrix maps the
    /// input to the output (--inverse: the output to the input).
    Warp(geometry::WarpArgs),
    /// Remove lens distortion (cv2.undistort) with a camera file (JSON or OpenCV YAML: K, dist).
    Undistort(geometry::UndistortArgs),
    /// Rectify a calibrated stereo pair (cv2.stereoRectify + initUndistortRectifyMap + remap):
    /// writes DIR/left.EXT, DIR/right.EXT and DIR/rectification.json (R1, R2, P1, P2, Q).
    Rectify(geometry::RectifyArgs),
    /// Calibrate a camera from chessboard views (cv2.findChessboardCorners, cornerSubPix,
    /// calibrateCamera): writes the camera file `undistort --camera` reads; prints `rms R`.
    Calibrate(calib::CalibrateArgs),
    /// Calibrate a stereo rig from views of a chessboard in both cameras (cv2.stereoCalibrate):
    /// writes the file `rectify --calib` reads; prints `rms R`.
    StereoCalibrate(calib::StereoCalibrateArgs),
    /// Colour to grey (Rec. 601 as cv2.cvtColor; --rec709 for Rec. 709).
    Gray(filters::GrayArgs),
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Info => tools::info(),
        Command::Demo(args) => args.run(),
        Command::Bench(args) => args.run(),
        Command::Blur(args) => args.run(),
        Command::Conv(args) => args.run(),
        Command::Box(args) => args.run(),
        Command::Median(args) => args.run(),
        Command::Bilateral(args) => args.run(),
        Command::Fft(args) => args.run(),
        Command::Fftconv(args) => args.run(),
        Command::Hybrid(args) => args.run(),
        Command::SwapPhase(args) => args.run(),
        Command::Sobel(args) => args.run(),
        Command::Pyramid(args) => args.run(),
        Command::Blend(args) => args.run(),
        Command::Canny(args) => args.run(),
        Command::Lines(args) => args.run(),
        Command::Circles(args) => args.run(),
        Command::Kmeans(args) => args.run(),
        Command::Components(args) => args.run(),
        Command::Meanshift(args) => args.run(),
        Command::Match(args) => args.run(),
        Command::Stereo(args) => args.run(),
        Command::Corners(args) => args.run(),
        Command::Features(args) => args.run(),
        Command::Homography(args) => args.run(),
        Command::Fundamental(args) => args.run(),
        Command::Stitch(args) => args.run(),
        Command::Flow(args) => args.run(),
        Command::Track(args) => args.run(),
        Command::Resize(args) => args.run(),
        Command::Warp(args) => args.run(),
        Command::Undistort(args) => args.run(),
        Command::Rectify(args) => args.run(),
        Command::Calibrate(args) => args.run(),
        Command::StereoCalibrate(args) => args.run(),
        Command::Gray(args) => args.run(),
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
