//! Geometric transforms, homographies and epipolar geometry: resize, warpAffine,
//! warpPerspective, findHomography, findFundamentalMat, computeCorrespondEpilines,
//! findEssentialMat, recoverPose.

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
    let interp = resize_interp(interpolation)?;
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
    apply(py, src, None, resize_op((w, h), interp))
}

/// cv2.resize to `(w, h)`, as a module function and a recording run it.
pub(crate) fn resize_op((w, h): (u32, u32), interp: gpucv::geometry::Interp) -> Op {
    Box::new(move |rec, img| Ok(per_plane!(img, |g| rec.resize(&g, w, h, interp)?)))
}

/// cv2.warpAffine's operation from its arguments, as a module function and a recording run it.
pub(crate) fn warp_affine_op(
    m: [[f64; 3]; 2],
    dsize: (u32, u32),
    flags: i32,
    border_mode: i32,
    border_value: f64,
) -> PyResult<Op> {
    let interp = interp_of(flags, "warpAffine")?;
    let b = border_with_value(border_mode, border_value)?;
    let inverse = flags & 16 != 0;
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec
            .warp_affine(&g, &m, dsize, interp, b, inverse)?))
    }))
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
    let op = warp_affine_op(M, dsize, flags, borderMode, borderValue)?;
    apply(py, src, None, op)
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
/// float64 homography (normalised DLT; method RANSAC (8) samples with a fixed seed;
/// USAC_DEFAULT (32) is LO-RANSAC, as OpenCV's; USAC_MAGSAC (38) MAGSAC++) and
/// the N x 1 uint8 inlier mask. RANSAC solves and scores its samples on the GPU where the
/// default context is a GPU, and on the host where it is a CPU adapter such as lavapipe (the
/// faster there); both give the same inliers.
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
        8 | 32 | 38 => {
            let params = gpucv::geometry::Ransac {
                threshold: ransacReprojThreshold,
                max_iters: maxIters,
                confidence,
                local_optimization: method == 32,
                magsac: method == 38,
                ..Default::default()
            };
            let gpu = default_gpu()?;
            py.detach(|| {
                if gpu.is_cpu() {
                    gpucv::geometry::find_homography_ransac(&src, &dst, &params)
                } else {
                    gpu.find_homography_ransac(&src, &dst, &params)
                }
            })
            .map_err(py_err)?
        }
        _ => {
            return Err(PyValueError::new_err(format!(
                "findHomography: method {method} is not 0 (all points), RANSAC (8), USAC_DEFAULT (32) or USAC_MAGSAC (38)"
            )))
        }
    };
    let m: Vec<u8> = inliers.iter().map(|&b| u8::from(b)).collect();
    let n = m.len();
    Ok((
        matrix_array(py, &h)?,
        PyArray1::from_vec(py, m).reshape(vec![n, 1])?.into_any(),
    ))
}

