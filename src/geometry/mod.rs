//! Geometric transforms and the camera model. On the GPU: `cv2.resize` (nearest, bilinear,
//! bicubic, area) and one warp kernel for `cv2.warpAffine`, `cv2.warpPerspective`, `cv2.remap`
//! and `cv2.undistort` / `initUndistortRectifyMap` + `remap` (nearest, bilinear or bicubic,
//! every border mode of the core). On the host (f64, glam): the pinhole camera with
//! Brown-Conrady distortion ([`Camera`]), `cv2.stereoRectify` ([`stereo_rectify`]) and
//! homographies from point pairs, the normalised DLT and RANSAC ([`find_homography`],
//! [`find_homography_ransac`]).
//!
//! Sampling follows OpenCV's pixel-centre convention: pixel (x, y) is the point (x, y), the
//! image spans [-0.5, w - 0.5]. gpucv samples at the f32 source position. OpenCV 5.1's float
//! warpAffine / warpPerspective / remap agree with it within 0.004 (0..255 images);
//! `cv2.undistort` goes through fixed-point maps that round positions to 1/32 pixel, so it
//! differs by up to the image's change over 1/64 pixel per axis.

mod calib_file;
mod camera;
mod essential;
mod fundamental;
mod homography;
mod lm;
mod lo;
mod magsac;
mod ransac;
mod rectify;

pub use camera::{Camera, Distortion};
pub use essential::{essential_5point, find_essential_ransac, recover_pose, Essential, Pose};
pub use fundamental::{
    correspond_epilines, epipolar_error2, find_fundamental_lmeds, find_fundamental_ransac,
    fundamental_7point, fundamental_8point, Fundamental,
};
pub(crate) use homography::jacobi;
pub use homography::{apply_homography, find_homography, find_homography_ransac, Ransac};
pub(crate) use lm::levenberg_marquardt;
pub(crate) use ransac::LossTable;
pub use rectify::{stereo_rectify, Rectification, StereoRig};

use glam::{DMat3, DVec3};

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{Complex, FloatPixel, GpuImage};
use crate::kernels::{Kernel, PixelKind, Spec};
use crate::recording::{Recorder, WholeImage};

/// What a warp's images must fit in, for the error when they do not.
const WARP_BINDING: &str = "max_storage_buffer_binding_size (a warp keeps an image in one binding)";

/// Interpolation, as OpenCV's `INTER_*`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interp {
    /// `INTER_NEAREST`.
    Nearest,
    /// `INTER_LINEAR` (the default).
    #[default]
    Bilinear,
    /// `INTER_CUBIC` (Keys, a = -0.75).
    Bicubic,
    /// `INTER_AREA`: resize only (the warps take it as bilinear, as OpenCV does).
    Area,
}

impl Interp {
    /// Parses `nearest`, `linear`/`bilinear`, `cubic`/`bicubic`, `area`.
    pub fn parse(s: &str) -> Option<Interp> {
        Some(match s.to_ascii_lowercase().as_str() {
            "nearest" | "nn" => Interp::Nearest,
            "linear" | "bilinear" => Interp::Bilinear,
            "cubic" | "bicubic" => Interp::Bicubic,
            "area" => Interp::Area,
            _ => return None,
        })
    }

    fn code(self) -> u32 {
        match self {
            Interp::Nearest => 0,
            Interp::Bilinear | Interp::Area => 1,
            Interp::Bicubic => 2,
        }
    }
}

/// A 2x3 affine matrix, row-major: `x' = m[0][0] x + m[0][1] y + m[0][2]`, ...
pub type Affine = [[f64; 3]; 2];

/// The inverse of a 2x3 affine matrix (`cv2.invertAffineTransform`), or an error if singular.
pub fn invert_affine(m: &Affine) -> Result<Affine> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if det.abs() <= f64::EPSILON * (m[0][0].abs() + m[1][1].abs()).max(1.0) || !det.is_finite() {
        return Err(Error::param(
            "matrix",
            "the affine matrix is singular (its 2x2 part has no inverse)",
        ));
    }
    let (a, b, c, d) = (m[1][1] / det, -m[0][1] / det, -m[1][0] / det, m[0][0] / det);
    Ok([
        [a, b, -(a * m[0][2] + b * m[1][2])],
        [c, d, -(c * m[0][2] + d * m[1][2])],
    ])
}

/// The inverse of a 3x3 matrix given row-major, or an error if singular.
pub fn invert_homography(h: &[[f64; 3]; 3]) -> Result<[[f64; 3]; 3]> {
    let m = mat3(h);
    let det = m.determinant();
    let scale = m.to_cols_array().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-12 * scale.powi(3).max(f64::MIN_POSITIVE) {
        return Err(Error::param("matrix", "the 3x3 matrix is singular"));
    }
    Ok(rows(&m.inverse()))
}

