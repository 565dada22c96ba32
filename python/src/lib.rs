//! `gpucv` for Python: numpy arrays in and out, OpenCV's function names and semantics, on the
//! same Rust library as the command line and the viewer (this crate converts and forwards).
//!
//! Arrays: uint8 or float32, `HxW` or `HxWxC` with C = 1, 3 or 4; three channels are BGR, as
//! cv2 reads them (the filters work per channel, so the order only matters for `cvtColor`).
//! A result has the input's dtype unless the cv2 function says otherwise (`Sobel` with
//! `CV_32F`, `Canny`'s uint8 edges); uint8 results are rounded half to even and saturated, as
//! OpenCV's `saturate_cast`. The GIL is released while the GPU works.

use std::sync::{Arc, OnceLock};

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use gpucv::{Border, GpuImage, Gray, Luma, Recorder, Rgba, Rgba8};

/// A gpucv error as the Python exception a user expects, with the same one-line message.
fn py_err(e: gpucv::Error) -> PyErr {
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
fn default_gpu() -> PyResult<Arc<gpucv::Gpu>> {
    static GPU: OnceLock<Arc<gpucv::Gpu>> = OnceLock::new();
    if let Some(g) = GPU.get() {
        return Ok(g.clone());
    }
    let g = Arc::new(gpucv::Gpu::new().map_err(py_err)?);
    Ok(GPU.get_or_init(|| g).clone())
}

/// Host pixels taken from a numpy array: the layout and the samples, as floats.
struct HostPixels {
    width: u32,
    height: u32,
    /// 1, 3 (BGR) or 4.
    channels: usize,
    /// The array was uint8.
    eight_bit: bool,
    /// Row-major samples, `channels` per pixel.
    data: Vec<f32>,
}

fn dims(shape: &[usize]) -> PyResult<(u32, u32, usize)> {
    let (h, w, c) = match *shape {
        [h, w] => (h, w, 1),
        [h, w, c] if matches!(c, 1 | 3 | 4) => (h, w, c),
        _ => {
            return Err(PyValueError::new_err(format!(
                "gpucv takes HxW or HxWxC arrays with C = 1, 3 or 4, got shape {shape:?}"
            )))
        }
    };
    let side = |n: usize| {
        u32::try_from(n).map_err(|_| PyValueError::new_err(format!("an image side of {n}")))
    };
    Ok((side(w)?, side(h)?, c))
}

/// Reads an array (any layout; a non-contiguous one is gathered in logical order).
fn host_pixels(arr: &Bound<'_, PyAny>) -> PyResult<HostPixels> {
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
            data,
        });
    }
    if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        let (width, height, channels) = dims(a.shape())?;
        let data = match a.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => a.as_array().iter().copied().collect(),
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
enum Planes {
    Gray(GpuImage<Gray>),
    Rgba(GpuImage<Rgba>),
}