/// cv2.findFundamentalMat(points1, points2, method=FM_RANSAC, ransacReprojThreshold=3,
/// confidence=0.99, maxIters=1000): F (3x3 float64) and the N x 1 uint8 inlier mask, with
/// cv2's choice of algorithm: seven pairs give the 7-point solutions stacked (3k x 3, k of 1
/// to 3, every pair an inlier); FM_8POINT the 8-point fit of all pairs; FM_RANSAC with 15
/// pairs or more RANSAC (on the GPU where the default context is a GPU, on the host where it
/// is a CPU adapter such as lavapipe; both give the same inliers); anything else (FM_LMEDS,
/// FM_7POINT with more than seven pairs, RANSAC with fewer than 15) LMedS. USAC_DEFAULT (32)
/// is FM_RANSAC as LO-RANSAC, USAC_MAGSAC (38) as MAGSAC++. RANSAC's and LMedS's models are refitted on their inliers by
/// the 8-point algorithm.
#[pyfunction]
#[pyo3(name = "findFundamentalMat", signature = (points1, points2, method=8, ransacReprojThreshold=3.0, confidence=0.99, maxIters=1000, mask=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn find_fundamental_mat<'py>(
    py: Python<'py>,
    points1: &Bound<'py, PyAny>,
    points2: &Bound<'py, PyAny>,
    method: i32,
    ransacReprojThreshold: f64,
    confidence: f64,
    maxIters: u32,
    mask: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    use gpucv::geometry as geo;
    let _ = mask;
    let (p1, p2) = (
        point_pairs(points1, "findFundamentalMat")?,
        point_pairs(points2, "findFundamentalMat")?,
    );
    if ![1, 2, 4, 8, 32, 38].contains(&method) {
        return Err(PyValueError::new_err(format!(
            "findFundamentalMat: method {method} is not FM_7POINT (1), FM_8POINT (2), FM_LMEDS (4), FM_RANSAC (8), USAC_DEFAULT (32) or USAC_MAGSAC (38)"
        )));
    }
    let params = geo::Ransac {
        threshold: if ransacReprojThreshold > 0.0 {
            ransacReprojThreshold
        } else {
            3.0
        },
        max_iters: maxIters,
        confidence,
        local_optimization: method == 32,
        magsac: method == 38,
        ..geo::Ransac::fundamental()
    };
    let (models, inliers) = if p1.len() == 7 && p2.len() == 7 {
        (
            geo::fundamental_7point(&p1, &p2).map_err(py_err)?,
            vec![true; 7],
        )
    } else if method == 2 {
        let f = geo::fundamental_8point(&p1, &p2).map_err(py_err)?;
        (vec![f], vec![true; p1.len()])
    } else {
        let gpu = default_gpu()?;
        let (f, m) = py
            .detach(|| {
                if [8, 32, 38].contains(&method) && p1.len() >= 15 {
                    if gpu.is_cpu() {
                        geo::find_fundamental_ransac(&p1, &p2, &params)
                    } else {
                        gpu.find_fundamental_ransac(&p1, &p2, &params)
                    }
                } else {
                    geo::find_fundamental_lmeds(&p1, &p2, &params)
                }
            })
            .map_err(py_err)?;
        (vec![f], m)
    };
    let rows: Vec<[f64; 3]> = models.iter().flatten().copied().collect();
    let m: Vec<u8> = inliers.iter().map(|&b| u8::from(b)).collect();
    let n = m.len();
    Ok((
        matrix_array(py, &rows)?,
        PyArray1::from_vec(py, m).reshape(vec![n, 1])?.into_any(),
    ))
}

/// cv2.findEssentialMat(points1, points2, cameraMatrix, method=RANSAC, prob=0.999,
/// threshold=1.0, maxIters=1000): E (3x3 float64) and the N x 1 uint8 inlier mask, by RANSAC
/// over the 5-point models of 5-pair samples with cv2's Sampson error (solved on the host,
/// scored on the GPU where the device is one, on the host where it is a CPU adapter), the
/// best refined on its inliers; USAC_DEFAULT (32) is LO-RANSAC, USAC_MAGSAC (38) MAGSAC++. Points are undistorted pixels
/// of one camera.
#[pyfunction]
#[pyo3(name = "findEssentialMat", signature = (points1, points2, cameraMatrix, method=8, prob=0.999, threshold=1.0, maxIters=1000, mask=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn find_essential_mat<'py>(
    py: Python<'py>,
    points1: &Bound<'py, PyAny>,
    points2: &Bound<'py, PyAny>,
    cameraMatrix: &Bound<'py, PyAny>,
    method: i32,
    prob: f64,
    threshold: f64,
    maxIters: u32,
    mask: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = mask;
    if ![8, 32, 38].contains(&method) {
        return Err(PyValueError::new_err(format!(
            "findEssentialMat: method {method} is not RANSAC (8), USAC_DEFAULT (32) or USAC_MAGSAC (38)"
        )));
    }
    let (p1, p2) = (
        point_pairs(points1, "findEssentialMat")?,
        point_pairs(points2, "findEssentialMat")?,
    );
    let k = matrix::<3, 3>(cameraMatrix, "findEssentialMat")?;
    let params = gpucv::geometry::Ransac {
        threshold,
        confidence: prob,
        max_iters: maxIters,
        local_optimization: method == 32,
        magsac: method == 38,
        ..gpucv::geometry::Ransac::essential()
    };
    let gpu = default_gpu()?;
    let (e, inliers) = py
        .detach(|| {
            if gpu.is_cpu() {
                gpucv::geometry::find_essential_ransac(&p1, &p2, &k, &params)
            } else {
                gpu.find_essential_ransac(&p1, &p2, &k, &params)
            }
        })
        .map_err(py_err)?;
    let m: Vec<u8> = inliers.iter().map(|&b| u8::from(b)).collect();
    let n = m.len();
    Ok((
        matrix_array(py, &e)?,
        PyArray1::from_vec(py, m).reshape(vec![n, 1])?.into_any(),
    ))
}

