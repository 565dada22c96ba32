//! Template matching and corners: matchTemplate, goodFeaturesToTrack, cornerMinEigenVal,
//! cornerHarris.

use crate::prelude::*;

/// cv2.matchTemplate(image, templ, method): TM_SQDIFF (0), TM_CCORR_NORMED (3) or
/// TM_CCOEFF_NORMED (5), on grey images; a float32 (H-h+1) x (W-w+1) map.
#[pyfunction]
#[pyo3(name = "matchTemplate", signature = (image, templ, method, result=None, mask=None))]
pub(crate) fn match_template<'py>(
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

/// cv2.goodFeaturesToTrack(image, maxCorners, qualityLevel, minDistance, blockSize=3,
/// useHarrisDetector=False, k=0.04): the corners as an N x 1 x 2 float32 array, strongest
/// first (maxCorners 0: all).
#[pyfunction]
#[pyo3(name = "goodFeaturesToTrack", signature = (image, maxCorners, qualityLevel, minDistance, corners=None, mask=None, blockSize=3, useHarrisDetector=false, k=0.04))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn good_features_to_track<'py>(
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

/// cv2.cornerMinEigenVal(src, blockSize, ksize=3) and, with `harris_k`, cv2.cornerHarris: a
/// grey image's float32 response (Sobel aperture 3, reflect-101 borders).
pub(crate) fn corner_response<'py>(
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
pub(crate) fn corner_min_eigen_val<'py>(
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
pub(crate) fn corner_harris<'py>(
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

/// A keypoint, as `cv2.KeyPoint`: `pt` (x, y), `size`, `angle` (degrees), `response`,
/// `octave` (packed as OpenCV packs it) and `class_id` (-1).
#[pyclass(frozen, name = "KeyPoint")]
pub(crate) struct PyKeyPoint {
    #[pyo3(get)]
    pt: (f32, f32),
    #[pyo3(get)]
    size: f32,
    #[pyo3(get)]
    angle: f32,
    #[pyo3(get)]
    response: f32,
    #[pyo3(get)]
    octave: i32,
    #[pyo3(get)]
    class_id: i32,
}

#[pymethods]
impl PyKeyPoint {
    fn __repr__(&self) -> String {
        format!(
            "KeyPoint(pt=({}, {}), size={}, angle={}, response={}, octave={})",
            self.pt.0, self.pt.1, self.size, self.angle, self.response, self.octave
        )
    }
}

/// SIFT on the GPU with cv2.SIFT's semantics, made by `SIFT_create` (or `SIFT.create`):
/// `detect(image, mask=None)`, `compute(image, keypoints)` (the descriptors of given
/// keypoints, cv2's or gpucv's, from any detector), `detectAndCompute(image, mask)` gives
/// (keypoints, float32 N x 128 descriptors, None where none were found). `image` is uint8, grey or BGR (converted as
/// cvtColor's BGR2GRAY); `mask` a uint8 array of the image's size.
#[pyclass(frozen, name = "SIFT")]
pub(crate) struct PySift {
    pub(crate) params: gpucv::features::Sift,
}

/// cv2.SIFT_create(nfeatures=0, nOctaveLayers=3, contrastThreshold=0.04, edgeThreshold=10,
/// sigma=1.6); `rootSIFT=True` (not in cv2) gives RootSIFT descriptors.
#[pyfunction]
#[pyo3(name = "SIFT_create", signature = (nfeatures=0, nOctaveLayers=3, contrastThreshold=0.04, edgeThreshold=10.0, sigma=1.6, rootSIFT=false))]
#[allow(non_snake_case)]
pub(crate) fn sift_create(
    nfeatures: i64,
    nOctaveLayers: i64,
    contrastThreshold: f64,
    edgeThreshold: f64,
    sigma: f64,
    rootSIFT: bool,
) -> PyResult<PySift> {
    if nfeatures < 0 {
        return Err(PyValueError::new_err(format!(
            "SIFT_create: nfeatures must be >= 0, got {nfeatures}"
        )));
    }
    let layers = u32::try_from(nOctaveLayers).map_err(|_| {
        PyValueError::new_err(format!(
            "SIFT_create: nOctaveLayers must be 1 to {}, got {nOctaveLayers}",
            gpucv::features::MAX_LAYERS
        ))
    })?;
    Ok(PySift {
        params: gpucv::features::Sift {
            nfeatures: nfeatures as usize,
            n_octave_layers: layers,
            contrast_threshold: contrastThreshold as f32,
            edge_threshold: edgeThreshold as f32,
            sigma: sigma as f32,
            root_sift: rootSIFT,
        },
    })
}

