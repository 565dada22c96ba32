//! Calibration: findChessboardCorners, cornerSubPix (on the GPU), calibrateCamera and
//! stereoCalibrate (on the host), with cv2's arguments and results.

use crate::geometry::point_pairs;
use crate::prelude::*;
use gpucv::calib::SubPix;
use gpucv::geometry::Camera;
use pyo3::types::PyTuple;

/// Corners as cv2 5 returns them: N x 2 float32.
fn corner_array<'py>(py: Python<'py>, pts: &[[f32; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = pts.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![pts.len(), 2])?
        .into_any())
}

fn grey_image(gpu: &gpucv::Gpu, image: &Bound<'_, PyAny>, what: &str) -> PyResult<GpuImage<Gray>> {
    let px = grey_input(host_pixels(image)?, what)?;
    GpuImage::<Gray>::from_slice(gpu, px.width, px.height, &px.data).map_err(py_err)
}

/// cv2.findChessboardCorners(image, patternSize, corners=None, flags=None): (found, corners
/// N x 2 float32 in cv2's order, or 0 x 2 when not found, as cv2 5). The flags are accepted and ignored (gpucv's
/// detector finds saddle points; it needs no thresholding options).
#[pyfunction]
#[pyo3(name = "findChessboardCorners", signature = (image, patternSize, corners=None, flags=None))]
#[allow(non_snake_case)]
pub(crate) fn find_chessboard_corners<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    patternSize: (u32, u32),
    corners: Option<&Bound<'py, PyAny>>,
    flags: Option<i32>,
) -> PyResult<(bool, Bound<'py, PyAny>)> {
    let _ = (corners, flags);
    let gpu = default_gpu()?;
    let img = grey_image(&gpu, image, "findChessboardCorners")?;
    let found = py
        .detach(|| gpu.find_chessboard_corners(&img, patternSize))
        .map_err(py_err)?;
    Ok(match found {
        Some(c) => (true, corner_array(py, &c)?),
        None => (false, corner_array(py, &[])?),
    })
}

/// cv2.cornerSubPix(image, corners, winSize, zeroZone, criteria): the refined corners (float32,
/// in the shape they came in), also written into `corners` where it is a writable float32
/// array, as cv2 does.
#[pyfunction]
#[pyo3(name = "cornerSubPix")]
#[allow(non_snake_case)]
pub(crate) fn corner_sub_pix<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    corners: &Bound<'py, PyAny>,
    winSize: (i64, i64),
    zeroZone: (i64, i64),
    criteria: (i32, i64, f64),
) -> PyResult<Bound<'py, PyAny>> {
    let pts: Vec<[f32; 2]> = point_pairs(corners, "cornerSubPix")?
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32])
        .collect();
    let side = |v: i64, what: &str| {
        u32::try_from(v).map_err(|_| PyValueError::new_err(format!("cornerSubPix: {what} {v}")))
    };
    let zero_zone = if zeroZone.0 < 0 || zeroZone.1 < 0 {
        None
    } else {
        Some((side(zeroZone.0, "zeroZone")?, side(zeroZone.1, "zeroZone")?))
    };
    let (kind, max_iter, eps) = criteria;
    let params = SubPix {
        win: (side(winSize.0, "winSize")?, side(winSize.1, "winSize")?),
        zero_zone,
        max_iter: (kind & 1 != 0).then_some(max_iter.clamp(1, 100) as u32),
        epsilon: (kind & 2 != 0).then_some(eps),
    };
    let gpu = default_gpu()?;
    let img = grey_image(&gpu, image, "cornerSubPix")?;
    let out = py
        .detach(|| gpu.corner_sub_pix(&img, &pts, &params))
        .map_err(py_err)?;
    let arr = corner_array(py, &out)?;
    let arr = match corners.getattr("shape") {
        Ok(shape) => arr.call_method1("reshape", (shape,))?,
        Err(_) => arr,
    };
    // In place as cv2, where the caller's array can take it.
    if corners
        .getattr("dtype")
        .and_then(|d| d.getattr("name"))
        .is_ok_and(|n| n.extract::<String>().is_ok_and(|n| n == "float32"))
    {
        let _ = corners.call_method1("__setitem__", (py.Ellipsis(), &arr));
    }
    Ok(arr)
}

/// A list of per-view arrays of points (`N x 3` object points or `N x 2` image points, any
/// extra unit dimension).
fn views<const D: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec<[f64; D]>>> {
    let mut out = Vec::new();
    for item in obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a list of point arrays, one a view"
        ))
    })? {
        let (shape, v) = floats(&item?, what)?;
        if shape.last() != Some(&D) || v.is_empty() {
            return Err(PyValueError::new_err(format!(
                "{what}: a view's points are N x {D} (or N x 1 x {D}), got shape {shape:?}"
            )));
        }
        out.push(
            v.chunks_exact(D)
                .map(|p| std::array::from_fn(|i| p[i]))
                .collect(),
        );
    }
    Ok(out)
}

fn k_array<'py>(py: Python<'py>, c: &Camera) -> PyResult<Bound<'py, PyAny>> {
    matrix_array(py, &c.k)
}

fn dist_array<'py>(py: Python<'py>, c: &Camera) -> PyResult<Bound<'py, PyAny>> {
    let d = c.dist;
    Ok(PyArray1::from_vec(py, vec![d.k1, d.k2, d.p1, d.p2, d.k3])
        .reshape(vec![1, 5])?
        .into_any())
}