/// recoverPose's result: (count, R, t, mask).
type Pose<'py> = (
    usize,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
);

/// cv2.recoverPose(E, points1, points2, cameraMatrix, mask=None): (the number of pairs in
/// front of both cameras, R 3x3, t 3x1 of unit length, the N x 1 uint8 mask of those pairs),
/// x2 = R x1 + t; of E's four decompositions the one with the most masked pairs in front.
#[pyfunction]
#[pyo3(name = "recoverPose", signature = (E, points1, points2, cameraMatrix, R=None, t=None, mask=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn recover_pose<'py>(
    py: Python<'py>,
    E: &Bound<'py, PyAny>,
    points1: &Bound<'py, PyAny>,
    points2: &Bound<'py, PyAny>,
    cameraMatrix: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    t: Option<&Bound<'py, PyAny>>,
    mask: Option<&Bound<'py, PyAny>>,
) -> PyResult<Pose<'py>> {
    let _ = (R, t);
    let e = matrix::<3, 3>(E, "recoverPose")?;
    let (p1, p2) = (
        point_pairs(points1, "recoverPose")?,
        point_pairs(points2, "recoverPose")?,
    );
    let k = matrix::<3, 3>(cameraMatrix, "recoverPose")?;
    let mask: Option<Vec<bool>> = match mask.filter(|m| !m.is_none()) {
        None => None,
        Some(m) => {
            let a: PyReadonlyArrayDyn<'_, u8> = m
                .extract()
                .map_err(|_| PyTypeError::new_err("recoverPose: the mask is a uint8 array"))?;
            Some(a.as_array().iter().map(|&v| v != 0).collect())
        }
    };
    let pose = gpucv::geometry::recover_pose(&e, &p1, &p2, &k, mask.as_deref()).map_err(py_err)?;
    let count = pose.in_front.iter().filter(|&&b| b).count();
    let m: Vec<u8> = pose.in_front.iter().map(|&b| u8::from(b)).collect();
    let n = m.len();
    let t: Vec<[f64; 1]> = pose.t.iter().map(|&v| [v]).collect();
    Ok((
        count,
        matrix_array(py, &pose.r)?,
        matrix_array(py, &t)?,
        PyArray1::from_vec(py, m).reshape(vec![n, 1])?.into_any(),
    ))
}

/// cv2.computeCorrespondEpilines(points, whichImage, F): the epipolar line (a, b, c) of each
/// point in the other image, a^2 + b^2 = 1, as an N x 1 x 3 array (float64 for float64
/// points, float32 otherwise).
#[pyfunction]
#[pyo3(name = "computeCorrespondEpilines", signature = (points, whichImage, F, lines=None))]
#[allow(non_snake_case)]
pub(crate) fn compute_correspond_epilines<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    whichImage: i32,
    F: &Bound<'py, PyAny>,
    lines: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = lines;
    let p = point_pairs(points, "computeCorrespondEpilines")?;
    let f = matrix::<3, 3>(F, "computeCorrespondEpilines")?;
    let which = u8::try_from(whichImage).unwrap_or(0);
    let l = gpucv::geometry::correspond_epilines(&p, which, &f).map_err(py_err)?;
    let n = l.len();
    let flat: Vec<f64> = l.into_iter().flatten().collect();
    if points.extract::<PyReadonlyArrayDyn<'_, f64>>().is_ok() {
        Ok(PyArray1::from_vec(py, flat)
            .reshape(vec![n, 1, 3])?
            .into_any())
    } else {
        let flat: Vec<f32> = flat.iter().map(|&v| v as f32).collect();
        Ok(PyArray1::from_vec(py, flat)
            .reshape(vec![n, 1, 3])?
            .into_any())
    }
}