/// A glam matrix from rows (row-major arrays, as OpenCV prints them).
pub fn mat3_of(r: &[[f64; 3]; 3]) -> DMat3 {
    mat3(r)
}

/// Rows of a glam matrix.
pub fn rows_of(m: &DMat3) -> [[f64; 3]; 3] {
    rows(m)
}

pub(crate) fn mat3(r: &[[f64; 3]; 3]) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(r[0][0], r[1][0], r[2][0]),
        DVec3::new(r[0][1], r[1][1], r[2][1]),
        DVec3::new(r[0][2], r[1][2], r[2][2]),
    )
}

/// Rows of a glam matrix.
pub(crate) fn rows(m: &DMat3) -> [[f64; 3]; 3] {
    [
        m.row(0).to_array(),
        m.row(1).to_array(),
        m.row(2).to_array(),
    ]
}

fn check_size(w: u32, h: u32) -> Result<()> {
    if w == 0 || h == 0 {
        return Err(Error::InvalidSize {
            width: w,
            height: h,
            message: "the output size must be positive".into(),
        });
    }
    Ok(())
}

/// The view [`Recorder::undistort_rectify`] renders: a distortion-free camera `k` (row-major
/// 3x3) turned by `r` from the source camera, `size` pixels (`initUndistortRectifyMap`'s R, P
/// and size).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Rotation from the source camera's frame to the view's, row-major.
    pub r: [[f64; 3]; 3],
    /// The view's intrinsics, row-major (the left 3x3 of a rectified P).
    pub k: [[f64; 3]; 3],
    /// Output width and height.
    pub size: (u32, u32),
}

/// What the warp kernel maps each output pixel through.
enum Mapping<'a> {
    /// Rows of the inverse (output to source) matrix; perspective divides by the third row.
    Matrix([[f64; 3]; 3], bool),
    Map(&'a GpuImage<Complex>),
    Camera {
        inv: [[f64; 3]; 3],
        cam: [f64; 4],
        dist: Distortion,
    },
}

