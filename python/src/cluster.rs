//! Clustering: kmeans, and setRNGSeed for the generator it draws from.

use std::sync::Mutex;

use crate::prelude::*;
use gpucv::cluster::{KMeans, KMeansInit};

/// The state of the generator k-means draws from (cv2's `theRNG()`; OpenCV's default state).
static RNG_STATE: Mutex<u64> = Mutex::new(0xffff_ffff);

/// cv2.setRNGSeed(seed): the state k-means draws its initial centres from (0 is OpenCV's
/// default state); later calls continue the stream, as cv2's.
#[pyfunction]
#[pyo3(name = "setRNGSeed")]
pub(crate) fn set_rng_seed(seed: i64) {
    let s = seed as u32 as u64;
    *RNG_STATE.lock().unwrap_or_else(|e| e.into_inner()) = if s == 0 { 0xffff_ffff } else { s };
}

/// cv2.kmeans(data, K, bestLabels, criteria, attempts, flags, centers=None): float32 samples
/// (N x D, D up to what k x (D + 1) <= 327 allows, or N values), criteria as cv2's
/// (type, max_iter, epsilon) tuple, flags KMEANS_RANDOM_CENTERS (0) or KMEANS_PP_CENTERS (2);
/// returns (compactness, labels N x 1 int32, centers K x D float32), cv2's for the same
/// generator state (cv2.setRNGSeed / gpucv.setRNGSeed).
#[pyfunction]
#[pyo3(name = "kmeans", signature = (data, K, bestLabels, criteria, attempts, flags, centers=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn kmeans<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    K: i64,
    bestLabels: Option<&Bound<'py, PyAny>>,
    criteria: (i32, i64, f64),
    attempts: i64,
    flags: i32,
    centers: Option<&Bound<'py, PyAny>>,
) -> PyResult<(f64, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = centers;
    if bestLabels.is_some_and(|b| !b.is_none()) || flags & 1 != 0 {
        return Err(PyValueError::new_err(
            "kmeans: gpucv takes no initial labels (bestLabels None, no KMEANS_USE_INITIAL_LABELS)",
        ));
    }
    let init = match flags {
        0 => KMeansInit::Random,
        2 => KMeansInit::PlusPlus,
        _ => {
            return Err(PyValueError::new_err(format!(
                "kmeans: flags {flags} are not KMEANS_RANDOM_CENTERS (0) or KMEANS_PP_CENTERS (2)"
            )))
        }
    };
    let arr = data
        .extract::<PyReadonlyArrayDyn<'_, f32>>()
        .map_err(|_| PyTypeError::new_err("kmeans: the data are a float32 array (N x D or N)"))?;
    let shape = arr.shape().to_vec();
    let dims = match shape.as_slice() {
        [_] => 1,
        [_, d] => *d,
        _ => {
            return Err(PyValueError::new_err(format!(
                "kmeans: the data are N x D or N values, got shape {shape:?}"
            )))
        }
    };
    let values: Vec<f32> = arr.as_array().iter().copied().collect();
    let (kind, max_iter, eps) = criteria;
    let k = u32::try_from(K).map_err(|_| PyValueError::new_err(format!("kmeans: K {K}")))?;
    let mut state = RNG_STATE.lock().unwrap_or_else(|e| e.into_inner());
    let params = KMeans {
        k,
        max_iter: (kind & 1 != 0).then_some(max_iter.clamp(0, 1000) as u32),
        epsilon: (kind & 2 != 0).then_some(eps),
        attempts: attempts.clamp(1, 1000) as u32,
        init,
        seed: *state,
    };
    let gpu = default_gpu()?;
    let found = py
        .detach(|| gpu.kmeans(&values, dims, &params))
        .map_err(py_err)?;
    *state = found.rng_state;
    let n = found.labels.len();
    let labels: Vec<i32> = found.labels.iter().map(|&l| l as i32).collect();
    let labels = PyArray1::from_vec(py, labels)
        .reshape(vec![n, 1])?
        .into_any();
    let centres = PyArray1::from_vec(py, found.centres)
        .reshape(vec![k as usize, dims])?
        .into_any();
    Ok((found.compactness, labels, centres))
}

fn components_of(
    py: Python<'_>,
    image: &Bound<'_, PyAny>,
    connectivity: u32,
    ltype: i32,
    what: &str,
) -> PyResult<(gpucv::cluster::Components, u32, u32)> {
    if ltype != 4 {
        return Err(PyValueError::new_err(format!(
            "{what}: ltype {ltype} is not CV_32S (4)"
        )));
    }
    let px = grey_input(host_pixels(image)?, what)?;
    let gpu = default_gpu()?;
    let found = py
        .detach(|| {
            let img = GpuImage::<Gray>::from_slice(&gpu, px.width, px.height, &px.data)?;
            gpu.connected_components(&img, connectivity)
        })
        .map_err(py_err)?;
    Ok((found, px.width, px.height))
}

