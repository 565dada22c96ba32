//! Smoothing and filtering: GaussianBlur, blur/boxFilter, filter2D, sepFilter2D, medianBlur,
//! bilateralFilter, and cvtColor to grey.

use crate::prelude::*;

pub(crate) fn gaussian_op(
    ksize: (i64, i64),
    sigma_x: f64,
    sigma_y: f64,
    border_type: i32,
) -> PyResult<Op> {
    if sigma_y != 0.0 && sigma_y != sigma_x {
        return Err(PyValueError::new_err(
            "GaussianBlur: gpucv blurs with one sigma for both axes (sigmaY 0 or sigmaX)",
        ));
    }
    let k = square(ksize, "GaussianBlur")?;
    let b = border(border_type)?;
    let sigma = sigma_x as f32;
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec.gaussian_blur(&g, k, sigma, b)?))
    }))
}

/// cv2.GaussianBlur(src, ksize, sigmaX, sigmaY=0, borderType=BORDER_REFLECT_101): a square
/// kernel (ksize (0, 0) derives it from sigma as OpenCV does); sigmaY must be 0 or sigmaX.
#[pyfunction]
#[pyo3(name = "GaussianBlur", signature = (src, ksize, sigmaX, dst=None, sigmaY=0.0, borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn gaussian_blur<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ksize: (i64, i64),
    sigmaX: f64,
    dst: Option<&Bound<'py, PyAny>>,
    sigmaY: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    apply(
        py,
        src,
        None,
        gaussian_op(ksize, sigmaX, sigmaY, borderType)?,
    )
}

/// cv2.boxFilter(src, ddepth, ksize, normalize=True, borderType): ddepth -1 (the input's).
#[pyfunction]
#[pyo3(name = "boxFilter", signature = (src, ddepth, ksize, dst=None, anchor=(-1, -1), normalize=true, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn box_filter<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    ksize: (i64, i64),
    dst: Option<&Bound<'py, PyAny>>,
    anchor: (i64, i64),
    normalize: bool,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    if anchor != (-1, -1) {
        return Err(PyValueError::new_err(
            "boxFilter: gpucv takes the centre anchor (-1, -1)",
        ));
    }
    let out = match ddepth {
        -1 => None,
        5 => Some(false),
        _ => {
            return Err(PyValueError::new_err(
                "boxFilter: ddepth must be -1 (the input's) or CV_32F (5)",
            ))
        }
    };
    let (kw, kh) = (
        u32::try_from(ksize.0).map_err(|_| PyValueError::new_err("boxFilter: ksize"))?,
        u32::try_from(ksize.1).map_err(|_| PyValueError::new_err("boxFilter: ksize"))?,
    );
    let b = border(borderType)?;
    apply(py, src, out, move |rec, img| {
        Ok(per_plane!(img, |g| rec.box_filter(&g, kw, kh, normalize, b)?))
    })
}

/// cv2.blur(src, ksize, borderType): the normalised box filter.
#[pyfunction]
#[pyo3(signature = (src, ksize, dst=None, anchor=(-1, -1), borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn blur<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ksize: (i64, i64),
    dst: Option<&Bound<'py, PyAny>>,
    anchor: (i64, i64),
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    box_filter(py, src, -1, ksize, dst, anchor, true, borderType)
}

/// cv2.filter2D(src, ddepth, kernel, borderType): correlation (not flipped), centre anchor.
#[pyfunction]
#[pyo3(name = "filter2D", signature = (src, ddepth, kernel, dst=None, anchor=(-1, -1), delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn filter_2d<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    kernel: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    anchor: (i64, i64),
    delta: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    if anchor != (-1, -1) || delta != 0.0 {
        return Err(PyValueError::new_err(
            "filter2D: gpucv takes the centre anchor and delta 0",
        ));
    }
    let out = match ddepth {
        -1 => None,
        5 => Some(false),
        _ => {
            return Err(PyValueError::new_err(
                "filter2D: ddepth must be -1 (the input's) or CV_32F (5)",
            ))
        }
    };
    let k = host_pixels(kernel)?;
    if k.channels != 1 {
        return Err(PyValueError::new_err("filter2D: the kernel is a 2D array"));
    }
    let k = gpucv::Kernel2d::new(k.width, k.height, k.data.into_owned()).map_err(py_err)?;
    let b = border(borderType)?;
    apply(py, src, out, move |rec, img| {
        Ok(per_plane!(img, |g| rec.filter2d(&g, &k, b)?))
    })
}

pub(crate) fn median_op(ksize: u32) -> Op {
    Box::new(move |rec, img| Ok(per_plane!(img, |g| rec.median_blur(&g, ksize)?)))
}

/// cv2.medianBlur(src, ksize): 3 or 5.
#[pyfunction]
#[pyo3(name = "medianBlur", signature = (src, ksize, dst=None))]
pub(crate) fn median_blur<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ksize: u32,
    dst: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    apply(py, src, None, median_op(ksize))
}

