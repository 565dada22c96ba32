//! `gpucv` for Python: numpy arrays in and out, OpenCV's function names and semantics, on the
//! same Rust library as the command line and the viewer (this crate converts and forwards).
//!
//! Arrays: uint8 or float32, `HxW` or `HxWxC` with C = 1, 3 or 4; three channels are BGR, as
//! cv2 reads them (the filters work per channel, so the order only matters for `cvtColor`).
//! A result has the input's dtype unless the cv2 function says otherwise (`Sobel` with
//! `CV_32F`, `Canny`'s uint8 edges); uint8 results are rounded half to even and saturated, as
//! OpenCV's `saturate_cast`. The GIL is released while the GPU works.

/// What every module imports: the array and Python types, the library's, and the conversions.
mod prelude {
    pub(crate) use std::borrow::Cow;
    pub(crate) use std::sync::{Arc, Mutex, OnceLock};

    pub(crate) use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
    pub(crate) use pyo3::exceptions::{
        PyMemoryError, PyOSError, PyRuntimeError, PyTypeError, PyValueError,
    };
    pub(crate) use pyo3::prelude::*;
    pub(crate) use pyo3::types::PyDict;

    pub(crate) use gpucv::{Border, GpuImage, Gray, Luma, Recorder, Rgba, Rgba8};

    pub(crate) use crate::convert::*;
}

/// Applies a per-channel filter to grey or colour planes alike.
macro_rules! per_plane {
    ($img:expr, |$g:ident| $body:expr) => {
        match $img {
            Planes::Gray($g) => Planes::Gray($body),
            Planes::Rgba($g) => Planes::Rgba($body),
        }
    };
}

mod calib;
mod cluster;
mod context;
mod convert;
mod derivatives;
mod features;
mod filters;
mod flow;
mod frequency;
mod geometry;
mod hough;
mod io;
mod matching;
mod pca;
mod pyramid;
mod stereo;
mod stitch;

use prelude::*;
use {
    calib::*, cluster::*, context::*, derivatives::*, features::*, filters::*, flow::*,
    frequency::*, geometry::*, hough::*, io::*, matching::*, pca::*, pyramid::*, stereo::*,
    stitch::*,
};