/// A uint8 grey or BGR image as grey levels (BGR2GRAY as cvtColor), with its size.
fn detector_input(image: &Bound<'_, PyAny>, what: &str) -> PyResult<(u32, u32, Vec<f32>)> {
    let px = host_pixels(image)?;
    if !px.eight_bit {
        return Err(PyTypeError::new_err(format!(
            "{what}: the image must be uint8, as cv2.{what} takes it"
        )));
    }
    let grey: Vec<f32> = match px.channels {
        1 => px.data.to_vec(),
        c => px
            .data
            .chunks(c)
            .map(|p| f32::from(Luma::Rec601.gray8(p[2] as u8, p[1] as u8, p[0] as u8)))
            .collect(),
    };
    Ok((px.width, px.height, grey))
}

/// A detector's mask: None, or a uint8 array of the image's height x width.
fn detector_mask(
    mask: Option<&Bound<'_, PyAny>>,
    (w, h): (u32, u32),
    what: &str,
) -> PyResult<Option<Vec<u8>>> {
    let Some(m) = mask.filter(|m| !m.is_none()) else {
        return Ok(None);
    };
    let a: PyReadonlyArrayDyn<'_, u8> = m
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: the mask is a uint8 array")))?;
    if a.shape() != [h as usize, w as usize] {
        return Err(PyValueError::new_err(format!(
            "{what}: the mask has shape {:?}, the image is {h}x{w}",
            a.shape(),
        )));
    }
    Ok(Some(a.as_array().iter().copied().collect()))
}

impl PySift {
    fn run(
        &self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<gpucv::features::SiftFeatures> {
        let (w, h, grey) = detector_input(image, "SIFT")?;
        let mask = detector_mask(mask, (w, h), "SIFT")?;
        let gpu = default_gpu()?;
        let params = self.params;
        py.detach(move || {
            let img = GpuImage::<Gray>::from_slice(&gpu, w, h, &grey)?;
            match &mask {
                Some(m) => gpu.sift_masked(&img, &params, m),
                None => gpu.sift(&img, &params),
            }
        })
        .map_err(py_err)
    }
}

fn keypoints_of(f: &gpucv::features::SiftFeatures) -> Vec<PyKeyPoint> {
    py_keypoints(&f.keypoints)
}

/// (keypoints, descriptors) as cv2's detectAndCompute returns them: an `n x width` array, or
/// None when there are no keypoints.
fn with_descriptors<'py, T: numpy::Element>(
    py: Python<'py>,
    keypoints: &[gpucv::features::KeyPoint],
    descriptors: Vec<T>,
    width: usize,
) -> PyResult<(Vec<PyKeyPoint>, Option<Bound<'py, PyAny>>)> {
    let kps = py_keypoints(keypoints);
    if kps.is_empty() {
        return Ok((kps, None));
    }
    let desc = PyArray1::from_vec(py, descriptors)
        .reshape(vec![kps.len(), width])?
        .into_any();
    Ok((kps, Some(desc)))
}

fn py_keypoints(kps: &[gpucv::features::KeyPoint]) -> Vec<PyKeyPoint> {
    kps.iter()
        .map(|k| PyKeyPoint {
            pt: (k.x, k.y),
            size: k.size,
            angle: k.angle,
            response: k.response,
            octave: k.octave,
            class_id: -1,
        })
        .collect()
}

#[pymethods]
impl PySift {
    /// cv2.SIFT.create, the same as SIFT_create.
    #[staticmethod]
    #[pyo3(signature = (nfeatures=0, nOctaveLayers=3, contrastThreshold=0.04, edgeThreshold=10.0, sigma=1.6, rootSIFT=false))]
    #[allow(non_snake_case)]
    fn create(
        nfeatures: i64,
        nOctaveLayers: i64,
        contrastThreshold: f64,
        edgeThreshold: f64,
        sigma: f64,
        rootSIFT: bool,
    ) -> PyResult<PySift> {
        sift_create(
            nfeatures,
            nOctaveLayers,
            contrastThreshold,
            edgeThreshold,
            sigma,
            rootSIFT,
        )
    }