/// cv2.remap(src, map1, map2, interpolation, borderMode=BORDER_CONSTANT, borderValue=0):
/// output pixel (x, y) reads the source at (map1[y, x], map2[y, x]) (two H x W float32
/// maps), or at map1[y, x] (one H x W x 2 float32 map, map2 None). The output has the
/// maps' size. Fixed-point maps (CV_16SC2 from convertMaps) are not taken.
#[pyfunction]
#[pyo3(signature = (src, map1, map2, interpolation, dst=None, borderMode=0, borderValue=0.0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn remap<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    map1: &Bound<'py, PyAny>,
    map2: Option<&Bound<'py, PyAny>>,
    interpolation: i32,
    dst: Option<&Bound<'py, PyAny>>,
    borderMode: i32,
    borderValue: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let interp = interp_of(interpolation, "remap")?;
    let b = border_with_value(borderMode, borderValue)?;
    let (mw, mh, map) = match map2.filter(|m| !m.is_none()) {
        None => two_channel(map1, "remap (map1)")?,
        Some(m2) => {
            let x = host_pixels(map1)?;
            let y = host_pixels(m2)?;
            if x.eight_bit || y.eight_bit || x.channels != 1 || y.channels != 1 {
                return Err(PyTypeError::new_err(
                    "remap: map1 and map2 are H x W float32 arrays (or map1 H x W x 2 and map2 None)",
                ));
            }
            if (x.width, x.height) != (y.width, y.height) {
                return Err(PyValueError::new_err(format!(
                    "remap: map1 is {}x{} and map2 {}x{}",
                    x.width, x.height, y.width, y.height
                )));
            }
            let pairs = x
                .data
                .iter()
                .zip(y.data.iter())
                .map(|(&a, &b)| [a, b])
                .collect();
            (x.width, x.height, pairs)
        }
    };
    let gpu = default_gpu()?;
    apply(py, src, None, move |rec, img| {
        let m = GpuImage::<gpucv::image::Complex>::from_slice(&gpu, mw, mh, &map)?;
        Ok(per_plane!(img, |g| rec.remap(&g, &m, interp, b)?))
    })
}

/// cv2.undistort(src, cameraMatrix, distCoeffs, newCameraMatrix=None): the image the same
/// camera (or `newCameraMatrix`) would see without lens distortion, bilinear, black outside.
#[pyfunction]
#[pyo3(signature = (src, cameraMatrix, distCoeffs, dst=None, newCameraMatrix=None))]
#[allow(non_snake_case)]
pub(crate) fn undistort<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    cameraMatrix: &Bound<'py, PyAny>,
    distCoeffs: Option<&Bound<'py, PyAny>>,
    dst: Option<&Bound<'py, PyAny>>,
    newCameraMatrix: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let cam = camera_of(cameraMatrix, distCoeffs, "undistort")?;
    let k = match newCameraMatrix.filter(|m| !m.is_none()) {
        Some(m) => matrix::<3, 3>(m, "undistort (newCameraMatrix)")?,
        None => cam.k,
    };
    let shape: Vec<usize> = src.getattr("shape")?.extract()?;
    let [h, w, ..] = shape[..] else {
        return Err(PyValueError::new_err("undistort: expected an image array"));
    };
    let view = gpucv::geometry::View {
        r: IDENTITY,
        k,
        size: (w as u32, h as u32),
    };
    undistort_view(py, src, cam, view, gpucv::geometry::Interp::Bilinear)
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn undistort_view<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    cam: gpucv::geometry::Camera,
    view: gpucv::geometry::View,
    interp: gpucv::geometry::Interp,
) -> PyResult<Bound<'py, PyAny>> {
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| rec.undistort_rectify(
            &g,
            &cam,
            &view,
            interp,
            Border::Constant(0.0)
        )?))
    })
}

