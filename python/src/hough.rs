//! Hough transforms: HoughLines, HoughLinesWithAccumulator, HoughLinesP.

use crate::prelude::*;
use gpucv::hough::{HoughLines, HoughLinesP};

/// The rows as an array of `shape(n)`, as cv2 5 shapes them (empty where none were found).
fn rows_of<'py, T: numpy::Element>(
    py: Python<'py>,
    flat: Vec<T>,
    c: usize,
    shape: fn(usize) -> Vec<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = flat.len() / c;
    Ok(PyArray1::from_vec(py, flat).reshape(shape(n))?.into_any())
}

fn lines_params(
    rho: f64,
    theta: f64,
    threshold: i64,
    srn: f64,
    stn: f64,
    min_theta: f64,
    max_theta: f64,
) -> PyResult<HoughLines> {
    if srn != 0.0 || stn != 0.0 {
        return Err(PyValueError::new_err(
            "HoughLines: gpucv has the standard transform only (srn = stn = 0)",
        ));
    }
    Ok(HoughLines {
        min_theta,
        max_theta,
        ..HoughLines::new(rho, theta, threshold.max(0) as u32)
    })
}

fn lines_of(
    py: Python<'_>,
    image: &Bound<'_, PyAny>,
    params: HoughLines,
    what: &str,
) -> PyResult<Vec<gpucv::hough::Line>> {
    let px = grey_input(host_pixels(image)?, what)?;
    let gpu = default_gpu()?;
    py.detach(|| {
        let img = GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data)?;
        gpu.hough_lines(&img, &params)
    })
    .map_err(py_err)
}

/// cv2.HoughLines(image, rho, theta, threshold, lines=None, srn=0, stn=0, min_theta=0,
/// max_theta=pi): an edge map's lines as N x 1 x 2 float32 (rho, theta), strongest first;
/// None where there are none. The accumulator and its peaks are found on the GPU.
#[pyfunction]
#[pyo3(name = "HoughLines", signature = (image, rho, theta, threshold, lines=None, srn=0.0, stn=0.0, min_theta=0.0, max_theta=std::f64::consts::PI))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn hough_lines<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    rho: f64,
    theta: f64,
    threshold: i64,
    lines: Option<&Bound<'py, PyAny>>,
    srn: f64,
    stn: f64,
    min_theta: f64,
    max_theta: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = lines;
    let p = lines_params(rho, theta, threshold, srn, stn, min_theta, max_theta)?;
    let found = lines_of(py, image, p, "HoughLines")?;
    rows_of(
        py,
        found.iter().flat_map(|l| [l.rho, l.theta]).collect(),
        2,
        |n| vec![n, 1, 2],
    )
}

/// cv2.HoughLinesWithAccumulator: as HoughLines, N x 3 float32 (rho, theta, votes), as cv2's.
#[pyfunction]
#[pyo3(name = "HoughLinesWithAccumulator", signature = (image, rho, theta, threshold, lines=None, srn=0.0, stn=0.0, min_theta=0.0, max_theta=std::f64::consts::PI))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn hough_lines_with_accumulator<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    rho: f64,
    theta: f64,
    threshold: i64,
    lines: Option<&Bound<'py, PyAny>>,
    srn: f64,
    stn: f64,
    min_theta: f64,
    max_theta: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = lines;
    let p = lines_params(rho, theta, threshold, srn, stn, min_theta, max_theta)?;
    let found = lines_of(py, image, p, "HoughLinesWithAccumulator")?;
    rows_of(
        py,
        found
            .iter()
            .flat_map(|l| [l.rho, l.theta, l.votes as f32])
            .collect(),
        3,
        |n| vec![n, 3],
    )
}

/// cv2.HoughLinesP(image, rho, theta, threshold, lines=None, minLineLength=0, maxLineGap=0):
/// an edge map's segments as N x 4 int32 (x1, y1, x2, y2, as cv2 5 shapes them), in its order
/// (the transform is sequential and runs on the host).
#[pyfunction]
#[pyo3(name = "HoughLinesP", signature = (image, rho, theta, threshold, lines=None, minLineLength=0.0, maxLineGap=0.0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn hough_lines_p<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    rho: f64,
    theta: f64,
    threshold: i64,
    lines: Option<&Bound<'py, PyAny>>,
    minLineLength: f64,
    maxLineGap: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = lines;
    let px = grey_input(host_pixels(image)?, "HoughLinesP")?;
    let p = HoughLinesP {
        min_line_length: minLineLength,
        max_line_gap: maxLineGap,
        ..HoughLinesP::new(rho, theta, threshold.max(0) as u32)
    };
    let segs = py
        .detach(|| gpucv::hough::hough_segments(&px.data, px.width, px.height, &p))
        .map_err(py_err)?;
    rows_of(
        py,
        segs.iter().flat_map(|s| [s.x1, s.y1, s.x2, s.y2]).collect(),
        4,
        |n| vec![n, 4],
    )
}

/// cv2.HoughCircles(image, method, dp, minDist, circles=None, param1=100, param2=100,
/// minRadius=0, maxRadius=0) with HOUGH_GRADIENT (3): a grey image's circles as a
/// 1 x N x 3 float32 array (x, y, radius), strongest first; None where there are none, as cv2.
#[pyfunction]
#[pyo3(name = "HoughCircles", signature = (image, method, dp, minDist, circles=None, param1=100.0, param2=100.0, minRadius=0, maxRadius=0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn hough_circles<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    method: i32,
    dp: f64,
    minDist: f64,
    circles: Option<&Bound<'py, PyAny>>,
    param1: f64,
    param2: f64,
    minRadius: i32,
    maxRadius: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = circles;
    if method != 3 {
        return Err(PyValueError::new_err(format!(
            "HoughCircles: method {method} is not HOUGH_GRADIENT (3); gpucv has no HOUGH_GRADIENT_ALT"
        )));
    }
    let px = grey_input(host_pixels(image)?, "HoughCircles")?;
    let params = gpucv::hough::HoughCircles {
        param1,
        param2,
        min_radius: minRadius,
        max_radius: maxRadius,
        ..gpucv::hough::HoughCircles::new(dp, minDist)
    };
    let gpu = default_gpu()?;
    let found = py
        .detach(|| {
            let img = GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data)?;
            gpu.hough_circles(&img, &params)
        })
        .map_err(py_err)?;
    if found.is_empty() {
        return Ok(py.None().into_bound(py));
    }
    let n = found.len();
    let flat: Vec<f32> = found.iter().flat_map(|c| [c.x, c.y, c.radius]).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![1, n, 3])?
        .into_any())
}
