//! Optical flow: calcOpticalFlowPyrLK (sparse) and gpucv's dense pyramidal Lucas-Kanade.

use crate::prelude::*;

/// cv2.calcOpticalFlowPyrLK(prevImg, nextImg, prevPts, nextPts, winSize=(21, 21),
/// maxLevel=3): (nextPts N x 1 x 2 float32, status N x 1 uint8, err N x 1 float32), err
/// being OpenCV's default (the windows' mean absolute difference). Grey images.
#[pyfunction]
#[pyo3(name = "calcOpticalFlowPyrLK", signature = (prevImg, nextImg, prevPts, nextPts=None, status=None, err=None, winSize=(21, 21), maxLevel=3))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn calc_optical_flow_pyr_lk<'py>(
    py: Python<'py>,
    prevImg: &Bound<'py, PyAny>,
    nextImg: &Bound<'py, PyAny>,
    prevPts: &Bound<'py, PyAny>,
    nextPts: Option<&Bound<'py, PyAny>>,
    status: Option<&Bound<'py, PyAny>>,
    err: Option<&Bound<'py, PyAny>>,
    winSize: (u32, u32),
    maxLevel: u32,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = (nextPts, status, err);
    if winSize.0 != winSize.1 {
        return Err(PyValueError::new_err(format!(
            "calcOpticalFlowPyrLK: gpucv takes square windows, got {winSize:?}"
        )));
    }
    let a = grey_input(host_pixels(prevImg)?, "calcOpticalFlowPyrLK")?;
    let b = grey_input(host_pixels(nextImg)?, "calcOpticalFlowPyrLK")?;
    let pts = points_of(prevPts)?;
    let params = gpucv::flow::LkParams {
        win_size: winSize.0,
        max_level: maxLevel,
        ..Default::default()
    };
    let gpu = default_gpu()?;
    let out = py
        .detach(|| -> gpucv::Result<Vec<gpucv::flow::Tracked>> {
            let ga = GpuImage::<Gray>::from_slice(&gpu, a.width, a.height, &a.data)?;
            let gb = GpuImage::<Gray>::from_slice(&gpu, b.width, b.height, &b.data)?;
            gpu.track_points(&ga, &gb, &pts, &params)
        })
        .map_err(py_err)?;
    let next: Vec<[f32; 2]> = out.iter().map(|t| [t.x, t.y]).collect();
    let st: Vec<u8> = out.iter().map(|t| u8::from(t.found)).collect();
    let er: Vec<f32> = out.iter().map(|t| t.error).collect();
    let n = out.len();
    Ok((
        corners_array(py, &next)?,
        PyArray1::from_vec(py, st).reshape(vec![n, 1])?.into_any(),
        PyArray1::from_vec(py, er).reshape(vec![n, 1])?.into_any(),
    ))
}

/// gpucv's dense pyramidal Lucas-Kanade: the flow from `prev` to `next` (grey, one size) as
/// an H x W x 2 float32 array (u, v), with `next(x + u, y + v) ~ prev(x, y)`, and the
/// per-pixel confidence (H x W float32). There is no cv2 function of this name; cv2's dense
/// flows are Farneback and DIS.
#[pyfunction]
#[pyo3(name = "denseOpticalFlow", signature = (prev, next, levels=3, winSize=15, iters=10))]
#[allow(non_snake_case)]
pub(crate) fn dense_optical_flow<'py>(
    py: Python<'py>,
    prev: &Bound<'py, PyAny>,
    next: &Bound<'py, PyAny>,
    levels: u32,
    winSize: u32,
    iters: u32,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let a = grey_input(host_pixels(prev)?, "denseOpticalFlow")?;
    let b = grey_input(host_pixels(next)?, "denseOpticalFlow")?;
    let params = gpucv::flow::DenseParams {
        max_level: levels,
        win_size: winSize,
        iters,
        ..Default::default()
    };
    let gpu = default_gpu()?;
    let (w, h, field) = py
        .detach(|| -> gpucv::Result<_> {
            let ga = GpuImage::<Gray>::from_slice(&gpu, a.width, a.height, &a.data)?;
            let gb = GpuImage::<Gray>::from_slice(&gpu, b.width, b.height, &b.data)?;
            let mut rec = gpu.recorder();
            let f = rec.dense_flow(&ga, &gb, &params)?;
            rec.submit()?;
            Ok((f.width(), f.height(), f.download(&gpu)?))
        })
        .map_err(py_err)?;
    let (w, h) = (w as usize, h as usize);
    let uv: Vec<f32> = field.iter().flat_map(|p| [p[0], p[1]]).collect();
    let conf: Vec<f32> = field.iter().map(|p| p[2]).collect();
    Ok((
        PyArray1::from_vec(py, uv)
            .reshape(vec![h, w, 2])?
            .into_any(),
        PyArray1::from_vec(py, conf).reshape(vec![h, w])?.into_any(),
    ))
}
