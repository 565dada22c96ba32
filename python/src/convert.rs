//! Arrays in and out: numpy to host pixels to GPU planes and back, the GPU context
//! module functions share, and the conversions of OpenCV's codes every family uses.

use crate::prelude::*;

/// A gpucv error as the Python exception a user expects, with the same one-line message.
pub(crate) fn py_err(e: gpucv::Error) -> PyErr {
    use gpucv::Error as E;
    let msg = e.to_string();
    match e {
        E::InvalidParameter { .. }
        | E::InvalidSize { .. }
        | E::SizeMismatch(_)
        | E::DataLength { .. } => PyValueError::new_err(msg),
        E::TooLarge { .. } | E::OutOfMemory(_) => PyMemoryError::new_err(msg),
        E::Io { .. } => PyOSError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// The context module-level functions use: opened on first use, shared by every thread.
pub(crate) fn default_gpu() -> PyResult<Arc<gpucv::Gpu>> {
    static GPU: OnceLock<Arc<gpucv::Gpu>> = OnceLock::new();
    if let Some(g) = GPU.get() {
        return Ok(g.clone());
    }
    let g = Arc::new(gpucv::Gpu::new().map_err(py_err)?);
    Ok(GPU.get_or_init(|| g).clone())
}

/// Host pixels taken from a numpy array: the layout and the samples, as floats.
pub(crate) struct HostPixels<'a> {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// 1, 3 (BGR) or 4.
    pub(crate) channels: usize,
    /// The array was uint8.
    pub(crate) eight_bit: bool,
    /// Row-major samples, `channels` per pixel: a contiguous float32 array's own memory,
    /// else converted.
    pub(crate) data: Cow<'a, [f32]>,
}

pub(crate) fn dims(shape: &[usize]) -> PyResult<(u32, u32, usize)> {
    let (h, w, c) = match *shape {
        [h, w] => (h, w, 1),
        [h, w, c] if matches!(c, 1 | 3 | 4) => (h, w, c),
        _ => {
            return Err(PyValueError::new_err(format!(
                "gpucv takes HxW or HxWxC arrays with C = 1, 3 or 4, got shape {shape:?}"
            )))
        }
    };
    Ok((side_of(w)?, side_of(h)?, c))
}

/// Reads an array (any layout; a non-contiguous one is gathered in logical order).
pub(crate) fn host_pixels<'a>(arr: &'a Bound<'_, PyAny>) -> PyResult<HostPixels<'a>> {
    if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        let (width, height, channels) = dims(a.shape())?;
        let data = match a.as_slice() {
            Ok(s) => s.iter().map(|&v| f32::from(v)).collect(),
            Err(_) => a.as_array().iter().map(|&v| f32::from(v)).collect(),
        };
        return Ok(HostPixels {
            width,
            height,
            channels,
            eight_bit: true,
            data: Cow::Owned(data),
        });
    }
    if let Ok(a) = arr.cast::<numpy::PyArrayDyn<f32>>() {
        let (width, height, channels) = dims(a.shape())?;
        // A contiguous float32 array is uploaded from its own memory, not copied first.
        // SAFETY: the slice lives as long as `arr`, which keeps the array alive; nothing in
        // this crate writes to an input array, and a readonly borrow is taken (and released)
        // first so that an array Rust code holds mutably is refused.
        drop(
            a.try_readonly()
                .map_err(|e| PyValueError::new_err(e.to_string()))?,
        );
        let data = match unsafe { a.as_slice() } {
            Ok(s) => Cow::Borrowed(s),
            Err(_) => Cow::Owned(a.readonly().as_array().iter().copied().collect()),
        };
        return Ok(HostPixels {
            width,
            height,
            channels,
            eight_bit: false,
            data,
        });
    }
    let what = arr
        .getattr("dtype")
        .map(|d| d.to_string())
        .unwrap_or_else(|_| arr.get_type().to_string());
    Err(PyTypeError::new_err(format!(
        "gpucv takes numpy arrays of uint8 or float32, got {what}: convert with arr.astype(np.float32)"
    )))
}

/// An image on the GPU: grey, or colour in four channels (three-channel input keeps its
/// order, BGR, in the first three, with alpha 255).
#[derive(Clone)]
pub(crate) enum Planes {
    Gray(GpuImage<Gray>),
    Rgba(GpuImage<Rgba>),
}

