//! Fourier transforms: numpy-style fft2 and rfft2.

use crate::prelude::*;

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
