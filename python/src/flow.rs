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
/// per-pixel confidence (H x W float32); `levels` None takes the depth from the frame size.
/// There is no cv2 function of this name; cv2's dense flows are Farneback and DIS.
#[pyfunction]
#[pyo3(name = "denseOpticalFlow", signature = (prev, next, levels=None, winSize=15, iters=10))]
#[allow(non_snake_case)]
pub(crate) fn dense_optical_flow<'py>(
    py: Python<'py>,
    prev: &Bound<'py, PyAny>,
    next: &Bound<'py, PyAny>,
    levels: Option<u32>,
    winSize: u32,
    iters: u32,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let a = grey_input(host_pixels(prev)?, "denseOpticalFlow")?;
    let b = grey_input(host_pixels(next)?, "denseOpticalFlow")?;
    let params = gpucv::flow::DenseParams {
        max_level: levels
            .unwrap_or_else(|| gpucv::flow::DenseParams::levels_for(a.width, a.height, winSize)),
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
    let uv: Vec<[f32; 2]> = field.iter().map(|p| [p[0], p[1]]).collect();
    let conf: Vec<f32> = field.iter().map(|p| p[2]).collect();
    Ok((pairs_array(py, w, h, &uv)?, gray_array(py, w, h, conf)?))
}

/// gpucv's Middlebury colour coding of a flow field (H x W x 2 float32, as denseOpticalFlow
/// or cv2's dense flows give it): hue by direction, saturation by length relative to
/// `maxRadius` (None: the 99th percentile of the lengths), longer vectors dimmed, non-finite
/// ones black; an H x W x 3 uint8 BGR image, computed on the GPU.
#[pyfunction]
#[pyo3(name = "flowToColor", signature = (flow, maxRadius=None))]
#[allow(non_snake_case)]
pub(crate) fn flow_to_color<'py>(
    py: Python<'py>,
    flow: &Bound<'py, PyAny>,
    maxRadius: Option<f32>,
) -> PyResult<Bound<'py, PyAny>> {
    let (w, h, field) = two_channel(flow, "flowToColor")?;
    let radius = maxRadius.unwrap_or_else(|| gpucv::flow::color_radius(&field));
    let gpu = default_gpu()?;
    let px = py
        .detach(|| -> gpucv::Result<_> {
            let rgba: Vec<[f32; 4]> = field.iter().map(|f| [f[0], f[1], 0.0, 0.0]).collect();
            let img = GpuImage::<Rgba>::from_slice(&gpu, w, h, &rgba)?;
            let mut rec = gpu.recorder();
            let c = rec.flow_color(&img, radius)?;
            rec.submit()?;
            c.download(&gpu)
        })
        .map_err(py_err)?;
    let px8: Vec<[u8; 4]> = px
        .iter()
        .map(|p| p.map(|v| v.round_ties_even().clamp(0.0, 255.0) as u8))
        .collect();
    bgr8_array(py, w, h, &px8)
}

/// Dense inverse search with OpenCV's presets and parameters (`gpucv::flow::DisParams`):
/// `DISOpticalFlow_create(preset)` and `calc(I0, I1, flow)` as cv2's, the flow an H x W x 2
/// float32 array. One parameter is gpucv's own: the damping of the patch steps
/// (`setDamping`; 1 for medium, 0.5 otherwise), which keeps flat regions from drifting; `setDamping(0)`
/// gives cv2's flow. An initial `flow` is not taken (OpenCV's temporal candidate): pass None.
#[pyclass(name = "DISOpticalFlow")]
pub(crate) struct PyDis {
    params: gpucv::flow::DisParams,
}