/// gpucv's Python module (the package `gpucv` re-exports it).
#[pymodule]
fn _gpucv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyGpu>()?;
    m.add_class::<PyImage>()?;
    m.add_class::<PyRecording>()?;
    m.add_function(wrap_pyfunction!(gaussian_blur, m)?)?;
    m.add_function(wrap_pyfunction!(hough_lines, m)?)?;
    m.add_function(wrap_pyfunction!(hough_lines_with_accumulator, m)?)?;
    m.add_function(wrap_pyfunction!(hough_lines_p, m)?)?;
    m.add_function(wrap_pyfunction!(hough_circles, m)?)?;
    m.add_function(wrap_pyfunction!(kmeans, m)?)?;
    m.add_function(wrap_pyfunction!(set_rng_seed, m)?)?;
    m.add_function(wrap_pyfunction!(connected_components, m)?)?;
    m.add_function(wrap_pyfunction!(connected_components_with_stats, m)?)?;
    m.add_function(wrap_pyfunction!(pyr_mean_shift_filtering, m)?)?;
    m.add_function(wrap_pyfunction!(find_chessboard_corners, m)?)?;
    m.add_function(wrap_pyfunction!(corner_sub_pix, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_camera, m)?)?;
    m.add_function(wrap_pyfunction!(stereo_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(pca_compute, m)?)?;
    m.add_function(wrap_pyfunction!(pca_compute2, m)?)?;
    m.add_function(wrap_pyfunction!(pca_project, m)?)?;
    m.add_function(wrap_pyfunction!(pca_back_project, m)?)?;
    m.add_function(wrap_pyfunction!(box_filter, m)?)?;
    m.add_function(wrap_pyfunction!(blur, m)?)?;
    m.add_function(wrap_pyfunction!(filter_2d, m)?)?;
    m.add_function(wrap_pyfunction!(median_blur, m)?)?;
    m.add_function(wrap_pyfunction!(bilateral_filter, m)?)?;
    m.add_function(wrap_pyfunction!(cvt_color, m)?)?;
    m.add_function(wrap_pyfunction!(sobel, m)?)?;
    m.add_function(wrap_pyfunction!(scharr, m)?)?;
    m.add_function(wrap_pyfunction!(laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(canny, m)?)?;
    m.add_function(wrap_pyfunction!(pyr_down, m)?)?;
    m.add_function(wrap_pyfunction!(pyr_up, m)?)?;
    m.add_function(wrap_pyfunction!(resize, m)?)?;
    m.add_function(wrap_pyfunction!(warp_affine, m)?)?;
    m.add_function(wrap_pyfunction!(warp_perspective, m)?)?;
    m.add_function(wrap_pyfunction!(match_template, m)?)?;
    m.add_function(wrap_pyfunction!(good_features_to_track, m)?)?;
    m.add_function(wrap_pyfunction!(calc_optical_flow_pyr_lk, m)?)?;
    m.add_class::<PyStereo>()?;
    m.add_class::<PyBfMatcher>()?;
    m.add_class::<PySift>()?;
    m.add_class::<PyKeyPoint>()?;
    m.add_function(wrap_pyfunction!(sift_create, m)?)?;
    m.add_class::<PyOrb>()?;
    m.add_function(wrap_pyfunction!(orb_create, m)?)?;
    m.add_class::<PyStitcher>()?;
    m.add_function(wrap_pyfunction!(stitcher_create, m)?)?;
    m.add_class::<PyDMatch>()?;
    m.add_function(wrap_pyfunction!(imread, m)?)?;
    m.add_function(wrap_pyfunction!(sep_filter_2d, m)?)?;
    m.add_function(wrap_pyfunction!(build_pyramid, m)?)?;
    m.add_function(wrap_pyfunction!(corner_min_eigen_val, m)?)?;
    m.add_function(wrap_pyfunction!(corner_harris, m)?)?;
    m.add_function(wrap_pyfunction!(fft2, m)?)?;
    m.add_function(wrap_pyfunction!(rfft2, m)?)?;
    m.add_function(wrap_pyfunction!(find_homography, m)?)?;
    m.add_function(wrap_pyfunction!(find_fundamental_mat, m)?)?;
    m.add_function(wrap_pyfunction!(compute_correspond_epilines, m)?)?;
    m.add_function(wrap_pyfunction!(find_essential_mat, m)?)?;
    m.add_function(wrap_pyfunction!(recover_pose, m)?)?;
    m.add_function(wrap_pyfunction!(dense_optical_flow, m)?)?;
    m.add_class::<PyDis>()?;
    m.add_function(wrap_pyfunction!(dis_optical_flow_create, m)?)?;
    m.add_function(wrap_pyfunction!(imwrite, m)?)?;
    m.add_function(wrap_pyfunction!(dft, m)?)?;
    m.add_function(wrap_pyfunction!(idft, m)?)?;
    m.add_function(wrap_pyfunction!(hybrid_image, m)?)?;
    m.add_function(wrap_pyfunction!(log_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(phase_spectrum, m)?)?;
    m.add_function(wrap_pyfunction!(remap, m)?)?;
    m.add_function(wrap_pyfunction!(undistort, m)?)?;
    m.add_function(wrap_pyfunction!(undistort_rectify, m)?)?;
    m.add_function(wrap_pyfunction!(stereo_rectify, m)?)?;
    m.add_function(wrap_pyfunction!(pyramid_blend, m)?)?;
    m.add_function(wrap_pyfunction!(disparity_to_depth, m)?)?;
    m.add_function(wrap_pyfunction!(flow_to_color, m)?)?;
    m.add_function(wrap_pyfunction!(read_optical_flow, m)?)?;
    m.add_function(wrap_pyfunction!(write_optical_flow, m)?)?;
    Ok(())
}