/// cv2.bilateralFilter(src, d, sigmaColor, sigmaSpace, borderType).
#[pyfunction]
#[pyo3(name = "bilateralFilter", signature = (src, d, sigmaColor, sigmaSpace, dst=None, borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn bilateral_filter<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    d: i32,
    sigmaColor: f64,
    sigmaSpace: f64,
    dst: Option<&Bound<'py, PyAny>>,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    apply(
        py,
        src,
        None,
        bilateral_op(d, sigmaColor, sigmaSpace, borderType)?,
    )
}

/// cv2.bilateralFilter's operation, as a module function and a recording run it.
pub(crate) fn bilateral_op(
    d: i32,
    sigma_color: f64,
    sigma_space: f64,
    border_type: i32,
) -> PyResult<Op> {
    let b = border(border_type)?;
    let (sc, ss) = (sigma_color as f32, sigma_space as f32);
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec.bilateral_filter(&g, d, sc, ss, b)?))
    }))
}

/// cv2.cvtColor(src, code) to grey: COLOR_BGR2GRAY (6), COLOR_RGB2GRAY (7), COLOR_BGRA2GRAY
/// (10), COLOR_RGBA2GRAY (11). uint8 input gives OpenCV's fixed-point integers bit for bit.
#[pyfunction]
#[pyo3(name = "cvtColor", signature = (src, code, dst=None))]
#[allow(non_snake_case)]
pub(crate) fn cvt_color<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    code: i32,
    dst: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let bgr = match code {
        6 | 10 => true,
        7 | 11 => false,
        _ => {
            return Err(PyValueError::new_err(format!(
                "cvtColor: gpucv converts to grey only (COLOR_BGR2GRAY, COLOR_RGB2GRAY, \
                 COLOR_BGRA2GRAY, COLOR_RGBA2GRAY), got code {code}"
            )))
        }
    };
    let mut px = host_pixels(src)?;
    if px.channels == 1 {
        return Err(PyValueError::new_err(
            "cvtColor: the input has one channel already",
        ));
    }
    if bgr {
        // gpucv's weights take R first.
        let c = px.channels;
        for p in px.data.to_mut().chunks_exact_mut(c) {
            p.swap(0, 2);
        }
    }
    let gpu = default_gpu()?;
    let eight_bit = px.eight_bit;
    let result = py
        .detach(|| -> gpucv::Result<_> {
            let mut rec = gpu.recorder();
            let grey = if eight_bit {
                let img = GpuImage::<Rgba8>::from_slice(&gpu, px.width, px.height, &packed8(&px))?;
                rec.to_gray8(&img, Luma::Rec601)?
            } else {
                let Planes::Rgba(c) = upload(&gpu, &mut rec, &px)? else {
                    unreachable!("colour input")
                };
                rec.to_gray(&c, Luma::Rec601)?
            };
            rec.submit()?;
            download(
                &gpu,
                &Planes::Gray(grey),
                Layout {
                    channels: 1,
                    eight_bit,
                },
            )
        })
        .map_err(py_err)?;
    to_numpy(py, result, 1)
}

/// cv2.sepFilter2D(src, ddepth, kernelX, kernelY, borderType): kernelX along rows, kernelY
/// along columns (odd lengths up to 31), centre anchor, delta 0.
#[pyfunction]
#[pyo3(name = "sepFilter2D", signature = (src, ddepth, kernelX, kernelY, dst=None, anchor=(-1, -1), delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn sep_filter_2d<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    ddepth: i32,
    kernelX: &Bound<'py, PyAny>,
    kernelY: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    anchor: (i64, i64),
    delta: f64,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    if anchor != (-1, -1) || delta != 0.0 {
        return Err(PyValueError::new_err(
            "sepFilter2D: gpucv takes the centre anchor and delta 0",
        ));
    }
    let out = derivative_depth(ddepth, "sepFilter2D")?;
    // Kernels as cv2 takes them: 1D, a row or a column, float32 or float64.
    let taps = |k: &Bound<'py, PyAny>| -> PyResult<Vec<f32>> {
        let (shape, v): (Vec<usize>, Vec<f32>) =
            if let Ok(a) = k.extract::<PyReadonlyArrayDyn<'_, f32>>() {
                (a.shape().to_vec(), a.as_array().iter().copied().collect())
            } else if let Ok(a) = k.extract::<PyReadonlyArrayDyn<'_, f64>>() {
                (
                    a.shape().to_vec(),
                    a.as_array().iter().map(|&x| x as f32).collect(),
                )
            } else {
                return Err(PyTypeError::new_err(
                    "sepFilter2D: kernels are float32 or float64 arrays",
                ));
            };
        if shape.iter().filter(|&&n| n > 1).count() > 1 {
            return Err(PyValueError::new_err(format!(
                "sepFilter2D: each kernel is 1D (or a row or a column), got shape {shape:?}"
            )));
        }
        Ok(v)
    };
    let (kx, ky) = (taps(kernelX)?, taps(kernelY)?);
    let b = border(borderType)?;
    apply(py, src, out, move |rec, img| {
        Ok(per_plane!(img, |g| rec.sep_filter2d(&g, &kx, &ky, b)?))
    })
}