/// One operation, ready to record on planes: what a module function runs in a submission of
/// its own and what a recording chains.
type Op = Box<dyn FnOnce(&mut Recorder<'_>, Planes) -> gpucv::Result<Planes> + Send>;

/// What a result is, for the download: its channels and dtype.
#[derive(Clone, Copy)]
struct Layout {
    channels: usize,
    eight_bit: bool,
}

fn upload(gpu: &gpucv::Gpu, rec: &mut Recorder<'_>, px: &HostPixels) -> gpucv::Result<Planes> {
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
fn packed8(px: &HostPixels) -> Vec<[u8; 4]> {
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
enum Samples {
    U8(Vec<u8>),
    F32(Vec<f32>),
}

fn download(gpu: &gpucv::Gpu, img: &Planes, layout: Layout) -> gpucv::Result<(u32, u32, Samples)> {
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

fn to_numpy<'py>(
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
fn apply<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    out_eight_bit: Option<bool>,
    op: impl FnOnce(&mut Recorder<'_>, Planes) -> gpucv::Result<Planes> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    // (Op, a boxed closure, is one of these.)
    apply_pixels(py, host_pixels(src)?, out_eight_bit, op)
}

/// As [`apply`], on pixels already read (and checked) from the array.
fn apply_pixels<'py>(
    py: Python<'py>,
    px: HostPixels,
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

/// Applies a per-channel filter to grey or colour planes alike.
macro_rules! per_plane {
    ($img:expr, |$g:ident| $body:expr) => {
        match $img {
            Planes::Gray($g) => Planes::Gray($body),
            Planes::Rgba($g) => Planes::Rgba($body),
        }
    };
}

/// OpenCV's border codes (`cv2.BORDER_*`).
fn border(code: i32) -> PyResult<Border> {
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

fn square(ksize: (i64, i64), what: &str) -> PyResult<u32> {
    if ksize.0 != ksize.1 {
        return Err(PyValueError::new_err(format!(
            "{what}: gpucv takes square kernels, got ksize {ksize:?}"
        )));
    }
    u32::try_from(ksize.0).map_err(|_| PyValueError::new_err(format!("{what}: ksize {ksize:?}")))
}

fn gaussian_op(ksize: (i64, i64), sigma_x: f64, sigma_y: f64, border_type: i32) -> PyResult<Op> {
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
fn gaussian_blur<'py>(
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
fn box_filter<'py>(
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
fn blur<'py>(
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
fn filter_2d<'py>(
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
    let k = gpucv::Kernel2d::new(k.width, k.height, k.data).map_err(py_err)?;
    let b = border(borderType)?;
    apply(py, src, out, move |rec, img| {
        Ok(per_plane!(img, |g| rec.filter2d(&g, &k, b)?))
    })
}

fn median_op(ksize: u32) -> Op {
    Box::new(move |rec, img| Ok(per_plane!(img, |g| rec.median_blur(&g, ksize)?)))
}

/// cv2.medianBlur(src, ksize): 3 or 5.
#[pyfunction]
#[pyo3(name = "medianBlur", signature = (src, ksize, dst=None))]
fn median_blur<'py>(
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
fn bilateral_filter<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    d: i32,
    sigmaColor: f64,
    sigmaSpace: f64,
    dst: Option<&Bound<'py, PyAny>>,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let b = border(borderType)?;
    let (sc, ss) = (sigmaColor as f32, sigmaSpace as f32);
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| rec.bilateral_filter(&g, d, sc, ss, b)?))
    })
}

/// cv2.cvtColor(src, code) to grey: COLOR_BGR2GRAY (6), COLOR_RGB2GRAY (7), COLOR_BGRA2GRAY
/// (10), COLOR_RGBA2GRAY (11). uint8 input gives OpenCV's fixed-point integers bit for bit.
#[pyfunction]
#[pyo3(name = "cvtColor", signature = (src, code, dst=None))]
#[allow(non_snake_case)]
fn cvt_color<'py>(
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
        for p in px.data.chunks_exact_mut(c) {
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

/// The output dtype of a derivative: CV_32F (5) gives float32; -1 the input's.
fn derivative_depth(ddepth: i32, what: &str) -> PyResult<Option<bool>> {
    match ddepth {
        5 => Ok(Some(false)),
        -1 => Ok(None),
        _ => Err(PyValueError::new_err(format!(
            "{what}: ddepth must be CV_32F (5) or -1 (gpucv computes in float32)"
        ))),
    }
}

/// cv2.Sobel(src, ddepth, dx, dy, ksize=3, scale=1, delta=0, borderType): ksize 1, 3, 5, 7 or
/// -1 (Scharr); ddepth CV_32F.
#[pyfunction]
#[pyo3(name = "Sobel", signature = (src, ddepth, dx, dy, dst=None, ksize=3, scale=1.0, delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn sobel<'py>(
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

fn sobel_op(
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
fn scharr<'py>(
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
fn laplacian<'py>(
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
fn canny<'py>(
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

fn canny_op(low: f64, high: f64, aperture: u32, l2: bool) -> Op {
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

/// cv2.pyrDown(src, borderType): half size, rounded up.
#[pyfunction]
#[pyo3(name = "pyrDown", signature = (src, dst=None, dstsize=None, borderType=4))]
#[allow(non_snake_case)]
fn pyr_down<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    dstsize: Option<(u32, u32)>,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    if dstsize.is_some() {
        return Err(PyValueError::new_err(
            "pyrDown: gpucv gives the default size ((w+1)/2, (h+1)/2)",
        ));
    }
    apply(py, src, None, pyr_down_op(borderType)?)
}

fn pyr_down_op(border_type: i32) -> PyResult<Op> {
    let b = border(border_type)?;
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec.pyr_down(&g, b)?))
    }))
}