#[pymethods]
impl PyDis {
    /// The flow from `I0` to `I1` (grey, one size; 8-bit or 0..255 float).
    #[pyo3(signature = (I0, I1, flow=None))]
    #[allow(non_snake_case)]
    fn calc<'py>(
        &self,
        py: Python<'py>,
        I0: &Bound<'py, PyAny>,
        I1: &Bound<'py, PyAny>,
        flow: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if flow.is_some_and(|f| !f.is_none()) {
            return Err(PyValueError::new_err(
                "DISOpticalFlow.calc: gpucv takes no initial flow; pass None",
            ));
        }
        let a = grey_input(host_pixels(I0)?, "DISOpticalFlow.calc")?;
        let b = grey_input(host_pixels(I1)?, "DISOpticalFlow.calc")?;
        let params = self.params;
        let gpu = default_gpu()?;
        let (w, h, field) = py
            .detach(|| -> gpucv::Result<_> {
                let ga = GpuImage::<Gray>::from_slice(&gpu, a.width, a.height, &a.data)?;
                let gb = GpuImage::<Gray>::from_slice(&gpu, b.width, b.height, &b.data)?;
                let mut rec = gpu.recorder();
                let f = rec.dis_flow(&ga, &gb, &params)?;
                rec.submit()?;
                Ok((f.width(), f.height(), f.download(&gpu)?))
            })
            .map_err(py_err)?;
        let uv: Vec<[f32; 2]> = field.iter().map(|p| [p[0], p[1]]).collect();
        pairs_array(py, w, h, &uv)
    }

    /// As cv2's: the finest level computed (the flow is found at 1 / 2^scale).
    #[allow(non_snake_case)]
    fn getFinestScale(&self) -> u32 {
        self.params.finest_scale
    }
    /// As cv2's: sets the finest level computed (the flow is found at 1 / 2^scale).
    #[allow(non_snake_case)]
    fn setFinestScale(&mut self, v: u32) {
        self.params.finest_scale = v;
    }
    /// As cv2's: the patch side, pixels.
    #[allow(non_snake_case)]
    fn getPatchSize(&self) -> u32 {
        self.params.patch_size
    }
    /// As cv2's: sets the patch side, pixels.
    #[allow(non_snake_case)]
    fn setPatchSize(&mut self, v: u32) {
        self.params.patch_size = v;
    }
    /// As cv2's: the distance between patches, pixels.
    #[allow(non_snake_case)]
    fn getPatchStride(&self) -> u32 {
        self.params.patch_stride
    }
    /// As cv2's: sets the distance between patches, pixels.
    #[allow(non_snake_case)]
    fn setPatchStride(&mut self, v: u32) {
        self.params.patch_stride = v;
    }
    /// As cv2's: the Gauss-Newton iterations per patch and level.
    #[allow(non_snake_case)]
    fn getGradientDescentIterations(&self) -> u32 {
        self.params.grad_descent_iters
    }
    /// As cv2's: sets the Gauss-Newton iterations per patch and level.
    #[allow(non_snake_case)]
    fn setGradientDescentIterations(&mut self, v: u32) {
        self.params.grad_descent_iters = v;
    }
    /// As cv2's: the refinement's fixed-point iterations per level (0: none).
    #[allow(non_snake_case)]
    fn getVariationalRefinementIterations(&self) -> u32 {
        self.params.refinement_iters
    }
    /// As cv2's: sets the refinement's fixed-point iterations per level (0: none).
    #[allow(non_snake_case)]
    fn setVariationalRefinementIterations(&mut self, v: u32) {
        self.params.refinement_iters = v;
    }
    /// As cv2's: the refinement's smoothness weight.
    #[allow(non_snake_case)]
    fn getVariationalRefinementAlpha(&self) -> f32 {
        self.params.alpha
    }
    /// As cv2's: sets the refinement's smoothness weight.
    #[allow(non_snake_case)]
    fn setVariationalRefinementAlpha(&mut self, v: f32) {
        self.params.alpha = v;
    }
    /// As cv2's: the refinement's gradient constancy weight.
    #[allow(non_snake_case)]
    fn getVariationalRefinementGamma(&self) -> f32 {
        self.params.gamma
    }
    /// As cv2's: sets the refinement's gradient constancy weight.
    #[allow(non_snake_case)]
    fn setVariationalRefinementGamma(&mut self, v: f32) {
        self.params.gamma = v;
    }
    /// As cv2's: the refinement's robust penalty's epsilon.
    #[allow(non_snake_case)]
    fn getVariationalRefinementEpsilon(&self) -> f32 {
        self.params.epsilon
    }
    /// As cv2's: sets the refinement's robust penalty's epsilon.
    #[allow(non_snake_case)]
    fn setVariationalRefinementEpsilon(&mut self, v: f32) {
        self.params.epsilon = v;
    }
    /// As cv2's: the refinement's brightness constancy weight.
    #[allow(non_snake_case)]
    fn getVariationalRefinementDelta(&self) -> f32 {
        self.params.delta
    }
    /// As cv2's: sets the refinement's brightness constancy weight.
    #[allow(non_snake_case)]
    fn setVariationalRefinementDelta(&mut self, v: f32) {
        self.params.delta = v;
    }
    /// gpucv's own: the damping of the patch search's steps, grey levels per pixel (1 for
    /// medium, 0.5 for fast and ultrafast; 0 gives OpenCV's flow). See `gpucv::flow::DisParams::damping`.
    #[allow(non_snake_case)]
    fn getDamping(&self) -> f32 {
        self.params.damping
    }
    /// gpucv's own: sets the damping of the patch search's steps (0 gives OpenCV's flow).
    #[allow(non_snake_case)]
    fn setDamping(&mut self, v: f32) {
        self.params.damping = v;
    }
}

/// cv2.DISOpticalFlow_create(preset=DISOPTICAL_FLOW_PRESET_FAST): 0 ultrafast, 1 fast, 2
/// medium.
#[pyfunction]
#[pyo3(name = "DISOpticalFlow_create", signature = (preset=1))]
pub(crate) fn dis_optical_flow_create(preset: i64) -> PyResult<PyDis> {
    use gpucv::flow::DisPreset;
    let preset = match preset {
        0 => DisPreset::UltraFast,
        1 => DisPreset::Fast,
        2 => DisPreset::Medium,
        _ => {
            return Err(PyValueError::new_err(format!(
                "DISOpticalFlow_create: unknown preset {preset}: use 0 (ultrafast), 1 (fast) or 2 (medium)"
            )))
        }
    };
    Ok(PyDis {
        params: preset.params(),
    })
}
