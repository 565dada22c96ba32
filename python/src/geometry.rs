//! Geometric transforms and homographies: resize, warpAffine, warpPerspective, findHomography.

use crate::prelude::*;

/// cv2.resize(src, dsize, fx=0, fy=0, interpolation=INTER_LINEAR): INTER_NEAREST (0),
/// INTER_LINEAR (1), INTER_CUBIC (2), INTER_AREA (3).
#[pyfunction]
#[pyo3(signature = (src, dsize, dst=None, fx=0.0, fy=0.0, interpolation=1))]
pub(crate) fn resize<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    dsize: Option<(u32, u32)>,
    dst: Option<&Bound<'py, PyAny>>,
    fx: f64,
    fy: f64,
    interpolation: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    use gpucv::geometry::Interp;
    let interp = match interpolation {
        0 => Interp::Nearest,
        1 => Interp::Bilinear,
        2 => Interp::Bicubic,
        3 => Interp::Area,
        _ => {
            return Err(PyValueError::new_err(format!(
                "resize: interpolation {interpolation} is not INTER_NEAREST, INTER_LINEAR, \
                 INTER_CUBIC or INTER_AREA"
            )))
        }
    };
    let shape: Vec<usize> = src.getattr("shape")?.extract()?;
    let (w, h) = match (dsize, shape.as_slice()) {
        (Some((w, h)), _) if w > 0 && h > 0 => (w, h),
        (_, [h, w, ..]) if fx > 0.0 && fy > 0.0 => (
            (*w as f64 * fx).round() as u32,
            (*h as f64 * fy).round() as u32,
        ),
        _ => {
            return Err(PyValueError::new_err(
                "resize: give dsize (w, h), or dsize None with fx and fy above 0",
            ))
        }
    };
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| rec.resize(&g, w, h, interp)?))
    })
}

/// cv2.warpAffine(src, M, dsize, flags=INTER_LINEAR, borderMode=BORDER_CONSTANT,
/// borderValue=0): M (2x3) maps source to output, or output to source with
/// WARP_INVERSE_MAP (16) in flags. borderValue is one number for every channel.
#[pyfunction]
#[pyo3(name = "warpAffine", signature = (src, M, dsize, dst=None, flags=1, borderMode=0, borderValue=0.0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn warp_affine<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    M: [[f64; 3]; 2],
    dsize: (u32, u32),
    dst: Option<&Bound<'py, PyAny>>,
    flags: i32,
    borderMode: i32,
    borderValue: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let interp = interp_of(flags, "warpAffine")?;
    let b = border_with_value(borderMode, borderValue)?;
    let inverse = flags & 16 != 0;
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| rec
            .warp_affine(&g, &M, dsize, interp, b, inverse)?))
    })
}

/// cv2.warpPerspective(src, M, dsize, flags=INTER_LINEAR, borderMode=BORDER_CONSTANT,
/// borderValue=0): M (3x3) maps source to output, or output to source with
/// WARP_INVERSE_MAP (16).
#[pyfunction]
#[pyo3(name = "warpPerspective", signature = (src, M, dsize, dst=None, flags=1, borderMode=0, borderValue=0.0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn warp_perspective<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    M: [[f64; 3]; 3],
    dsize: (u32, u32),
    dst: Option<&Bound<'py, PyAny>>,
    flags: i32,
    borderMode: i32,
    borderValue: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let interp = interp_of(flags, "warpPerspective")?;
    let b = border_with_value(borderMode, borderValue)?;
    let inverse = flags & 16 != 0;
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| rec
            .warp_perspective(&g, &M, dsize, interp, b, inverse)?))
    })
}

/// Point pairs as cv2 takes them: N x 2 or N x 1 x 2, float32 or float64.
pub(crate) fn point_pairs(arr: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 2]>> {
    let (shape, v): (Vec<usize>, Vec<f64>) =
        if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, f64>>() {
            (a.shape().to_vec(), a.as_array().iter().copied().collect())
        } else if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, f32>>() {
            (
                a.shape().to_vec(),
                a.as_array().iter().map(|&x| f64::from(x)).collect(),
            )
        } else {
            return Err(PyTypeError::new_err(format!(
                "{what}: points are a float32 or float64 array of N x 2 (or N x 1 x 2)"
            )));
        };
    if !matches!(shape.as_slice(), [_, 2] | [_, 1, 2]) {
        return Err(PyValueError::new_err(format!(
            "{what}: points are N x 2 (or N x 1 x 2), got shape {shape:?}"
        )));
    }
    Ok(v.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
}

/// cv2.findHomography(srcPoints, dstPoints, method=0, ransacReprojThreshold=3): the 3x3
/// float64 homography (normalised DLT; method RANSAC (8) samples with a fixed seed) and the
/// N x 1 uint8 inlier mask.
#[pyfunction]
#[pyo3(name = "findHomography", signature = (srcPoints, dstPoints, method=0, ransacReprojThreshold=3.0, mask=None, maxIters=2000, confidence=0.995))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn find_homography<'py>(
    py: Python<'py>,
    srcPoints: &Bound<'py, PyAny>,
    dstPoints: &Bound<'py, PyAny>,
    method: i32,
    ransacReprojThreshold: f64,
    mask: Option<&Bound<'py, PyAny>>,
    maxIters: u32,
    confidence: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = mask;
    let (src, dst) = (
        point_pairs(srcPoints, "findHomography")?,
        point_pairs(dstPoints, "findHomography")?,
    );
    let (h, inliers) = match method {
        0 => (
            gpucv::geometry::find_homography(&src, &dst).map_err(py_err)?,
            vec![true; src.len()],
        ),
        8 => gpucv::geometry::find_homography_ransac(
            &src,
            &dst,
            &gpucv::geometry::Ransac {
                threshold: ransacReprojThreshold,
                max_iters: maxIters,
                confidence,
                ..Default::default()
            },
        )
        .map_err(py_err)?,
        _ => {
            return Err(PyValueError::new_err(format!(
                "findHomography: method {method} is not 0 (all points) or RANSAC (8)"
            )))
        }
    };
    let flat: Vec<f64> = h.iter().flatten().copied().collect();
    let m: Vec<u8> = inliers.iter().map(|&b| u8::from(b)).collect();
    let n = m.len();
    Ok((
        PyArray1::from_vec(py, flat).reshape(vec![3, 3])?.into_any(),
        PyArray1::from_vec(py, m).reshape(vec![n, 1])?.into_any(),
    ))
}
