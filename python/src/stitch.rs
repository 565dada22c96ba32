//! Panoramas as `cv2.Stitcher` makes them: `Stitcher_create(mode)` and `stitch(images)`
//! returning `(status, pano)`.

use crate::features::{PyOrb, PySift};
use crate::prelude::*;
use gpucv::stitch::{Blend, Stitch, Warp};

/// cv2.Stitcher's status codes.
const OK: i32 = 0;
const ERR_NEED_MORE_IMGS: i32 = 1;

/// Stitching on the GPU with gpucv's pipeline (SIFT, ratio test, RANSAC homographies, a
/// spanning tree from a reference view, OpenCV's gain compensation, multi-band blending):
/// `stitch(images)` takes uint8 BGR (or grey) images and returns `(status, pano)`, `pano` BGR
/// uint8 with black where no view reaches, as cv2's. Status 1 (`ERR_NEED_MORE_IMGS`, with
/// `None`) where fewer than two images are given or some image overlaps none of the others.
/// Stitcher_PANORAMA draws the views on a sphere, as cv2's (the focal length and rotations
/// from the homographies and a bundle adjustment, without cv2's wave correction);
/// Stitcher_SCANS on the reference view's plane (cv2 fits affine transforms there). Settings as
/// cv2's where cv2 takes plain values (`setPanoConfidenceThresh`, `setWaveCorrection`,
/// `setFeaturesFinder` with gpucv's SIFT or ORB); by name where cv2 takes objects
/// (`setWarper("cylindrical")`, `setBlender("feather")`, `setExposureCompensation(False)`).
#[pyclass(frozen, name = "Stitcher")]
pub(crate) struct PyStitcher {
    params: std::sync::Mutex<Stitch>,
}

/// cv2.Stitcher_create(mode=Stitcher_PANORAMA): a spherical panorama, or a planar one for
/// Stitcher_SCANS.
#[pyfunction]
#[pyo3(name = "Stitcher_create", signature = (mode=0))]
pub(crate) fn stitcher_create(mode: i32) -> PyResult<PyStitcher> {
    if !(0..=1).contains(&mode) {
        return Err(PyValueError::new_err(format!(
            "Stitcher_create: mode {mode} is not Stitcher_PANORAMA (0) or Stitcher_SCANS (1)"
        )));
    }
    Ok(PyStitcher {
        params: std::sync::Mutex::new(Stitch {
            warp: if mode == 0 { Warp::Sphere } else { Warp::Plane },
            ..Stitch::default()
        }),
    })
}

impl PyStitcher {
    fn settings(&self) -> Stitch {
        *self.params.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn update(&self, f: impl FnOnce(&mut Stitch)) {
        f(&mut self.params.lock().unwrap_or_else(|e| e.into_inner()));
    }
}

#[pymethods]
impl PyStitcher {
    /// cv2.Stitcher.setWaveCorrection: straighten the horizon of a spherical panorama (on by
    /// default, as cv2's).
    #[pyo3(name = "setWaveCorrection")]
    fn set_wave_correction(&self, flag: bool) {
        self.update(|p| p.wave_correct = flag);
    }

    /// cv2.Stitcher.waveCorrection: whether the horizon is straightened.
    #[pyo3(name = "waveCorrection")]
    fn wave_correction(&self) -> bool {
        self.settings().wave_correct
    }