fn column<'py>(py: Python<'py>, v: [f64; 3]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v.to_vec())
        .reshape(vec![3, 1])?
        .into_any())
}

/// A tuple of 3 x 1 float64 arrays, one per vector (cv2's rvecs / tvecs).
fn columns<'py>(py: Python<'py>, vs: &[[f64; 3]]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        vs.iter()
            .map(|&v| column(py, v))
            .collect::<PyResult<Vec<_>>>()?,
    )
}

/// cv2.calibrateCamera(objectPoints, imagePoints, imageSize, cameraMatrix, distCoeffs,
/// rvecs=None, tvecs=None, flags=0, criteria=None) for planar targets: (rms, K 3x3, dist 1x5,
/// rvecs, tvecs) as float64 (the poses as tuples of 3 x 1 arrays). No flags (the 5-coefficient model,
/// no intrinsic guess).
#[pyfunction]
#[pyo3(name = "calibrateCamera", signature = (objectPoints, imagePoints, imageSize, cameraMatrix, distCoeffs, rvecs=None, tvecs=None, flags=0, criteria=None))]
#[allow(non_snake_case, clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn calibrate_camera<'py>(
    py: Python<'py>,
    objectPoints: &Bound<'py, PyAny>,
    imagePoints: &Bound<'py, PyAny>,
    imageSize: (u32, u32),
    cameraMatrix: Option<&Bound<'py, PyAny>>,
    distCoeffs: Option<&Bound<'py, PyAny>>,
    rvecs: Option<&Bound<'py, PyAny>>,
    tvecs: Option<&Bound<'py, PyAny>>,
    flags: i32,
    criteria: Option<(i32, i64, f64)>,
) -> PyResult<(
    f64,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyTuple>,
    Bound<'py, PyTuple>,
)> {
    let _ = (cameraMatrix, distCoeffs, rvecs, tvecs, criteria);
    if flags != 0 {
        return Err(PyValueError::new_err(format!(
            "calibrateCamera: gpucv takes flags 0 (the 5-coefficient model), got {flags}"
        )));
    }
    let object = views::<3>(objectPoints, "calibrateCamera (objectPoints)")?;
    let image = views::<2>(imagePoints, "calibrateCamera (imagePoints)")?;
    let cal = py
        .detach(|| gpucv::calib::calibrate_camera(&object, &image, imageSize))
        .map_err(py_err)?;
    Ok((
        cal.rms,
        k_array(py, &cal.camera)?,
        dist_array(py, &cal.camera)?,
        columns(py, &cal.rvecs)?,
        columns(py, &cal.tvecs)?,
    ))
}

/// cv2.stereoCalibrate(objectPoints, imagePoints1, imagePoints2, cameraMatrix1, distCoeffs1,
/// cameraMatrix2, distCoeffs2, imageSize, R=None, T=None, E=None, F=None,
/// flags=CALIB_FIX_INTRINSIC, criteria=None): (rms, K1, D1, K2, D2, R, T 3x1, E, F), the
/// intrinsics kept as given (only CALIB_FIX_INTRINSIC).
#[pyfunction]
#[pyo3(name = "stereoCalibrate", signature = (objectPoints, imagePoints1, imagePoints2, cameraMatrix1, distCoeffs1, cameraMatrix2, distCoeffs2, imageSize, R=None, T=None, E=None, F=None, flags=256, criteria=None))]
#[allow(non_snake_case, clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn stereo_calibrate<'py>(
    py: Python<'py>,
    objectPoints: &Bound<'py, PyAny>,
    imagePoints1: &Bound<'py, PyAny>,
    imagePoints2: &Bound<'py, PyAny>,
    cameraMatrix1: &Bound<'py, PyAny>,
    distCoeffs1: Option<&Bound<'py, PyAny>>,
    cameraMatrix2: &Bound<'py, PyAny>,
    distCoeffs2: Option<&Bound<'py, PyAny>>,
    imageSize: (u32, u32),
    R: Option<&Bound<'py, PyAny>>,
    T: Option<&Bound<'py, PyAny>>,
    E: Option<&Bound<'py, PyAny>>,
    F: Option<&Bound<'py, PyAny>>,
    flags: i32,
    criteria: Option<(i32, i64, f64)>,
) -> PyResult<(
    f64,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
)> {
    let _ = (imageSize, R, T, E, F, criteria);
    if flags != 256 {
        return Err(PyValueError::new_err(format!(
            "stereoCalibrate: gpucv takes flags CALIB_FIX_INTRINSIC (256) only, got {flags}"
        )));
    }
    let object = views::<3>(objectPoints, "stereoCalibrate (objectPoints)")?;
    let left = views::<2>(imagePoints1, "stereoCalibrate (imagePoints1)")?;
    let right = views::<2>(imagePoints2, "stereoCalibrate (imagePoints2)")?;
    let c1 = camera_of(cameraMatrix1, distCoeffs1, "stereoCalibrate")?;
    let c2 = camera_of(cameraMatrix2, distCoeffs2, "stereoCalibrate")?;
    let rig = py
        .detach(|| gpucv::calib::stereo_calibrate(&object, &left, &right, &c1, &c2))
        .map_err(py_err)?;
    Ok((
        rig.rms,
        k_array(py, &c1)?,
        dist_array(py, &c1)?,
        k_array(py, &c2)?,
        dist_array(py, &c2)?,
        matrix_array(py, &rig.r)?,
        column(py, rig.t)?,
        matrix_array(py, &rig.e)?,
        matrix_array(py, &rig.f)?,
    ))
}