/// One operation, ready to record on planes: what a module function runs in a submission of
/// its own and what a recording chains.
pub(crate) type Op = Box<dyn FnOnce(&mut Recorder<'_>, Planes) -> gpucv::Result<Planes> + Send>;

/// What a result is, for the download: its channels and dtype.
#[derive(Clone, Copy)]
pub(crate) struct Layout {
    pub(crate) channels: usize,
    pub(crate) eight_bit: bool,
}

pub(crate) fn upload(
    gpu: &gpucv::Gpu,
    rec: &mut Recorder<'_>,
    px: &HostPixels<'_>,
) -> gpucv::Result<Planes> {
    let (w, h) = (px.width, px.height);
    Ok(match px.channels {
        1 => Planes::Gray(GpuImage::<Gray>::from_slice(gpu, w, h, &px.data)?),
        _ if px.eight_bit => {
            // 8-bit colour travels packed, 4 bytes a pixel, and is unpacked on the GPU.
            let img = GpuImage::<Rgba8>::from_slice(gpu, w, h, &packed8(px))?;
            Planes::Rgba(rec.unpack_rgba8(&img)?)
        }
        c => {
            let rgba: Vec<[f32; 4]> = px
                .data
                .chunks_exact(c)
                .map(|p| [p[0], p[1], p[2], if c == 4 { p[3] } else { 255.0 }])
                .collect();
            Planes::Rgba(GpuImage::<Rgba>::from_slice(gpu, w, h, &rgba)?)
        }
    })
}

/// 8-bit colour pixels packed four bytes a pixel (alpha 255 for three channels).
pub(crate) fn packed8(px: &HostPixels<'_>) -> Vec<[u8; 4]> {
    let c = px.channels;
    px.data
        .chunks_exact(c)
        .map(|p| {
            [
                p[0] as u8,
                p[1] as u8,
                p[2] as u8,
                if c == 4 { p[3] as u8 } else { 255 },
            ]
        })
        .collect()
}

/// The samples of a result, in its layout (uint8 results rounded and saturated).
pub(crate) enum Samples {
    U8(Vec<u8>),
    F32(Vec<f32>),
}

pub(crate) fn download(
    gpu: &gpucv::Gpu,
    img: &Planes,
    layout: Layout,
) -> gpucv::Result<(u32, u32, Samples)> {
    let (w, h, flat): (u32, u32, Vec<f32>) = match img {
        Planes::Gray(g) => (g.width(), g.height(), g.download(gpu)?),
        Planes::Rgba(c) => {
            let px = c.download(gpu)?;
            let keep = layout.channels.max(1);
            let flat = if keep == 1 {
                px.iter().map(|p| p[0]).collect()
            } else {
                px.iter().flat_map(|p| p[..keep].to_vec()).collect()
            };
            (c.width(), c.height(), flat)
        }
    };
    let samples = if layout.eight_bit {
        Samples::U8(
            flat.iter()
                .map(|v| v.round_ties_even().clamp(0.0, 255.0) as u8)
                .collect(),
        )
    } else {
        Samples::F32(flat)
    };
    Ok((w, h, samples))
}

pub(crate) fn to_numpy<'py>(
    py: Python<'py>,
    (w, h, samples): (u32, u32, Samples),
    channels: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let shape: Vec<usize> = if channels == 1 {
        vec![h as usize, w as usize]
    } else {
        vec![h as usize, w as usize, channels]
    };
    Ok(match samples {
        Samples::U8(v) => PyArray1::from_vec(py, v).reshape(shape)?.into_any(),
        Samples::F32(v) => PyArray1::from_vec(py, v).reshape(shape)?.into_any(),
    })
}

/// Runs `op` on one array in one submission, with the GIL released: upload, record, submit,
/// download. `out` gives the result's dtype from the input's (`None`: the input's).
pub(crate) fn apply<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    out_eight_bit: Option<bool>,
    op: impl FnOnce(&mut Recorder<'_>, Planes) -> gpucv::Result<Planes> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    // (Op, a boxed closure, is one of these.)
    apply_pixels(py, host_pixels(src)?, out_eight_bit, op)
}

