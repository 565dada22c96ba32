//! Fourier transforms: cv2.dft and cv2.idft (complex output and OpenCV's packed CCS layout),
//! numpy-style fft2 and rfft2, and the engine's own spectra and hybrid images.

use crate::prelude::*;
use gpucv::fft::Direction;
use gpucv::image::Complex;

/// A real grey image's 2D transform as a complex64 array: the full spectrum (`half` false,
/// numpy.fft.fft2) or the half one (numpy.fft.rfft2).
pub(crate) fn real_fft<'py>(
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
pub(crate) fn fft2<'py>(py: Python<'py>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    real_fft(py, a, false)
}

/// numpy.fft.rfft2 of a real grey image: height x (width / 2 + 1) complex64 frequencies.
#[pyfunction]
pub(crate) fn rfft2<'py>(py: Python<'py>, a: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    real_fft(py, a, true)
}

// cv2's DFT flags.
const DFT_INVERSE: i32 = 1;
const DFT_SCALE: i32 = 2;
const DFT_ROWS: i32 = 4;
const DFT_COMPLEX_OUTPUT: i32 = 16;
const DFT_REAL_OUTPUT: i32 = 32;
const DFT_COMPLEX_INPUT: i32 = 64;

/// cv2.dft(src, flags=0, nonzeroRows=0): the discrete Fourier transform of a float32 array,
/// real (H x W) or complex (H x W x 2), forward or inverse (DFT_INVERSE), of every row alone
/// (DFT_ROWS) or 2D. A real input's forward transform is the full H x W x 2 spectrum with
/// DFT_COMPLEX_OUTPUT, else OpenCV's packed CCS layout (H x W, real); a real input to the
/// inverse is read as CCS and gives a real image. As cv2, neither direction is scaled unless
/// DFT_SCALE (divide by the number of values); DFT_REAL_OUTPUT keeps the real part of a
/// complex inverse. nonzeroRows must be 0. Lengths need not be powers of two.
#[pyfunction]
#[pyo3(signature = (src, dst=None, flags=0, nonzeroRows=0))]
#[allow(non_snake_case)]
pub(crate) fn dft<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    flags: i32,
    nonzeroRows: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    transform(py, src, flags, nonzeroRows, "dft")
}

/// cv2.idft(src, flags=0, nonzeroRows=0): cv2.dft with DFT_INVERSE (unscaled unless
/// DFT_SCALE, as cv2).
#[pyfunction]
#[pyo3(signature = (src, dst=None, flags=0, nonzeroRows=0))]
#[allow(non_snake_case)]
pub(crate) fn idft<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    dst: Option<&Bound<'py, PyAny>>,
    flags: i32,
    nonzeroRows: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    transform(py, src, flags | DFT_INVERSE, nonzeroRows, "idft")
}