/// cv2.pyrUp(src, dstsize=None): twice the size, or `dstsize` (each side 2n or 2n - 1).
#[pyfunction]
#[pyo3(name = "pyrUp", signature = (src, dst=None, dstsize=None))]
fn pyr_up<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    dstsize: Option<(u32, u32)>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    apply(py, src, None, move |rec, img| {
        Ok(per_plane!(img, |g| match dstsize {
            Some((w, h)) => rec.pyr_up_to(&g, w, h)?,
            None => rec.pyr_up(&g)?,
        }))
    })
}

/// cv2.resize(src, dsize, fx=0, fy=0, interpolation=INTER_LINEAR): INTER_NEAREST (0),
/// INTER_LINEAR (1), INTER_CUBIC (2), INTER_AREA (3).
#[pyfunction]
#[pyo3(signature = (src, dsize, dst=None, fx=0.0, fy=0.0, interpolation=1))]
fn resize<'py>(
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

fn interp_of(flags: i32, what: &str) -> PyResult<gpucv::geometry::Interp> {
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

fn border_with_value(mode: i32, value: f64) -> PyResult<Border> {
    Ok(match border(mode)? {
        Border::Constant(_) => Border::Constant(value as f32),
        b => b,
    })
}

/// cv2.warpAffine(src, M, dsize, flags=INTER_LINEAR, borderMode=BORDER_CONSTANT,
/// borderValue=0): M (2x3) maps source to output, or output to source with
/// WARP_INVERSE_MAP (16) in flags. borderValue is one number for every channel.
#[pyfunction]
#[pyo3(name = "warpAffine", signature = (src, M, dsize, dst=None, flags=1, borderMode=0, borderValue=0.0))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn warp_affine<'py>(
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
fn warp_perspective<'py>(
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

/// A grey image on the default context (for the functions that take grey only).
fn grey_input(px: HostPixels, what: &str) -> PyResult<HostPixels> {
    if px.channels != 1 {
        return Err(PyValueError::new_err(format!(
            "{what} takes a grey image (convert with cvtColor first)"
        )));
    }
    Ok(px)
}

/// cv2.matchTemplate(image, templ, method): TM_SQDIFF (0), TM_CCORR_NORMED (3) or
/// TM_CCOEFF_NORMED (5), on grey images; a float32 (H-h+1) x (W-w+1) map.
#[pyfunction]
#[pyo3(name = "matchTemplate", signature = (image, templ, method, result=None, mask=None))]
fn match_template<'py>(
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

fn corners_array<'py>(py: Python<'py>, pts: &[[f32; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f32> = pts.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![pts.len(), 1, 2])?
        .into_any())
}