    /// cv2.Stitcher.setPanoConfidenceThresh: two views are related only where their RANSAC
    /// inliers exceed this times 8 + 0.3 matches (cv2's pair confidence; 1 by default).
    #[pyo3(name = "setPanoConfidenceThresh")]
    fn set_pano_confidence_thresh(&self, conf_thresh: f64) -> PyResult<()> {
        if !(conf_thresh.is_finite() && conf_thresh >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "Stitcher.setPanoConfidenceThresh: the threshold must be 0 or more, got {conf_thresh}"
            )));
        }
        self.update(|p| p.confidence = conf_thresh);
        Ok(())
    }

    /// cv2.Stitcher.panoConfidenceThresh: the pair confidence threshold.
    #[pyo3(name = "panoConfidenceThresh")]
    fn pano_confidence_thresh(&self) -> f64 {
        self.settings().confidence
    }

    /// cv2.Stitcher.setFeaturesFinder: the detector, gpucv's `SIFT_create(...)` (the default)
    /// or `ORB_create(...)`, with its parameters.
    #[pyo3(name = "setFeaturesFinder")]
    fn set_features_finder(&self, features_finder: &Bound<'_, PyAny>) -> PyResult<()> {
        let detector = if let Ok(s) = features_finder.cast::<PySift>() {
            gpucv::features::Detector::Sift(s.get().params)
        } else if let Ok(o) = features_finder.cast::<PyOrb>() {
            gpucv::features::Detector::Orb(o.get().params)
        } else {
            return Err(PyTypeError::new_err(
                "Stitcher.setFeaturesFinder: takes gpucv.SIFT_create(...) or gpucv.ORB_create(...)",
            ));
        };
        self.update(|p| p.relate.detector = detector);
        Ok(())
    }

    /// As cv2.Stitcher.setWarper, by name (gpucv's own form: cv2 takes a warper object):
    /// "plane", "cylindrical" or "spherical".
    #[pyo3(name = "setWarper")]
    fn set_warper(&self, warper: &str) -> PyResult<()> {
        let warp = Warp::parse(warper).ok_or_else(|| {
            PyValueError::new_err(format!(
                "Stitcher.setWarper: unknown warper {warper:?}: use plane, cylindrical or spherical"
            ))
        })?;
        self.update(|p| p.warp = warp);
        Ok(())
    }

    /// The surface's name: "plane", "cylindrical" or "spherical".
    fn warper(&self) -> &'static str {
        match self.settings().warp {
            Warp::Plane => "plane",
            Warp::Cylinder => "cylindrical",
            Warp::Sphere => "spherical",
        }
    }

    /// As cv2.Stitcher.setBlender, by name (gpucv's own form: cv2 takes a blender object):
    /// "multiband" with `num_bands` pyramid levels (1 to 10; cv2's MultiBandBlender has 5) or
    /// "feather".
    #[pyo3(name = "setBlender", signature = (blender, num_bands=5))]
    fn set_blender(&self, blender: &str, num_bands: u32) -> PyResult<()> {
        let blend = match blender.to_ascii_lowercase().as_str() {
            "multiband" | "multi-band" => {
                if !(1..=10).contains(&num_bands) {
                    return Err(PyValueError::new_err(format!(
                        "Stitcher.setBlender: multi-band blending takes 1 to 10 bands, got {num_bands}"
                    )));
                }
                Blend::MultiBand { bands: num_bands }
            }
            "feather" => Blend::Feather,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "Stitcher.setBlender: unknown blender {blender:?}: use multiband or feather"
                )))
            }
        };
        self.update(|p| p.blend = blend);
        Ok(())
    }

    /// gpucv's own (cv2 takes a compensator object): whether views get OpenCV's gain
    /// compensation (on by default).
    #[pyo3(name = "setExposureCompensation")]
    fn set_exposure_compensation(&self, flag: bool) {
        self.update(|p| p.exposure = flag);
    }

    /// Whether views get gain compensation.
    #[pyo3(name = "exposureCompensation")]
    fn exposure_compensation(&self) -> bool {
        self.settings().exposure
    }

    /// cv2.Stitcher.create, the same as Stitcher_create.
    #[staticmethod]
    #[pyo3(signature = (mode=0))]
    fn create(mode: i32) -> PyResult<PyStitcher> {
        stitcher_create(mode)
    }

    /// (status, panorama): 0 and the BGR uint8 panorama, or 1 and None.
    #[pyo3(signature = (images, masks=None))]
    fn stitch<'py>(
        &self,
        py: Python<'py>,
        images: Vec<Bound<'py, PyAny>>,
        masks: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(i32, Option<Bound<'py, PyAny>>)> {
        if masks.is_some_and(|m| !m.is_none()) {
            return Err(PyValueError::new_err(
                "Stitcher.stitch: gpucv takes no masks",
            ));
        }
        if images.len() < 2 {
            return Ok((ERR_NEED_MORE_IMGS, None));
        }
        let mut views = Vec::with_capacity(images.len());
        for (i, img) in images.iter().enumerate() {
            let px = host_pixels(img)?;
            if !px.eight_bit {
                return Err(PyTypeError::new_err(format!(
                    "Stitcher.stitch: image {i} must be uint8, as cv2's"
                )));
            }
            let rgba: Vec<[f32; 4]> = match px.channels {
                1 => px.data.iter().map(|&v| [v, v, v, 255.0]).collect(),
                c => px
                    .data
                    .chunks(c)
                    .map(|p| [p[2], p[1], p[0], 255.0])
                    .collect(),
            };
            views.push((px.width, px.height, rgba));
        }
        let gpu = default_gpu()?;
        let params = self.settings();
        let result = py.detach(move || -> gpucv::Result<(u32, u32, Vec<[u8; 4]>)> {
            let uploaded = views
                .iter()
                .map(|(w, h, px)| GpuImage::<Rgba>::from_slice(&gpu, *w, *h, px))
                .collect::<gpucv::Result<Vec<_>>>()?;
            let pano = gpu.stitch(&uploaded, &params)?;
            let px = pano.image.download(&gpu)?;
            let bytes = px
                .iter()
                .map(|p| p.map(|v| v.round_ties_even().clamp(0.0, 255.0) as u8))
                .collect();
            Ok((pano.image.width(), pano.image.height(), bytes))
        });
        match result {
            Ok((w, h, px)) => Ok((OK, Some(bgr8_array(py, w, h, &px)?))),
            Err(gpucv::Error::NoOverlap { .. }) => Ok((ERR_NEED_MORE_IMGS, None)),
            Err(e) => Err(py_err(e)),
        }
    }
}