/// A transform of a complex image, recorded.
type ComplexJob<'a> =
    dyn Fn(&mut Recorder<'_>, &GpuImage<Complex>) -> gpucv::Result<GpuImage<Complex>> + Sync + 'a;

/// What dft's input holds.
enum Input<'a> {
    Real(HostPixels<'a>),
    Complex(u32, u32, Vec<[f32; 2]>),
}

fn transform<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    flags: i32,
    nonzero_rows: i32,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let known = DFT_INVERSE
        | DFT_SCALE
        | DFT_ROWS
        | DFT_COMPLEX_OUTPUT
        | DFT_REAL_OUTPUT
        | DFT_COMPLEX_INPUT;
    if flags & !known != 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: flags {flags} hold bits that are not DFT_INVERSE, DFT_SCALE, DFT_ROWS, \
             DFT_COMPLEX_OUTPUT, DFT_REAL_OUTPUT or DFT_COMPLEX_INPUT"
        )));
    }
    if nonzero_rows != 0 {
        return Err(PyValueError::new_err(format!(
            "{what}: gpucv transforms every row (nonzeroRows must be 0)"
        )));
    }
    let float32 = src
        .getattr("dtype")
        .and_then(|d| d.getattr("name"))
        .and_then(|n| n.extract::<String>())
        .is_ok_and(|n| n == "float32");
    if !float32 {
        return Err(PyTypeError::new_err(format!(
            "{what} takes a float32 array, as cv2.dft does: convert with np.float32(a)"
        )));
    }
    let shape: Vec<usize> = src.getattr("shape")?.extract()?;
    let input = if shape.len() == 3 && shape[2] == 2 {
        let (w, h, v) = two_channel(src, what)?;
        Input::Complex(w, h, v)
    } else {
        Input::Real(grey_input(host_pixels(src)?, what)?)
    };
    let inverse = flags & DFT_INVERSE != 0;
    let rows = flags & DFT_ROWS != 0;
    let (w, h) = match &input {
        Input::Real(px) => (px.width, px.height),
        Input::Complex(w, h, _) => (*w, *h),
    };
    // gpucv's inverse divides by the number of values and its forward transform does not;
    // cv2 divides in either direction only with DFT_SCALE.
    let n = if rows { w } else { w * h } as f32;
    let factor = match (inverse, flags & DFT_SCALE != 0) {
        (false, false) | (true, true) => 1.0,
        (false, true) => 1.0 / n,
        (true, false) => n,
    };
    let dir = if inverse {
        Direction::Inverse
    } else {
        Direction::Forward
    };
    let gpu = default_gpu()?;
    let run =
        |values: Vec<[f32; 2]>, job: &ComplexJob<'_>| -> PyResult<(u32, u32, Vec<[f32; 2]>)> {
            py.detach(|| -> gpucv::Result<_> {
                let img = GpuImage::<Complex>::from_slice(&gpu, w, h, &values)?;
                let mut rec = gpu.recorder();
                let out = job(&mut rec, &img)?;
                rec.submit()?;
                Ok((out.width(), out.height(), out.download(&gpu)?))
            })
            .map_err(py_err)
        };
    let scaled = |v: Vec<[f32; 2]>| -> Vec<[f32; 2]> {
        if factor == 1.0 {
            v
        } else {
            v.into_iter()
                .map(|[a, b]| [a * factor, b * factor])
                .collect()
        }
    };
    match input {
        Input::Complex(_, _, values) => {
            let (_, _, out) = run(values, &|rec, img| {
                if rows {
                    rec.fft_rows(img, dir)
                } else {
                    rec.fft2(img, dir)
                }
            })?;
            let out = scaled(out);
            if inverse && flags & DFT_REAL_OUTPUT != 0 {
                gray_array(py, w, h, out.iter().map(|p| p[0]).collect())
            } else {
                pairs_array(py, w, h, &out)
            }
        }
        Input::Real(px) if !inverse => {
            let complex_out = flags & DFT_COMPLEX_OUTPUT != 0;
            let (uw, uh, spectrum) = if rows {
                run(px.data.iter().map(|&v| [v, 0.0]).collect(), &|rec, img| {
                    rec.fft_rows(img, Direction::Forward)
                })?
            } else {
                py.detach(|| -> gpucv::Result<_> {
                    let img = GpuImage::<Gray>::from_slice(&gpu, w, h, &px.data)?;
                    let mut rec = gpu.recorder();
                    let out = if complex_out {
                        rec.fft2_real(&img)?
                    } else {
                        rec.rfft2(&img)?
                    };
                    rec.submit()?;
                    Ok((out.width(), out.height(), out.download(&gpu)?))
                })
                .map_err(py_err)?
            };
            let spectrum = scaled(spectrum);
            match (complex_out, rows) {
                (true, _) => pairs_array(py, uw, uh, &spectrum),
                (false, true) => {
                    let packed = spectrum
                        .chunks_exact(w as usize)
                        .flat_map(|row| ccs_row(row, w as usize))
                        .collect();
                    gray_array(py, w, h, packed)
                }
                (false, false) => gray_array(py, w, h, ccs_pack(&spectrum, w as usize, h as usize)),
            }
        }
        Input::Real(px) => {
            // A CCS-packed spectrum to a real image.
            let (wu, hu) = (w as usize, h as usize);
            let out: Vec<f32> = if rows {
                let full: Vec<[f32; 2]> =
                    px.data.chunks_exact(wu).flat_map(ccs_row_unpack).collect();
                let (_, _, out) = run(full, &|rec, img| rec.fft_rows(img, Direction::Inverse))?;
                out.iter().map(|p| p[0]).collect()
            } else {
                let half = ccs_unpack(&px.data, wu, hu);
                py.detach(|| -> gpucv::Result<_> {
                    let img = GpuImage::<Complex>::from_slice(&gpu, w / 2 + 1, h, &half)?;
                    let mut rec = gpu.recorder();
                    let out = rec.irfft2(&img, w)?;
                    rec.submit()?;
                    out.download(&gpu)
                })
                .map_err(py_err)?
            };
            let out = if factor == 1.0 {
                out
            } else {
                out.into_iter().map(|v| v * factor).collect()
            };
            gray_array(py, w, h, out)
        }
    }
}

/// One row's real spectrum (`full`, at least `w / 2 + 1` values) in CCS order: Re X0, then
/// (Re Xk, Im Xk) for k = 1 .. (w - 1) / 2, then Re X(w/2) when w is even.
fn ccs_row(full: &[[f32; 2]], w: usize) -> Vec<f32> {
    let mut out = vec![0.0; w];
    out[0] = full[0][0];
    for k in 1..=(w - 1) / 2 {
        out[2 * k - 1] = full[k][0];
        out[2 * k] = full[k][1];
    }
    if w.is_multiple_of(2) && w > 1 {
        out[w - 1] = full[w / 2][0];
    }
    out
}

/// The full conjugate-symmetric spectrum of one CCS row.
fn ccs_row_unpack(row: &[f32]) -> Vec<[f32; 2]> {
    let w = row.len();
    let mut full = vec![[0.0; 2]; w];
    full[0] = [row[0], 0.0];
    for k in 1..=(w - 1) / 2 {
        full[k] = [row[2 * k - 1], row[2 * k]];
        full[w - k] = [row[2 * k - 1], -row[2 * k]];
    }
    if w.is_multiple_of(2) && w > 1 {
        full[w / 2] = [row[w - 1], 0.0];
    }
    full
}

