//! Derivatives and edges: Sobel, Scharr, Laplacian and Canny.

use crate::prelude::*;

/// cv2.Sobel(src, ddepth, dx, dy, ksize=3, scale=1, delta=0, borderType): ksize 1, 3, 5, 7 or
/// -1 (Scharr); ddepth CV_32F.
#[pyfunction]
#[pyo3(name = "Sobel", signature = (src, ddepth, dx, dy, dst=None, ksize=3, scale=1.0, delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn sobel<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    dx: u32,
    dy: u32,
    dst: Option<&Bound<'py, PyAny>>,
    ksize: i32,
    scale: f64,
    delta: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let out = derivative_depth(ddepth, "Sobel")?;
    apply(
        py,
        src,
        out,
        sobel_op(dx, dy, ksize, scale, delta, borderType)?,
    )
}

pub(crate) fn sobel_op(
    dx: u32,
    dy: u32,
    ksize: i32,
    scale: f64,
    delta: f64,
    border_type: i32,
) -> PyResult<Op> {
    if delta != 0.0 {
        return Err(PyValueError::new_err("Sobel: gpucv takes delta 0"));
    }
    let b = border(border_type)?;
    let s = scale as f32;
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec.sobel(&g, dx, dy, ksize, s, b)?))
    }))
}

/// cv2.Scharr(src, ddepth, dx, dy, scale=1, delta=0, borderType).
#[pyfunction]
#[pyo3(name = "Scharr", signature = (src, ddepth, dx, dy, dst=None, scale=1.0, delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn scharr<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    dx: u32,
    dy: u32,
    dst: Option<&Bound<'py, PyAny>>,
    scale: f64,
    delta: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    sobel(py, src, ddepth, dx, dy, dst, -1, scale, delta, borderType)
}

/// cv2.Laplacian(src, ddepth, ksize=1, scale=1, delta=0, borderType).
#[pyfunction]
#[pyo3(name = "Laplacian", signature = (src, ddepth, dst=None, ksize=1, scale=1.0, delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn laplacian<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    dst: Option<&Bound<'py, PyAny>>,
    ksize: u32,
    scale: f64,
    delta: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    if delta != 0.0 {
        return Err(PyValueError::new_err("Laplacian: gpucv takes delta 0"));
    }
    let out = derivative_depth(ddepth, "Laplacian")?;
    let b = border(borderType)?;
    let s = scale as f32;
    apply(py, src, out, move |rec, img| {
        Ok(per_plane!(img, |g| rec.laplacian(&g, ksize, s, b)?))
    })
}

/// cv2.Canny(image, threshold1, threshold2, apertureSize=3, L2gradient=False): a grey image,
/// 0/255 uint8 edges (thresholds on the 0..255 scale of the input).
#[pyfunction]
#[pyo3(name = "Canny", signature = (image, threshold1, threshold2, edges=None, apertureSize=3, L2gradient=false))]
#[allow(non_snake_case)]
pub(crate) fn canny<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    threshold1: f64,
    threshold2: f64,
    edges: Option<&Bound<'py, PyAny>>,
    apertureSize: u32,
    L2gradient: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = edges;
    apply(
        py,
        image,
        Some(true),
        canny_op(threshold1, threshold2, apertureSize, L2gradient),
    )
}

pub(crate) fn canny_op(low: f64, high: f64, aperture: u32, l2: bool) -> Op {
    let params = gpucv::edges::Canny::new(low, high)
        .aperture(aperture)
        .l2(l2);
    Box::new(move |rec, img| match img {
        Planes::Gray(g) => Ok(Planes::Gray(rec.canny(&g, &params)?)),
        Planes::Rgba(_) => Err(gpucv::Error::InvalidParameter {
            name: "image",
            message: "Canny takes a grey image (convert with cvtColor first)".into(),
        }),
    })
}