/// As [`apply`], on pixels already read (and checked) from the array.
pub(crate) fn apply_pixels<'py>(
    py: Python<'py>,
    px: HostPixels<'_>,
    out_eight_bit: Option<bool>,
    op: impl FnOnce(&mut Recorder<'_>, Planes) -> gpucv::Result<Planes> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let gpu = default_gpu()?;
    let channels = px.channels;
    let layout = Layout {
        channels,
        eight_bit: out_eight_bit.unwrap_or(px.eight_bit),
    };
    let result = py
        .detach(|| -> gpucv::Result<_> {
            let mut rec = gpu.recorder();
            let img = upload(&gpu, &mut rec, &px)?;
            let out = op(&mut rec, img)?;
            rec.submit()?;
            let channels = match &out {
                Planes::Gray(_) => 1,
                Planes::Rgba(_) => layout.channels,
            };
            Ok((
                download(&gpu, &out, Layout { channels, ..layout })?,
                channels,
            ))
        })
        .map_err(py_err)?;
    to_numpy(py, result.0, result.1)
}

/// OpenCV's border codes (`cv2.BORDER_*`).
pub(crate) fn border(code: i32) -> PyResult<Border> {
    Ok(match code {
        0 => Border::Constant(0.0),
        1 => Border::Replicate,
        2 => Border::Reflect,
        3 => Border::Wrap,
        4 => Border::Reflect101,
        _ => {
            return Err(PyValueError::new_err(format!(
            "borderType {code} is not one gpucv has: BORDER_CONSTANT (0), BORDER_REPLICATE (1), \
                 BORDER_REFLECT (2), BORDER_WRAP (3) or BORDER_REFLECT_101 (4)"
        )))
        }
    })
}

pub(crate) fn square(ksize: (i64, i64), what: &str) -> PyResult<u32> {
    if ksize.0 != ksize.1 {
        return Err(PyValueError::new_err(format!(
            "{what}: gpucv takes square kernels, got ksize {ksize:?}"
        )));
    }
    u32::try_from(ksize.0).map_err(|_| PyValueError::new_err(format!("{what}: ksize {ksize:?}")))
}

/// cv2.resize's interpolation codes.
pub(crate) fn resize_interp(interpolation: i32) -> PyResult<gpucv::geometry::Interp> {
    use gpucv::geometry::Interp;
    Ok(match interpolation {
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
    })
}

pub(crate) fn interp_of(flags: i32, what: &str) -> PyResult<gpucv::geometry::Interp> {
    use gpucv::geometry::Interp;
    Ok(match flags & 7 {
        0 => Interp::Nearest,
        1 => Interp::Bilinear,
        2 => Interp::Bicubic,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{what}: interpolation {} is not INTER_NEAREST, INTER_LINEAR or INTER_CUBIC",
                flags & 7
            )))
        }
    })
}

pub(crate) fn border_with_value(mode: i32, value: f64) -> PyResult<Border> {
    Ok(match border(mode)? {
        Border::Constant(_) => Border::Constant(value as f32),
        b => b,
    })
}

/// A grey image on the default context (for the functions that take grey only).
pub(crate) fn grey_input<'a>(px: HostPixels<'a>, what: &str) -> PyResult<HostPixels<'a>> {
    if px.channels != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} takes a grey image (convert with cvtColor first)"
        )));
    }
    Ok(px)
}

pub(crate) fn corners_array<'py>(py: Python<'py>, pts: &[[f32; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = pts.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![pts.len(), 1, 2])?
        .into_any())
}

/// Points given as cv2 gives them: an N x 1 x 2 (or N x 2) float32 array.
pub(crate) fn points_of(arr: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; 2]>> {
    let a = arr.extract::<PyReadonlyArrayDyn<'_, f32>>().map_err(|_| {
        PyTypeError::new_err(
            "points are a float32 array of N x 1 x 2 (or N x 2), as cv2 gives them",
        )
    })?;
    let shape = a.shape().to_vec();
    let ok = matches!(shape.as_slice(), [_, 2] | [_, 1, 2]);
    if !ok {
        return Err(PyValueError::new_err(format!(
            "points are N x 1 x 2 (or N x 2), got shape {shape:?}"
        )));
    }
    let flat: Vec<f32> = a.as_array().iter().copied().collect();
    Ok(flat.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
}