/// cv2.initUndistortRectifyMap(cameraMatrix, distCoeffs, R, newCameraMatrix, size, CV_32FC1)
/// followed by cv2.remap(src, map1, map2, interpolation, BORDER_CONSTANT), in one step on
/// the GPU (the map is computed per pixel, never stored): R (3x3) rotates into the new view,
/// newCameraMatrix is its 3x3 (or stereoRectify's 3x4 P) intrinsics, size its (w, h).
#[pyfunction]
#[pyo3(name = "undistortRectify", signature = (src, cameraMatrix, distCoeffs, R, newCameraMatrix, size, interpolation=1))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn undistort_rectify<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    cameraMatrix: &Bound<'py, PyAny>,
    distCoeffs: Option<&Bound<'py, PyAny>>,
    R: Option<&Bound<'py, PyAny>>,
    newCameraMatrix: &Bound<'py, PyAny>,
    size: (u32, u32),
    interpolation: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let what = "undistortRectify";
    let cam = camera_of(cameraMatrix, distCoeffs, what)?;
    let r = match R.filter(|m| !m.is_none()) {
        Some(m) => matrix::<3, 3>(m, "undistortRectify (R)")?,
        None => IDENTITY,
    };
    let (shape, v) = floats(newCameraMatrix, what)?;
    let k = match shape[..] {
        [3, 3] | [3, 4] => {
            let c = shape[1];
            let mut k = [[0.0; 3]; 3];
            for (i, row) in k.iter_mut().enumerate() {
                row.copy_from_slice(&v[i * c..i * c + 3]);
            }
            k
        }
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: newCameraMatrix is 3x3 or 3x4, got shape {shape:?}"
            )))
        }
    };
    let interp = interp_of(interpolation, what)?;
    undistort_view(py, src, cam, gpucv::geometry::View { r, k, size }, interp)
}

/// cv2.stereoRectify(cameraMatrix1, distCoeffs1, cameraMatrix2, distCoeffs2, imageSize, R,
/// T, flags=CALIB_ZERO_DISPARITY, alpha=-1): (R1, R2, P1, P2, Q, None, None) as float64
/// arrays. Only cv2's defaults are taken (flags CALIB_ZERO_DISPARITY, alpha -1, the same
/// new size); the valid-pixel rectangles are not computed (None).
#[pyfunction]
#[pyo3(name = "stereoRectify", signature = (cameraMatrix1, distCoeffs1, cameraMatrix2, distCoeffs2, imageSize, R, T, R1=None, R2=None, P1=None, P2=None, Q=None, flags=1024, alpha=-1.0, newImageSize=(0, 0)))]
#[allow(non_snake_case, clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn stereo_rectify<'py>(
    py: Python<'py>,
    cameraMatrix1: &Bound<'py, PyAny>,
    distCoeffs1: Option<&Bound<'py, PyAny>>,
    cameraMatrix2: &Bound<'py, PyAny>,
    distCoeffs2: Option<&Bound<'py, PyAny>>,
    imageSize: (u32, u32),
    R: &Bound<'py, PyAny>,
    T: &Bound<'py, PyAny>,
    R1: Option<&Bound<'py, PyAny>>,
    R2: Option<&Bound<'py, PyAny>>,
    P1: Option<&Bound<'py, PyAny>>,
    P2: Option<&Bound<'py, PyAny>>,
    Q: Option<&Bound<'py, PyAny>>,
    flags: i32,
    alpha: f64,
    newImageSize: (u32, u32),
) -> PyResult<(
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Option<Bound<'py, PyAny>>,
    Option<Bound<'py, PyAny>>,
)> {
    let _ = (R1, R2, P1, P2, Q);
    let what = "stereoRectify";
    if flags != 1024 || alpha != -1.0 || !(newImageSize == (0, 0) || newImageSize == imageSize) {
        return Err(PyValueError::new_err(format!(
            "{what}: gpucv takes cv2's defaults only (flags CALIB_ZERO_DISPARITY, alpha -1, \
             newImageSize (0, 0))"
        )));
    }
    let (_, t) = floats(T, what)?;
    let t: [f64; 3] = t.try_into().map_err(|t: Vec<f64>| {
        PyValueError::new_err(format!("{what}: T is 3 numbers, got {}", t.len()))
    })?;
    let rig = gpucv::geometry::StereoRig {
        left: camera_of(cameraMatrix1, distCoeffs1, what)?,
        right: camera_of(cameraMatrix2, distCoeffs2, what)?,
        r: matrix::<3, 3>(R, "stereoRectify (R)")?,
        t,
        size: imageSize,
    };
    let rect = gpucv::geometry::stereo_rectify(&rig).map_err(py_err)?;
    Ok((
        matrix_array(py, &rect.r1)?,
        matrix_array(py, &rect.r2)?,
        matrix_array(py, &rect.p1)?,
        matrix_array(py, &rect.p2)?,
        matrix_array(py, &rect.q)?,
        None,
        None,
    ))
}
