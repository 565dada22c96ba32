//! Stereo: semi-global matching as cv2.StereoSGBM is used.

use crate::prelude::*;

/// Semi-global matching on census costs (`gpucv::stereo`): `StereoSGM(minDisparity=0,
/// numDisparities=128, P1=10, P2=120, paths=8, censusSize=(9, 7), censusThreshold=2,
/// uniqueness=0.9, lrCheck=0.0, fillHoles=True)` and `compute(left, right)`, as
/// `cv2.StereoSGBM` is used. The defaults give a dense map (holes filled along rows);
/// `fillHoles=False, uniqueness=0.95, lrCheck=1.0` is the strict sparse output
/// (`StereoParams::sparse`), and `lrCheck=None` turns the left-right check off. Unlike
/// StereoSGBM's int16 disparities times 16, `compute` gives float32 pixels (sub-pixel), and
/// +inf where no disparity is valid.
#[pyclass(frozen, name = "StereoSGM")]
pub(crate) struct PyStereo {
    pub(crate) params: gpucv::stereo::StereoParams,
}

#[pymethods]
impl PyStereo {
    #[new]
    #[pyo3(signature = (minDisparity=0, numDisparities=128, P1=10, P2=120, paths=8, censusSize=(9, 7), censusThreshold=2, uniqueness=0.9, lrCheck=Some(0.0), fillHoles=true))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        minDisparity: i32,
        numDisparities: u32,
        P1: u32,
        P2: u32,
        paths: u32,
        censusSize: (u32, u32),
        censusThreshold: u32,
        uniqueness: f32,
        lrCheck: Option<f32>,
        fillHoles: bool,
    ) -> Self {
        PyStereo {
            params: gpucv::stereo::StereoParams {
                min_disparity: minDisparity,
                num_disparities: numDisparities,
                census: gpucv::stereo::Census {
                    threshold: censusThreshold,
                    ..gpucv::stereo::Census::new(censusSize.0, censusSize.1)
                },
                paths,
                p1: P1,
                p2: P2,
                uniqueness,
                lr_check: lrCheck,
                fill_holes: fillHoles,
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

/// gpucv's depth from disparity, `Z = focal * baseline / (d + doffs)` per pixel (float32, in
/// the baseline's unit; +inf where the disparity is invalid or `d + doffs <= 0`), as
/// cv2.reprojectImageTo3D's Z for a rectified pair. doffs is the principal points' x
/// difference (Middlebury's calib.txt).
#[pyfunction]
#[pyo3(name = "disparityToDepth", signature = (disparity, focal, baseline, doffs=0.0))]
pub(crate) fn disparity_to_depth<'py>(
    py: Python<'py>,
    disparity: &Bound<'py, PyAny>,
    focal: f64,
    baseline: f64,
    doffs: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let d = grey_input(host_pixels(disparity)?, "disparityToDepth")?;
    let calib = gpucv::stereo::Calibration {
        focal,
        baseline,
        doffs,
    };
    apply_pixels(py, d, Some(false), move |rec, img| match img {
        Planes::Gray(g) => Ok(Planes::Gray(rec.disparity_to_depth(&g, &calib)?)),
        Planes::Rgba(_) => unreachable!("checked grey"),
    })
}