impl Recorder<'_> {
    /// `cv2.resize(src, (width, height), interpolation)` on float images: OpenCV's pixel
    /// centres, edge handling and area weights (see `shaders/geometry/resize.wgsl`).
    pub fn resize<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        width: u32,
        height: u32,
        interp: Interp,
    ) -> Result<GpuImage<P>> {
        check_size(width, height)?;
        let sx = f64::from(src.width()) / f64::from(width);
        let sy = f64::from(src.height()) / f64::from(height);
        let mode = match interp {
            Interp::Nearest => 0u32,
            Interp::Bilinear => 1,
            Interp::Bicubic => 2,
            Interp::Area if sx >= 1.0 && sy >= 1.0 => 3,
            Interp::Area => 4,
        };
        let words: [u32; 8] = [
            src.width(),
            src.height(),
            width,
            height,
            mode,
            0,
            (sx as f32).to_bits(),
            (sy as f32).to_bits(),
        ];
        // CPU adapters take the bilinear modes 4 x RESIZE_ROWS outputs an invocation where the
        // image grows down or shrinks by less than half, each source row read once for the
        // output rows that share it (ORB's pyramid, 1 / 1.2 a level: 31.5 -> 14.6 ms for
        // seven levels of 1080p grey on lavapipe); GPUs, shrinking to half or more and the
        // other modes one output an invocation (halving shares no rows between output rows:
        // the stream was slower there, 27 ms against 19 ms for RGBA 1920x1080 to half).
        let streamed = self.gpu.shape() == crate::gpu::KernelShape::Cpu
            && matches!(mode, 1 | 4)
            && 2 * height > src.height();
        let (kernel, block) = if streamed {
            (Kernel::ResizeLinearStream, (4, RESIZE_ROWS))
        } else {
            (Kernel::Resize, (1, 1))
        };
        self.whole_image_pass(
            WholeImage {
                label: "resize",
                kernel,
                holds: WARP_BINDING,
                block,
            },
            src,
            (width, height),
            &words,
            &[],
        )
    }

    /// `cv2.warpAffine(src, m, (width, height), flags=interp, borderMode=border)`: `m` maps
    /// source to output, or output to source with `inverse` (`WARP_INVERSE_MAP`).
    pub fn warp_affine<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        m: &Affine,
        (width, height): (u32, u32),
        interp: Interp,
        border: Border,
        inverse: bool,
    ) -> Result<GpuImage<P>> {
        let inv = if inverse { *m } else { invert_affine(m)? };
        let full = [inv[0], inv[1], [0.0, 0.0, 1.0]];
        self.warp(
            src,
            Mapping::Matrix(full, false),
            (width, height),
            interp,
            border,
        )
    }

    /// `cv2.warpPerspective(src, h, (width, height), flags=interp, borderMode=border)`: `h`
    /// (row-major 3x3) maps source to output, or output to source with `inverse`.
    pub fn warp_perspective<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        h: &[[f64; 3]; 3],
        (width, height): (u32, u32),
        interp: Interp,
        border: Border,
        inverse: bool,
    ) -> Result<GpuImage<P>> {
        let inv = if inverse {
            invert_homography(h)?;
            *h
        } else {
            invert_homography(h)?
        };
        self.warp(
            src,
            Mapping::Matrix(inv, true),
            (width, height),
            interp,
            border,
        )
    }

    /// `cv2.remap(src, map, None, interp, borderMode=border)` with a two-channel float map:
    /// output pixel (x, y) reads the source at `map[y][x]`; the output has the map's size.
    pub fn remap<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        map: &GpuImage<Complex>,
        interp: Interp,
        border: Border,
    ) -> Result<GpuImage<P>> {
        let size = (map.width(), map.height());
        self.input(map, "remap (the map)")?;
        self.warp(src, Mapping::Map(map), size, interp, border)
    }

    /// `cv2.initUndistortRectifyMap(K, dist, R, P, size)` + `cv2.remap`: the output is the
    /// image the distortion-free `view` would see; `cv2.undistort(src, K, dist, None, newK)`
    /// with its rotation the identity. Pixels that fall
    /// outside the source read `border` (OpenCV's undistort: constant 0).
    pub fn undistort_rectify<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        camera: &Camera,
        view: &View,
        interp: Interp,
        border: Border,
    ) -> Result<GpuImage<P>> {
        let m = mat3(&view.k) * mat3(&view.r);
        if m.determinant().abs() <= 1e-12 || !m.determinant().is_finite() {
            return Err(Error::param(
                "camera",
                "the new camera matrix times the rotation is singular",
            ));
        }
        let k = &camera.k;
        self.warp(
            src,
            Mapping::Camera {
                inv: rows(&m.inverse()),
                cam: [k[0][0], k[1][1], k[0][2], k[1][2]],
                dist: camera.dist,
            },
            view.size,
            interp,
            border,
        )
    }

    /// `cv2.undistort(src, K, dist)`: the same camera without its lens distortion.
    pub fn undistort<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        camera: &Camera,
        interp: Interp,
    ) -> Result<GpuImage<P>> {
        let view = View {
            r: rows(&DMat3::IDENTITY),
            k: camera.k,
            size: (src.width(), src.height()),
        };
        self.undistort_rectify(src, camera, &view, interp, Border::Constant(0.0))
    }

    fn warp<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        mapping: Mapping<'_>,
        (width, height): (u32, u32),
        interp: Interp,
        border: Border,
    ) -> Result<GpuImage<P>> {
        check_size(width, height)?;
        let f = |v: f64| (v as f32).to_bits();
        let mut words = vec![
            src.width(),
            src.height(),
            width,
            height,
            0,
            interp.code(),
            border.code(),
            0,
        ];
        words.extend(border.value().map(f32::to_bits));
        let (mode, m, cam, dist) = match &mapping {
            Mapping::Matrix(m, persp) => (u32::from(*persp), *m, [0.0; 4], Distortion::default()),
            Mapping::Map(_) => (2, [[0.0; 3]; 3], [0.0; 4], Distortion::default()),
            Mapping::Camera { inv, cam, dist } => (3, *inv, *cam, *dist),
        };
        words[4] = mode;
        for r in &m {
            words.extend([f(r[0]), f(r[1]), f(r[2]), 0]);
        }
        words.extend(cam.map(f));
        words.extend([f(dist.k1), f(dist.k2), f(dist.p1), f(dist.p2)]);
        words.extend([f(dist.k3), 0, 0, 0]);
        // The warp kernel always binds a map: the source itself when it maps by a matrix.
        let map = match mapping {
            Mapping::Map(m) => m.binding(),
            _ => src.binding(),
        };
        self.whole_image_pass(
            WholeImage {
                label: "warp",
                kernel: Kernel::Warp,
                holds: WARP_BINDING,
                block: (1, 1),
            },
            src,
            (width, height),
            &words,
            &[map],
        )
    }
}

/// Rows of outputs an invocation of `geometry/resize_linear_stream` owns (CPU adapters).
const RESIZE_ROWS: u32 = 16;

/// Every specialisation of the geometry kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs = Vec::new();
    for px in [PixelKind::Gray, PixelKind::Rgba] {
        for k in [Kernel::Resize, Kernel::Warp] {
            specs.push((k, Spec::px(px)));
        }
        specs.push((
            Kernel::ResizeLinearStream,
            crate::recording::whole_image_spec(px, (4, RESIZE_ROWS)),
        ));
    }
    for k in [
        Kernel::RansacHypotheses,
        Kernel::RansacScore,
        Kernel::FundamentalHypotheses,
        Kernel::FundamentalScore,
        Kernel::EssentialScore,
        Kernel::EssentialHypotheses,
    ] {
        specs.push((k, Spec::plain()));
    }
    specs
}