/// A real image's half spectrum (`h` rows of `w / 2 + 1`) in OpenCV's 2D CCS layout: the
/// columns of frequencies 1 .. (w - 1) / 2 as (Re, Im) column pairs, and the columns of
/// frequency 0 and (w even) w / 2, each the spectrum of a real column, packed along the
/// column as a row is.
fn ccs_pack(half: &[[f32; 2]], w: usize, h: usize) -> Vec<f32> {
    let hw = w / 2 + 1;
    let mut out = vec![0.0; w * h];
    for r in 0..h {
        for k in 1..=(w - 1) / 2 {
            out[r * w + 2 * k - 1] = half[r * hw + k][0];
            out[r * w + 2 * k] = half[r * hw + k][1];
        }
    }
    let mut specials = vec![(0, 0)];
    if w.is_multiple_of(2) && w > 1 {
        specials.push((w / 2, w - 1));
    }
    for (k, c) in specials {
        let column: Vec<[f32; 2]> = (0..h).map(|r| half[r * hw + k]).collect();
        for (r, v) in ccs_row(&column, h).into_iter().enumerate() {
            out[r * w + c] = v;
        }
    }
    out
}

/// The half spectrum (`h` rows of `w / 2 + 1`) held by a 2D CCS array.
fn ccs_unpack(ccs: &[f32], w: usize, h: usize) -> Vec<[f32; 2]> {
    let hw = w / 2 + 1;
    let mut half = vec![[0.0; 2]; hw * h];
    for r in 0..h {
        for k in 1..=(w - 1) / 2 {
            half[r * hw + k] = [ccs[r * w + 2 * k - 1], ccs[r * w + 2 * k]];
        }
    }
    let mut specials = vec![(0, 0)];
    if w.is_multiple_of(2) && w > 1 {
        specials.push((w / 2, w - 1));
    }
    for (k, c) in specials {
        let column: Vec<f32> = (0..h).map(|r| ccs[r * w + c]).collect();
        for (r, v) in ccs_row_unpack(&column).into_iter().enumerate() {
            half[r * hw + k] = v;
        }
    }
    half
}

/// Runs a two-image or one-image grey recording and downloads its grey result.
fn grey_job<'py>(
    py: Python<'py>,
    inputs: Vec<HostPixels<'_>>,
    job: impl FnOnce(&mut Recorder<'_>, &[GpuImage<Gray>]) -> gpucv::Result<GpuImage<Gray>> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    let gpu = default_gpu()?;
    let (w, h, v) = py
        .detach(|| -> gpucv::Result<_> {
            let imgs = inputs
                .iter()
                .map(|px| GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data))
                .collect::<gpucv::Result<Vec<_>>>()?;
            let mut rec = gpu.recorder();
            let out = job(&mut rec, &imgs)?;
            rec.submit()?;
            Ok((out.width(), out.height(), out.download(&gpu)?))
        })
        .map_err(py_err)?;
    gray_array(py, w, h, v)
}

/// gpucv's hybrid image (Oliva, Torralba and Schyns): `low` low-passed by a Gaussian of
/// `lowSigma` pixels plus `high` high-passed by one of `highSigma`, in the frequency domain;
/// grey images of one size, a float32 result. No cv2 counterpart.
#[pyfunction]
#[pyo3(name = "hybridImage", signature = (low, high, lowSigma=6.0, highSigma=3.0))]
#[allow(non_snake_case)]
pub(crate) fn hybrid_image<'py>(
    py: Python<'py>,
    low: &Bound<'py, PyAny>,
    high: &Bound<'py, PyAny>,
    lowSigma: f64,
    highSigma: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let a = grey_input(host_pixels(low)?, "hybridImage")?;
    let b = grey_input(host_pixels(high)?, "hybridImage")?;
    grey_job(py, vec![a, b], move |rec, i| {
        rec.hybrid_image(&i[0], &i[1], lowSigma, highSigma)
    })
}

/// gpucv's centred log-magnitude spectrum of a grey image, `log(1 + |fftshift(fft2(src))|)`
/// (numpy's fftshift), float32. No cv2 counterpart.
#[pyfunction]
#[pyo3(name = "logSpectrum")]
pub(crate) fn log_spectrum<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = grey_input(host_pixels(src)?, "logSpectrum")?;
    grey_job(py, vec![a], |rec, i| rec.log_spectrum(&i[0]))
}

/// gpucv's centred phase spectrum of a grey image, `angle(fftshift(fft2(src)))` in radians,
/// float32. No cv2 counterpart.
#[pyfunction]
#[pyo3(name = "phaseSpectrum")]
pub(crate) fn phase_spectrum<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = grey_input(host_pixels(src)?, "phaseSpectrum")?;
    grey_job(py, vec![a], |rec, i| rec.phase_spectrum(&i[0]))
}