/// The output dtype of a derivative: CV_32F (5) gives float32; -1 the input's.
pub(crate) fn derivative_depth(ddepth: i32, what: &str) -> PyResult<Option<bool>> {
    match ddepth {
        5 => Ok(Some(false)),
        -1 => Ok(None),
        _ => Err(PyValueError::new_err(format!(
            "{what}: ddepth must be CV_32F (5) or -1 (gpucv computes in float32)"
        ))),
    }
}

/// Any array-like of numbers (a numpy array of any dtype, a list) as float64 values and the
/// shape numpy gives it.
pub(crate) fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| PyTypeError::new_err(format!("{what}: expected an array of numbers")))?;
    let a: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    Ok((a.shape().to_vec(), a.as_array().iter().copied().collect()))
}

/// An R x C matrix from an array-like of that shape.
pub(crate) fn matrix<const R: usize, const C: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<[[f64; C]; R]> {
    let (shape, v) = floats(obj, what)?;
    if shape != [R, C] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a {R}x{C} matrix, got shape {shape:?}"
        )));
    }
    let mut m = [[0.0; C]; R];
    for (i, row) in m.iter_mut().enumerate() {
        row.copy_from_slice(&v[i * C..(i + 1) * C]);
    }
    Ok(m)
}

/// A matrix as a float64 numpy array.
pub(crate) fn matrix_array<'py, const C: usize>(
    py: Python<'py>,
    rows: &[[f64; C]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![rows.len(), C])?
        .into_any())
}

/// A camera from cv2's cameraMatrix (3x3) and distCoeffs (None, or 4 or 5 numbers in any
/// shape: k1, k2, p1, p2[, k3]).
pub(crate) fn camera_of(
    k: &Bound<'_, PyAny>,
    dist: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<gpucv::geometry::Camera> {
    let k = matrix::<3, 3>(k, &format!("{what} (the camera matrix)"))?;
    let mut cam = gpucv::geometry::Camera::new(k[0][0], k[1][1], k[0][2], k[1][2]);
    cam.k = k;
    if let Some(d) = dist.filter(|d| !d.is_none()) {
        let (_, v) = floats(d, what)?;
        cam.dist = gpucv::geometry::Distortion::from_slice(&v).ok_or_else(|| {
            PyValueError::new_err(format!(
                "{what}: distCoeffs are 4 or 5 numbers (k1, k2, p1, p2[, k3]), got {}",
                v.len()
            ))
        })?;
    }
    Ok(cam)
}

/// A two-channel float32 array (H x W x 2: flow, maps, complex values) as pairs.
pub(crate) fn two_channel(
    arr: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<(u32, u32, Vec<[f32; 2]>)> {
    let a: PyReadonlyArrayDyn<'_, f32> = arr
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: expected a float32 H x W x 2 array")))?;
    let [h, w, 2] = *a.shape() else {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an H x W x 2 array, got shape {:?}",
            a.shape()
        )));
    };
    let v: Vec<f32> = match a.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => a.as_array().iter().copied().collect(),
    };
    let (w, h) = (side_of(w)?, side_of(h)?);
    Ok((w, h, v.chunks_exact(2).map(|p| [p[0], p[1]]).collect()))
}

fn side_of(n: usize) -> PyResult<u32> {
    u32::try_from(n).map_err(|_| PyValueError::new_err(format!("an image side of {n}")))
}

/// Pairs as an H x W x 2 float32 array.
pub(crate) fn pairs_array<'py>(
    py: Python<'py>,
    w: u32,
    h: u32,
    pairs: &[[f32; 2]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = pairs.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![h as usize, w as usize, 2])?
        .into_any())
}

/// Grey samples as an H x W float32 array.
pub(crate) fn gray_array<'py>(
    py: Python<'py>,
    w: u32,
    h: u32,
    v: Vec<f32>,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v)
        .reshape(vec![h as usize, w as usize])?
        .into_any())
}

/// 8-bit RGBA pixels as a cv2 BGR uint8 array (alpha dropped).
pub(crate) fn bgr8_array<'py>(
    py: Python<'py>,
    w: u32,
    h: u32,
    px: &[[u8; 4]],
) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<u8> = px.iter().flat_map(|p| [p[2], p[1], p[0]]).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![h as usize, w as usize, 3])?
        .into_any())
}