    /// The keypoints, a tuple of KeyPoint sorted by position.
    #[pyo3(signature = (image, mask=None))]
    fn detect(
        &self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PyKeyPoint>> {
        Ok(keypoints_of(&self.run(py, image, mask)?))
    }

    /// (keypoints, descriptors): descriptors float32, a row of 128 per keypoint, or None
    /// when there are no keypoints (as cv2).
    #[pyo3(signature = (image, mask=None))]
    #[allow(non_snake_case)]
    fn detectAndCompute<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Vec<PyKeyPoint>, Option<Bound<'py, PyAny>>)> {
        let f = self.run(py, image, mask)?;
        with_descriptors(py, &f.keypoints, f.descriptors, gpucv::features::SIFT_DIMS)
    }

    /// (keypoints, descriptors) as cv2.SIFT.compute: the descriptors of the given keypoints
    /// (cv2.KeyPoint or gpucv.KeyPoint, from any detector: each described at its position,
    /// size and angle in the Gaussian image its packed octave names, as OpenCV unpacks it),
    /// a row each in their order; the keypoints come back as gpucv.KeyPoint. `descriptors`
    /// (cv2's output argument) must be None.
    #[pyo3(signature = (image, keypoints, descriptors=None))]
    fn compute<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        keypoints: Vec<Bound<'py, PyAny>>,
        descriptors: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Vec<PyKeyPoint>, Option<Bound<'py, PyAny>>)> {
        if descriptors.is_some_and(|d| !d.is_none()) {
            return Err(PyValueError::new_err(
                "SIFT.compute: gpucv returns new descriptors; pass None (or nothing)",
            ));
        }
        let (w, h, grey) = detector_input(image, "SIFT")?;
        let mut kps = Vec::with_capacity(keypoints.len());
        for (i, k) in keypoints.iter().enumerate() {
            let field = |name: &str| {
                k.getattr(name).map_err(|_| {
                    PyTypeError::new_err(format!(
                        "SIFT.compute: keypoint {i} is not a KeyPoint (it has no {name})"
                    ))
                })
            };
            let (x, y): (f32, f32) = field("pt")?.extract()?;
            kps.push(gpucv::features::KeyPoint {
                x,
                y,
                size: field("size")?.extract()?,
                angle: field("angle")?.extract()?,
                response: field("response")?.extract()?,
                octave: field("octave")?.extract()?,
            });
        }
        let gpu = default_gpu()?;
        let params = self.params;
        let kp = kps.clone();
        let descriptors = py
            .detach(move || {
                let img = GpuImage::<Gray>::from_slice(&gpu, w, h, &grey)?;
                gpu.sift_compute(&img, &kp, &params)
            })
            .map_err(py_err)?;
        with_descriptors(py, &kps, descriptors, gpucv::features::SIFT_DIMS)
    }

    /// Floats per descriptor: 128.
    #[allow(non_snake_case)]
    fn descriptorSize(&self) -> usize {
        gpucv::features::SIFT_DIMS
    }

    fn __repr__(&self) -> String {
        format!("SIFT({:?})", self.params)
    }
}

/// ORB on the GPU, made by `ORB_create` (or `ORB.create`): cv2.ORB's keypoints (FAST-9,
/// Harris ranking, the same pyramid and per-level shares), `detect(image, mask=None)` and
/// `detectAndCompute(image, mask)` giving uint8 N x 32 descriptors. The descriptors sample
/// gpucv's own pattern, so match them with gpucv's (NORM_HAMMING), not with cv2's. `mask`:
/// a uint8 array of the image's size, as cv2's (resized per level as cv2 resizes it).
#[pyclass(frozen, name = "ORB")]
pub(crate) struct PyOrb {
    pub(crate) params: gpucv::features::Orb,
}

