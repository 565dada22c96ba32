//! Template matching and corners: matchTemplate, goodFeaturesToTrack, cornerMinEigenVal,
//! cornerHarris.

use crate::prelude::*;

/// cv2.matchTemplate(image, templ, method): TM_SQDIFF (0), TM_CCORR_NORMED (3) or
/// TM_CCOEFF_NORMED (5), on grey images; a float32 (H-h+1) x (W-w+1) map.
#[pyfunction]
#[pyo3(name = "matchTemplate", signature = (image, templ, method, result=None, mask=None))]
pub(crate) fn match_template<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    templ: &Bound<'py, PyAny>,
    method: i32,
    result: Option<&Bound<'py, PyAny>>,
    mask: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    use gpucv::matching::{MatchMethod, Template};
    let _ = result;
    if mask.is_some() {
        return Err(PyValueError::new_err("matchTemplate: gpucv takes no mask"));
    }
    let m = match method {
        0 => MatchMethod::SqDiff,
        3 => MatchMethod::CcorrNormed,
        5 => MatchMethod::CcoeffNormed,
        _ => {
            return Err(PyValueError::new_err(format!(
                "matchTemplate: method {method} is not TM_SQDIFF (0), TM_CCORR_NORMED (3) or \
                 TM_CCOEFF_NORMED (5)"
            )))
        }
    };
    let t = grey_input(host_pixels(templ)?, "matchTemplate (the template)")?;
    let px = grey_input(host_pixels(image)?, "matchTemplate")?;
    let gpu = default_gpu()?;
    apply_pixels(py, px, Some(false), move |rec, img| {
        let templ = Template::from_slice(&gpu, t.width, t.height, &t.data)?;
        match img {
            Planes::Gray(g) => Ok(Planes::Gray(rec.match_template(&g, &templ, m)?)),
            Planes::Rgba(_) => unreachable!("checked grey"),
        }
    })
}

/// cv2.goodFeaturesToTrack(image, maxCorners, qualityLevel, minDistance, blockSize=3,
/// useHarrisDetector=False, k=0.04): the corners as an N x 1 x 2 float32 array, strongest
/// first (maxCorners 0: all).
#[pyfunction]
#[pyo3(name = "goodFeaturesToTrack", signature = (image, maxCorners, qualityLevel, minDistance, corners=None, mask=None, blockSize=3, useHarrisDetector=false, k=0.04))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn good_features_to_track<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    maxCorners: i64,
    qualityLevel: f64,
    minDistance: f64,
    corners: Option<&Bound<'py, PyAny>>,
    mask: Option<&Bound<'py, PyAny>>,
    blockSize: u32,
    useHarrisDetector: bool,
    k: f64,
) -> PyResult<Bound<'py, PyAny>> {
    use gpucv::features::{GoodFeatures, Response};
    let _ = corners;
    if mask.is_some() {
        return Err(PyValueError::new_err(
            "goodFeaturesToTrack: gpucv takes no mask",
        ));
    }
    let px = grey_input(host_pixels(image)?, "goodFeaturesToTrack")?;
    let params = GoodFeatures {
        max_corners: usize::try_from(maxCorners.max(0)).unwrap_or(0),
        quality_level: qualityLevel as f32,
        min_distance: minDistance as f32,
        block_size: blockSize,
        response: if useHarrisDetector {
            Response::Harris { k: k as f32 }
        } else {
            Response::MinEigen
        },
    };
    let gpu = default_gpu()?;
    let found = py
        .detach(|| -> gpucv::Result<Vec<[f32; 2]>> {
            let img = GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data)?;
            let c = gpu.good_features_to_track(&img, &params)?;
            Ok(c.into_iter().map(|c| [c.x, c.y]).collect())
        })
        .map_err(py_err)?;
    corners_array(py, &found)
}

/// cv2.cornerMinEigenVal(src, blockSize, ksize=3) and, with `harris_k`, cv2.cornerHarris: a
/// grey image's float32 response (Sobel aperture 3, reflect-101 borders).
pub(crate) fn corner_response<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    block: u32,
    ksize: u32,
    harris_k: Option<f32>,
) -> PyResult<Bound<'py, PyAny>> {
    use gpucv::features::Response;
    if ksize != 3 {
        return Err(PyValueError::new_err(
            "corner responses: gpucv takes ksize 3",
        ));
    }
    let px = grey_input(host_pixels(src)?, "a corner response")?;
    let response = match harris_k {
        Some(k) => Response::Harris { k },
        None => Response::MinEigen,
    };
    apply_pixels(py, px, Some(false), move |rec, img| match img {
        Planes::Gray(g) => Ok(Planes::Gray(rec.corner_response(&g, block, response)?)),
        Planes::Rgba(_) => unreachable!("checked grey"),
    })
}

/// cv2.cornerMinEigenVal(src, blockSize, ksize=3): the structure tensor's smaller eigenvalue.
#[pyfunction]
#[pyo3(name = "cornerMinEigenVal", signature = (src, blockSize, dst=None, ksize=3))]
#[allow(non_snake_case)]
pub(crate) fn corner_min_eigen_val<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    blockSize: u32,
    dst: Option<&Bound<'py, PyAny>>,
    ksize: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    corner_response(py, src, blockSize, ksize, None)
}

/// cv2.cornerHarris(src, blockSize, ksize, k): det - k trace^2 of the structure tensor.
#[pyfunction]
#[pyo3(name = "cornerHarris", signature = (src, blockSize, ksize, k, dst=None))]
#[allow(non_snake_case)]
pub(crate) fn corner_harris<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    blockSize: u32,
    ksize: u32,
    k: f64,
    dst: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    corner_response(py, src, blockSize, ksize, Some(k as f32))
}