/// Points given as cv2 gives them: an N x 1 x 2 (or N x 2) float32 array.
fn points_of(arr: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; 2]>> {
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

/// cv2.goodFeaturesToTrack(image, maxCorners, qualityLevel, minDistance, blockSize=3,
/// useHarrisDetector=False, k=0.04): the corners as an N x 1 x 2 float32 array, strongest
/// first (maxCorners 0: all).
#[pyfunction]
#[pyo3(name = "goodFeaturesToTrack", signature = (image, maxCorners, qualityLevel, minDistance, corners=None, mask=None, blockSize=3, useHarrisDetector=false, k=0.04))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn good_features_to_track<'py>(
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

/// cv2.calcOpticalFlowPyrLK(prevImg, nextImg, prevPts, nextPts, winSize=(21, 21),
/// maxLevel=3): (nextPts N x 1 x 2 float32, status N x 1 uint8, err N x 1 float32), err
/// being OpenCV's default (the windows' mean absolute difference). Grey images.
#[pyfunction]
#[pyo3(name = "calcOpticalFlowPyrLK", signature = (prevImg, nextImg, prevPts, nextPts=None, status=None, err=None, winSize=(21, 21), maxLevel=3))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn calc_optical_flow_pyr_lk<'py>(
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

/// Semi-global matching on census costs (`gpucv::stereo`): `StereoSGM(minDisparity=0,
/// numDisparities=128, P1=10, P2=120, paths=8, censusSize=(9, 7), uniqueness=0.95,
/// lrCheck=1.0)` and `compute(left, right)`, as `cv2.StereoSGBM` is used. Unlike
/// StereoSGBM's int16 disparities times 16, `compute` gives float32 pixels (sub-pixel), and
/// +inf where no disparity is valid.
#[pyclass(frozen, name = "StereoSGM")]
struct PyStereo {
    params: gpucv::stereo::StereoParams,
}

#[pymethods]
impl PyStereo {
    #[new]
    #[pyo3(signature = (minDisparity=0, numDisparities=128, P1=10, P2=120, paths=8, censusSize=(9, 7), uniqueness=0.95, lrCheck=Some(1.0)))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        minDisparity: i32,
        numDisparities: u32,
        P1: u32,
        P2: u32,
        paths: u32,
        censusSize: (u32, u32),
        uniqueness: f32,
        lrCheck: Option<f32>,
    ) -> Self {
        PyStereo {
            params: gpucv::stereo::StereoParams {
                min_disparity: minDisparity,
                num_disparities: numDisparities,
                census: gpucv::stereo::Census::new(censusSize.0, censusSize.1),
                paths,
                p1: P1,
                p2: P2,
                uniqueness,
                lr_check: lrCheck,
                ..Default::default()
            },
        }
    }

    /// The left view's disparity (float32 pixels, +inf where invalid) from a rectified pair
    /// of grey images of one size.
    fn compute<'py>(
        &self,
        py: Python<'py>,
        left: &Bound<'py, PyAny>,
        right: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let r = grey_input(host_pixels(right)?, "StereoSGM.compute (the right view)")?;
        let l = grey_input(host_pixels(left)?, "StereoSGM.compute")?;
        let gpu = default_gpu()?;
        let params = self.params;
        apply_pixels(py, l, Some(false), move |rec, img| {
            let gr = GpuImage::<Gray>::from_slice(&gpu, r.width, r.height, &r.data)?;
            match img {
                Planes::Gray(g) => Ok(Planes::Gray(rec.stereo_sgm(&g, &gr, &params)?)),
                Planes::Rgba(_) => unreachable!("checked grey"),
            }
        })
    }
}

/// cv2.imread(filename, flags=IMREAD_COLOR) through gpucv's readers (PNG, JPEG, TIFF, PNM,
/// BMP, WebP, PFM): IMREAD_COLOR (1) gives BGR, IMREAD_GRAYSCALE (0) grey as cv2.cvtColor
/// converts (see the README on IMREAD_GRAYSCALE), IMREAD_UNCHANGED (-1) keeps alpha. 8-bit
/// files give uint8; 16-bit and float files float32 on the 0..255 scale. Unlike cv2, a file
/// that cannot be read raises OSError instead of returning None.
#[pyfunction]
#[pyo3(signature = (filename, flags=1))]
fn imread<'py>(
    py: Python<'py>,
    filename: std::path::PathBuf,
    flags: i32,
) -> PyResult<Bound<'py, PyAny>> {
    use gpucv::io::{Depth, HostImage};
    let (img, depth) = py
        .detach(|| gpucv::io::read_image_with_depth(&filename))
        .map_err(py_err)?;
    let img = if flags == 0 {
        img.to_gray(depth, Luma::Rec601)
    } else {
        img
    };
    let (w, h) = img.size();
    let (channels, flat): (usize, Vec<f32>) = match &img {
        HostImage::Gray { data, .. } if flags == 1 => {
            (3, data.iter().flat_map(|&v| [v, v, v]).collect())
        }
        HostImage::Gray { data, .. } => (1, data.clone()),
        HostImage::Rgba { data, .. } if flags == -1 => (
            4,
            data.iter().flat_map(|p| [p[2], p[1], p[0], p[3]]).collect(),
        ),
        HostImage::Rgba { data, .. } => (3, data.iter().flat_map(|p| [p[2], p[1], p[0]]).collect()),
    };
    let samples = if depth == Depth::U8 {
        Samples::U8(flat.iter().map(|&v| v as u8).collect())
    } else {
        Samples::F32(flat)
    };
    to_numpy(py, (w, h, samples), channels)
}