/// cv2.ORB_create(nfeatures=500, scaleFactor=1.2, nlevels=8, edgeThreshold=31, firstLevel=0,
/// WTA_K=2, scoreType=HARRIS_SCORE, patchSize=31, fastThreshold=20): the other values of
/// firstLevel, WTA_K, scoreType and patchSize are refused.
#[pyfunction]
#[pyo3(name = "ORB_create", signature = (nfeatures=500, scaleFactor=1.2, nlevels=8, edgeThreshold=31, firstLevel=0, WTA_K=2, scoreType=0, patchSize=31, fastThreshold=20))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn orb_create(
    nfeatures: i64,
    scaleFactor: f64,
    nlevels: i64,
    edgeThreshold: i64,
    firstLevel: i64,
    WTA_K: i64,
    scoreType: i64,
    patchSize: i64,
    fastThreshold: i64,
) -> PyResult<PyOrb> {
    if firstLevel != 0 || WTA_K != 2 || scoreType != 0 || patchSize != 31 {
        return Err(PyValueError::new_err(
            "ORB_create: gpucv takes firstLevel=0, WTA_K=2, scoreType=ORB_HARRIS_SCORE and patchSize=31",
        ));
    }
    let count = |v: i64, what: &str| {
        u32::try_from(v)
            .map_err(|_| PyValueError::new_err(format!("ORB_create: {what} must be >= 0, got {v}")))
    };
    Ok(PyOrb {
        params: gpucv::features::Orb {
            nfeatures: count(nfeatures, "nfeatures")? as usize,
            scale_factor: scaleFactor as f32,
            nlevels: count(nlevels, "nlevels")?,
            edge_threshold: count(edgeThreshold, "edgeThreshold")?,
            fast_threshold: count(fastThreshold, "fastThreshold")?,
        },
    })
}

impl PyOrb {
    fn run(
        &self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<gpucv::features::OrbFeatures> {
        let (w, h, grey) = detector_input(image, "ORB")?;
        let mask = detector_mask(mask, (w, h), "ORB")?;
        let gpu = default_gpu()?;
        let params = self.params;
        py.detach(move || {
            let img = GpuImage::<Gray>::from_slice(&gpu, w, h, &grey)?;
            match &mask {
                Some(m) => gpu.orb_masked(&img, &params, m),
                None => gpu.orb(&img, &params),
            }
        })
        .map_err(py_err)
    }
}

#[pymethods]
impl PyOrb {
    /// cv2.ORB.create, the same as ORB_create.
    #[staticmethod]
    #[pyo3(signature = (nfeatures=500, scaleFactor=1.2, nlevels=8, edgeThreshold=31, firstLevel=0, WTA_K=2, scoreType=0, patchSize=31, fastThreshold=20))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn create(
        nfeatures: i64,
        scaleFactor: f64,
        nlevels: i64,
        edgeThreshold: i64,
        firstLevel: i64,
        WTA_K: i64,
        scoreType: i64,
        patchSize: i64,
        fastThreshold: i64,
    ) -> PyResult<PyOrb> {
        orb_create(
            nfeatures,
            scaleFactor,
            nlevels,
            edgeThreshold,
            firstLevel,
            WTA_K,
            scoreType,
            patchSize,
            fastThreshold,
        )
    }

    /// The keypoints, a list of KeyPoint (octave: the pyramid level).
    #[pyo3(signature = (image, mask=None))]
    fn detect(
        &self,
        py: Python<'_>,
        image: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PyKeyPoint>> {
        Ok(py_keypoints(&self.run(py, image, mask)?.keypoints))
    }

    /// (keypoints, descriptors): uint8, 32 bytes a keypoint, or None without keypoints.
    #[pyo3(signature = (image, mask=None))]
    #[allow(non_snake_case)]
    fn detectAndCompute<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Vec<PyKeyPoint>, Option<Bound<'py, PyAny>>)> {
        let f = self.run(py, image, mask)?;
        with_descriptors(py, &f.keypoints, f.descriptors, gpucv::features::ORB_BYTES)
    }

    /// Bytes per descriptor: 32.
    #[allow(non_snake_case)]
    fn descriptorSize(&self) -> usize {
        gpucv::features::ORB_BYTES
    }
}
