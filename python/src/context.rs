//! The engine's own shape in Python: a Gpu context, images kept on the GPU, and recordings
//! that chain operations into one submission.

use crate::prelude::*;
use crate::{derivatives::*, filters::*, geometry::*, pyramid::*};

/// A GPU context: the adapter, its limits and the kernel shape; `gpucv.Gpu()` opens the
/// best adapter (a GPU, else lavapipe) as `gpucv::Gpu::new` does.
#[pyclass(frozen, name = "Gpu")]
pub(crate) struct PyGpu {
    pub(crate) inner: Arc<gpucv::Gpu>,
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
            rec: Mutex::new(Some(rec)),
            gpu,
            timings: Vec::new(),
        }
    }
}

/// An image held on the GPU (`Gpu.upload`); `download()` gives the numpy array back.
#[pyclass(frozen, name = "Image")]
pub(crate) struct PyImage {
    pub(crate) gpu: Arc<gpucv::Gpu>,
    pub(crate) planes: Planes,
    pub(crate) layout: Layout,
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
pub(crate) struct PyRecording {
    // Declared before `gpu`: dropped first, so the recorder never outlives the context it
    // borrows.
    pub(crate) rec: Mutex<Option<Recorder<'static>>>,
    pub(crate) gpu: Arc<gpucv::Gpu>,
    #[pyo3(get)]
    pub(crate) timings: Vec<(String, f64)>,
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
    /// As cv2.bilateralFilter, on an Image.
    #[pyo3(name = "bilateralFilter", signature = (src, d, sigmaColor, sigmaSpace, borderType=4))]
    #[allow(non_snake_case)]
    fn bilateral_filter(
        &mut self,
        src: &PyImage,
        d: i32,
        sigmaColor: f64,
        sigmaSpace: f64,
        borderType: i32,
    ) -> PyResult<PyImage> {
        let op = bilateral_op(d, sigmaColor, sigmaSpace, borderType)?;
        self.chain(src, None, op)
    }

    /// As cv2.pyrUp (twice the size), on an Image.
    #[pyo3(name = "pyrUp")]
    fn pyr_up(&mut self, src: &PyImage) -> PyResult<PyImage> {
        self.chain(src, None, pyr_up_op(None))
    }

    /// As cv2.resize(src, dsize, interpolation), on an Image (dsize is (w, h)).
    #[pyo3(signature = (src, dsize, interpolation=1))]
    fn resize(
        &mut self,
        src: &PyImage,
        dsize: (u32, u32),
        interpolation: i32,
    ) -> PyResult<PyImage> {
        let op = resize_op(dsize, resize_interp(interpolation)?);
        self.chain(src, None, op)
    }

    /// As cv2.warpAffine, on an Image.
    #[pyo3(name = "warpAffine", signature = (src, M, dsize, flags=1, borderMode=0, borderValue=0.0))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn warp_affine(
        &mut self,
        src: &PyImage,
        M: [[f64; 3]; 2],
        dsize: (u32, u32),
        flags: i32,
        borderMode: i32,
        borderValue: f64,
    ) -> PyResult<PyImage> {
        let op = warp_affine_op(M, dsize, flags, borderMode, borderValue)?;
        self.chain(src, None, op)
    }
}