/// cv2.imwrite(filename, img): by extension, PNG, JPEG, TIFF, PGM/PPM, BMP, WebP (8-bit,
/// rounded and saturated) or PFM (float); three channels are BGR. Written to a temporary file
/// and renamed, so a failed write leaves nothing. Raises OSError on failure; returns True.
#[pyfunction]
fn imwrite(py: Python<'_>, filename: std::path::PathBuf, img: &Bound<'_, PyAny>) -> PyResult<bool> {
    use gpucv::io::HostImage;
    let px = host_pixels(img)?;
    let host = match px.channels {
        1 => HostImage::Gray {
            width: px.width,
            height: px.height,
            data: px.data,
        },
        c => HostImage::Rgba {
            width: px.width,
            height: px.height,
            data: px
                .data
                .chunks_exact(c)
                .map(|p| [p[2], p[1], p[0], if c == 4 { p[3] } else { 255.0 }])
                .collect(),
        },
    };
    py.detach(|| gpucv::io::write_image(&filename, &host))
        .map_err(py_err)?;
    Ok(true)
}

/// cv2.sepFilter2D(src, ddepth, kernelX, kernelY, borderType): kernelX along rows, kernelY
/// along columns (odd lengths up to 31), centre anchor, delta 0.
#[pyfunction]
#[pyo3(name = "sepFilter2D", signature = (src, ddepth, kernelX, kernelY, dst=None, anchor=(-1, -1), delta=0.0, borderType=4))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn sep_filter_2d<'py>(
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

/// cv2.buildPyramid(src, maxlevel, borderType): [src, pyrDown(src), ...], maxlevel + 1
/// images, in one submission.
#[pyfunction]
#[pyo3(name = "buildPyramid", signature = (src, maxlevel, dst=None, borderType=4))]
#[allow(non_snake_case)]
fn build_pyramid<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    maxlevel: u32,
    dst: Option<&Bound<'py, PyAny>>,
    borderType: i32,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let _ = dst;
    let b = border(borderType)?;
    let px = host_pixels(src)?;
    let gpu = default_gpu()?;
    let layout = Layout {
        channels: px.channels,
        eight_bit: px.eight_bit,
    };
    let levels = py
        .detach(|| -> gpucv::Result<Vec<_>> {
            let mut rec = gpu.recorder();
            let mut level = upload(&gpu, &mut rec, &px)?;
            let mut all = vec![level.clone()];
            for _ in 0..maxlevel {
                level = per_plane!(level, |g| rec.pyr_down(&g, b)?);
                all.push(level.clone());
            }
            rec.submit()?;
            all.iter().map(|l| download(&gpu, l, layout)).collect()
        })
        .map_err(py_err)?;
    levels
        .into_iter()
        .map(|l| to_numpy(py, l, layout.channels))
        .collect()
}

/// cv2.cornerMinEigenVal(src, blockSize, ksize=3) and, with `harris_k`, cv2.cornerHarris: a
/// grey image's float32 response (Sobel aperture 3, reflect-101 borders).
fn corner_response<'py>(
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
fn corner_min_eigen_val<'py>(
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
fn corner_harris<'py>(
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

/// A real grey image's 2D transform as a complex64 array: the full spectrum (`half` false,
/// numpy.fft.fft2) or the half one (numpy.fft.rfft2).
fn real_fft<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    half: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let px = grey_input(host_pixels(a)?, "the FFT")?;
    let gpu = default_gpu()?;
    let (w, h, spectrum) = py
        .detach(|| -> gpucv::Result<_> {
            let img = GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data)?;
            let mut rec = gpu.recorder();
            let f = if half {
                rec.rfft2(&img)?
            } else {
                rec.fft2_real(&img)?
            };
            rec.submit()?;
            Ok((f.width(), f.height(), f.download(&gpu)?))
        })
        .map_err(py_err)?;
    let values: Vec<numpy::Complex32> = spectrum
        .into_iter()
        .map(|[re, im]| numpy::Complex32::new(re, im))
        .collect();
    Ok(PyArray1::from_vec(py, values)
        .reshape(vec![h as usize, w as usize])?
        .into_any())
}

/// numpy.fft.fft2 of a real grey image (uint8 or float32), in complex64.
#[pyfunction]
fn fft2<'py>(py: Python<'py>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    real_fft(py, a, false)
}