fn label_map<'py>(
    py: Python<'py>,
    found: &gpucv::cluster::Components,
    w: u32,
    h: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let labels: Vec<i32> = found.labels.iter().map(|&l| l as i32).collect();
    Ok(PyArray1::from_vec(py, labels)
        .reshape(vec![h as usize, w as usize])?
        .into_any())
}

/// cv2.connectedComponents(image, labels=None, connectivity=8, ltype=CV_32S): (n, labels),
/// the same components as cv2's, numbered in the raster order of their first pixel.
#[pyfunction]
#[pyo3(name = "connectedComponents", signature = (image, labels=None, connectivity=8, ltype=4))]
pub(crate) fn connected_components<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    labels: Option<&Bound<'py, PyAny>>,
    connectivity: u32,
    ltype: i32,
) -> PyResult<(u32, Bound<'py, PyAny>)> {
    let _ = labels;
    let (found, w, h) = components_of(py, image, connectivity, ltype, "connectedComponents")?;
    Ok((found.count, label_map(py, &found, w, h)?))
}

/// cv2.connectedComponentsWithStats(image, labels=None, stats=None, centroids=None,
/// connectivity=8, ltype=CV_32S): (n, labels, stats n x 5 int32, centroids n x 2 float64),
/// cv2's up to the order of the labels.
#[pyfunction]
#[pyo3(name = "connectedComponentsWithStats", signature = (image, labels=None, stats=None, centroids=None, connectivity=8, ltype=4))]
#[allow(clippy::type_complexity)]
pub(crate) fn connected_components_with_stats<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    labels: Option<&Bound<'py, PyAny>>,
    stats: Option<&Bound<'py, PyAny>>,
    centroids: Option<&Bound<'py, PyAny>>,
    connectivity: u32,
    ltype: i32,
) -> PyResult<(u32, Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = (labels, stats, centroids);
    let (found, w, h) = components_of(
        py,
        image,
        connectivity,
        ltype,
        "connectedComponentsWithStats",
    )?;
    let n = found.count as usize;
    let st: Vec<i32> = found
        .stats
        .iter()
        .flat_map(|s| [s.left, s.top, s.width, s.height, s.area])
        .collect();
    let ce: Vec<f64> = found.centroids.iter().flatten().copied().collect();
    Ok((
        found.count,
        label_map(py, &found, w, h)?,
        PyArray1::from_vec(py, st).reshape(vec![n, 5])?.into_any(),
        PyArray1::from_vec(py, ce).reshape(vec![n, 2])?.into_any(),
    ))
}

/// cv2.pyrMeanShiftFiltering(src, sp, sr, dst=None, maxLevel=1, termcrit=(MAX_ITER + EPS, 5,
/// 1)) on a uint8 HxWx3 image: bit-exact to cv2's.
#[pyfunction]
#[pyo3(name = "pyrMeanShiftFiltering", signature = (src, sp, sr, dst=None, maxLevel=1, termcrit=None))]
#[allow(non_snake_case)]
pub(crate) fn pyr_mean_shift_filtering<'py>(
    py: Python<'py>,
    src: &Bound<'py, PyAny>,
    sp: f64,
    sr: f64,
    dst: Option<&Bound<'py, PyAny>>,
    maxLevel: i64,
    termcrit: Option<(i32, i64, f64)>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = dst;
    let px = host_pixels(src)?;
    if !px.eight_bit || px.channels != 3 {
        return Err(PyValueError::new_err(
            "pyrMeanShiftFiltering: the source is a uint8 HxWx3 image (as cv2's)",
        ));
    }
    let (kind, max_iter, eps) = termcrit.unwrap_or((3, 5, 1.0));
    let params = gpucv::cluster::MeanShift {
        sp,
        sr,
        max_level: u32::try_from(maxLevel).unwrap_or(u32::MAX),
        max_iter: (kind & 1 != 0).then_some(max_iter.clamp(1, 100) as u32),
        epsilon: (kind & 2 != 0).then_some(eps),
    };
    let (w, h) = (px.width, px.height);
    let packed = packed8(&px);
    let gpu = default_gpu()?;
    let out = py
        .detach(|| {
            let img = GpuImage::<Rgba8>::from_slice(&gpu, w, h, &packed)?;
            let mut rec = gpu.recorder();
            let out = rec.mean_shift(&img, &params)?;
            rec.submit()?;
            out.download(&gpu)
        })
        .map_err(py_err)?;
    // The channels in the order they came.
    let flat: Vec<u8> = out.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape(vec![h as usize, w as usize, 3])?
        .into_any())
}