/// numpy.fft.rfft2 of a real grey image: height x (width / 2 + 1) complex64 frequencies.
#[pyfunction]
fn rfft2<'py>(py: Python<'py>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    real_fft(py, a, true)
}

/// Point pairs as cv2 takes them: N x 2 or N x 1 x 2, float32 or float64.
fn point_pairs(arr: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<[f64; 2]>> {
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
fn find_homography<'py>(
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

/// gpucv's dense pyramidal Lucas-Kanade: the flow from `prev` to `next` (grey, one size) as
/// an H x W x 2 float32 array (u, v), with `next(x + u, y + v) ~ prev(x, y)`, and the
/// per-pixel confidence (H x W float32). There is no cv2 function of this name; cv2's dense
/// flows are Farneback and DIS.
#[pyfunction]
#[pyo3(name = "denseOpticalFlow", signature = (prev, next, levels=3, winSize=15, iters=10))]
#[allow(non_snake_case)]
fn dense_optical_flow<'py>(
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

/// A GPU context: the adapter, its limits and the kernel shape; `gpucv.Gpu()` opens the
/// best adapter (a GPU, else lavapipe) as `gpucv::Gpu::new` does.
#[pyclass(frozen, name = "Gpu")]
struct PyGpu {
    inner: Arc<gpucv::Gpu>,
}

#[pymethods]
impl PyGpu {
    #[new]
    fn new(py: Python<'_>) -> PyResult<Self> {
        let inner = py.detach(gpucv::Gpu::new).map_err(py_err)?;
        Ok(PyGpu {
            inner: Arc::new(inner),
        })
    }

    /// The adapter's name.
    #[getter]
    fn adapter(&self) -> String {
        self.inner.adapter_name()
    }

    /// The adapter and device: name, driver, backend, kernel shape, timestamps, limits.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("adapter", self.inner.adapter_name())?;
        if let Some(i) = self.inner.adapter_info() {
            d.set_item("driver", format!("{} {}", i.driver, i.driver_info))?;
            d.set_item("backend", format!("{:?}", i.backend))?;
            d.set_item("device_type", format!("{:?}", i.device_type))?;
        }
        d.set_item("shape", self.inner.shape().name())?;
        d.set_item("timestamps", self.inner.has_timestamps())?;
        let l = self.inner.limits();
        d.set_item("max_buffer_size", l.max_buffer_size)?;
        d.set_item(
            "max_storage_buffer_binding_size",
            l.max_storage_buffer_binding_size,
        )?;
        d.set_item(
            "max_compute_workgroup_storage_size",
            l.max_compute_workgroup_storage_size,
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("gpucv.Gpu({:?})", self.inner.adapter_name())
    }

    /// Uploads a numpy array (uint8 or float32, HxW or HxWxC) to an Image on this GPU.
    fn upload(&self, py: Python<'_>, array: &Bound<'_, PyAny>) -> PyResult<PyImage> {
        let px = host_pixels(array)?;
        let gpu = self.inner.clone();
        let layout = Layout {
            channels: px.channels,
            eight_bit: px.eight_bit,
        };
        let planes = py
            .detach(|| -> gpucv::Result<Planes> {
                let mut rec = gpu.recorder();
                let planes = upload(&gpu, &mut rec, &px)?;
                rec.submit()?;
                Ok(planes)
            })
            .map_err(py_err)?;
        Ok(PyImage {
            gpu: self.inner.clone(),
            planes,
            layout,
        })
    }

    /// A recording on this GPU: `with gpu.record() as r:` chains operations into one
    /// submission.
    fn record(&self) -> PyRecording {
        let gpu = self.inner.clone();
        // SAFETY: the recorder borrows the context behind `gpu`, an Arc the recording keeps
        // alive as its own field; the recorder is declared before it and so dropped first,
        // and it never leaves the recording.
        let rec: Recorder<'static> =
            unsafe { std::mem::transmute::<Recorder<'_>, Recorder<'static>>(gpu.recorder()) };
        PyRecording {
            rec: std::sync::Mutex::new(Some(rec)),
            gpu,
            timings: Vec::new(),
        }
    }
}

/// An image held on the GPU (`Gpu.upload`); `download()` gives the numpy array back.
#[pyclass(frozen, name = "Image")]
struct PyImage {
    gpu: Arc<gpucv::Gpu>,
    planes: Planes,
    layout: Layout,
}

#[pymethods]
impl PyImage {
    /// (height, width) or (height, width, channels), as numpy.
    #[getter]
    fn shape(&self) -> Vec<usize> {
        let (w, h) = match &self.planes {
            Planes::Gray(g) => (g.width(), g.height()),
            Planes::Rgba(c) => (c.width(), c.height()),
        };
        let mut shape = vec![h as usize, w as usize];
        if !matches!(self.planes, Planes::Gray(_)) {
            shape.push(self.layout.channels);
        }
        shape
    }

    /// The pixels as a numpy array (uint8 where the upload was uint8, else float32).
    fn download<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let channels = match self.planes {
            Planes::Gray(_) => 1,
            Planes::Rgba(_) => self.layout.channels,
        };
        let (gpu, planes, layout) = (&self.gpu, &self.planes, self.layout);
        let samples = py
            .detach(|| download(gpu, planes, Layout { channels, ..layout }))
            .map_err(py_err)?;
        to_numpy(py, samples, channels)
    }
}

/// A recording: operations on `Image`s chained into one GPU submission, made by
/// `Gpu.record()` and used as `with gpu.record() as r: ...`. Each method records at once and
/// returns the result's `Image`; the work runs when the block ends (or at `submit()`), and
/// `timings` then holds each operation's GPU time (label, ms).
#[pyclass(name = "Recording")]
struct PyRecording {
    // Declared before `gpu`: dropped first, so the recorder never outlives the context it
    // borrows.
    rec: std::sync::Mutex<Option<Recorder<'static>>>,
    gpu: Arc<gpucv::Gpu>,
    #[pyo3(get)]
    timings: Vec<(String, f64)>,
}

impl PyRecording {
    fn chain(&mut self, img: &PyImage, eight_bit: Option<bool>, op: Op) -> PyResult<PyImage> {
        if !Arc::ptr_eq(&img.gpu, &self.gpu) {
            return Err(PyValueError::new_err(
                "the image belongs to another gpucv.Gpu: upload it to this one",
            ));
        }
        let mut guard = self.rec.lock().unwrap_or_else(|e| e.into_inner());
        let rec = guard
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("the recording was submitted already"))?;
        let out = op(rec, img.planes.clone()).map_err(py_err)?;
        let channels = match out {
            Planes::Gray(_) => 1,
            Planes::Rgba(_) => img.layout.channels,
        };
        Ok(PyImage {
            gpu: self.gpu.clone(),
            planes: out,
            layout: Layout {
                channels,
                eight_bit: eight_bit.unwrap_or(img.layout.eight_bit),
            },
        })
    }
}

#[pymethods]
impl PyRecording {
    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    #[pyo3(signature = (exc_type=None, _exc=None, _tb=None))]
    fn __exit__(
        &mut self,
        py: Python<'_>,
        exc_type: Option<&Bound<'_, PyAny>>,
        _exc: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let pending = self.rec.lock().unwrap_or_else(|e| e.into_inner()).is_some();
        if exc_type.is_none() && pending {
            self.submit(py)?;
        }
        Ok(false)
    }

    /// Submits the recorded work once and waits; returns the operations' GPU times.
    fn submit(&mut self, py: Python<'_>) -> PyResult<Vec<(String, f64)>> {
        let rec = self
            .rec
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("the recording was submitted already"))?;
        let report = py.detach(move || rec.submit()).map_err(py_err)?;
        self.timings = report
            .ops
            .into_iter()
            .map(|o| (o.label, o.gpu_ms))
            .collect();
        Ok(self.timings.clone())
    }

    /// As cv2.GaussianBlur, on an Image.
    #[pyo3(name = "GaussianBlur", signature = (src, ksize, sigmaX, sigmaY=0.0, borderType=4))]
    #[allow(non_snake_case)]
    fn gaussian_blur(
        &mut self,
        src: &PyImage,
        ksize: (i64, i64),
        sigmaX: f64,
        sigmaY: f64,
        borderType: i32,
    ) -> PyResult<PyImage> {
        let op = gaussian_op(ksize, sigmaX, sigmaY, borderType)?;
        self.chain(src, None, op)
    }

    /// As cv2.medianBlur, on an Image.
    #[pyo3(name = "medianBlur")]
    fn median_blur(&mut self, src: &PyImage, ksize: u32) -> PyResult<PyImage> {
        self.chain(src, None, median_op(ksize))
    }

    /// As cv2.Sobel with ddepth CV_32F, on an Image (the result is float32).
    #[pyo3(name = "Sobel", signature = (src, dx, dy, ksize=3, scale=1.0, delta=0.0, borderType=4))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn sobel(
        &mut self,
        src: &PyImage,
        dx: u32,
        dy: u32,
        ksize: i32,
        scale: f64,
        delta: f64,
        borderType: i32,
    ) -> PyResult<PyImage> {
        let op = sobel_op(dx, dy, ksize, scale, delta, borderType)?;
        self.chain(src, Some(false), op)
    }

    /// As cv2.Canny, on a grey Image (the result is uint8 0/255).
    #[pyo3(name = "Canny", signature = (image, threshold1, threshold2, apertureSize=3, L2gradient=false))]
    #[allow(non_snake_case)]
    fn canny(
        &mut self,
        image: &PyImage,
        threshold1: f64,
        threshold2: f64,
        apertureSize: u32,
        L2gradient: bool,
    ) -> PyResult<PyImage> {
        let op = canny_op(threshold1, threshold2, apertureSize, L2gradient);
        self.chain(image, Some(true), op)
    }

    /// As cv2.pyrDown, on an Image.
    #[pyo3(name = "pyrDown", signature = (src, borderType=4))]
    #[allow(non_snake_case)]
    fn pyr_down(&mut self, src: &PyImage, borderType: i32) -> PyResult<PyImage> {
        let op = pyr_down_op(borderType)?;
        self.chain(src, None, op)
    }
}

/// gpucv's Python module (the package `gpucv` re-exports it).
#[pymodule]
fn _gpucv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyGpu>()?;
    m.add_class::<PyImage>()?;
    m.add_class::<PyRecording>()?;
    m.add_function(wrap_pyfunction!(gaussian_blur, m)?)?;
    m.add_function(wrap_pyfunction!(box_filter, m)?)?;
    m.add_function(wrap_pyfunction!(blur, m)?)?;
    m.add_function(wrap_pyfunction!(filter_2d, m)?)?;
    m.add_function(wrap_pyfunction!(median_blur, m)?)?;
    m.add_function(wrap_pyfunction!(bilateral_filter, m)?)?;
    m.add_function(wrap_pyfunction!(cvt_color, m)?)?;
    m.add_function(wrap_pyfunction!(sobel, m)?)?;
    m.add_function(wrap_pyfunction!(scharr, m)?)?;
    m.add_function(wrap_pyfunction!(laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(canny, m)?)?;
    m.add_function(wrap_pyfunction!(pyr_down, m)?)?;
    m.add_function(wrap_pyfunction!(pyr_up, m)?)?;
    m.add_function(wrap_pyfunction!(resize, m)?)?;
    m.add_function(wrap_pyfunction!(warp_affine, m)?)?;
    m.add_function(wrap_pyfunction!(warp_perspective, m)?)?;
    m.add_function(wrap_pyfunction!(match_template, m)?)?;
    m.add_function(wrap_pyfunction!(good_features_to_track, m)?)?;
    m.add_function(wrap_pyfunction!(calc_optical_flow_pyr_lk, m)?)?;
    m.add_class::<PyStereo>()?;
    m.add_function(wrap_pyfunction!(imread, m)?)?;
    m.add_function(wrap_pyfunction!(sep_filter_2d, m)?)?;
    m.add_function(wrap_pyfunction!(build_pyramid, m)?)?;
    m.add_function(wrap_pyfunction!(corner_min_eigen_val, m)?)?;
    m.add_function(wrap_pyfunction!(corner_harris, m)?)?;
    m.add_function(wrap_pyfunction!(fft2, m)?)?;
    m.add_function(wrap_pyfunction!(rfft2, m)?)?;
    m.add_function(wrap_pyfunction!(find_homography, m)?)?;
    m.add_function(wrap_pyfunction!(dense_optical_flow, m)?)?;
    m.add_function(wrap_pyfunction!(imwrite, m)?)?;
    Ok(())
}
