//! PCA: PCACompute, PCACompute2, PCAProject, PCABackProject (cv2's names and shapes; the
//! products run on the GPU in float32).

use crate::prelude::*;
use gpucv::pca::{Keep, Pca};

/// A 2-D array of numbers (any numeric dtype) as float32 rows, its shape, and whether it
/// was float64 (results then come back as float64, as cv2's do).
fn rows(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, usize, Vec<f32>, bool)> {
    let wide = obj
        .getattr("dtype")
        .and_then(|d| d.getattr("name"))
        .is_ok_and(|n| n.extract::<String>().is_ok_and(|n| n == "float64"));
    let (shape, v) = floats(obj, what)?;
    match shape.as_slice() {
        [n, d] if *n > 0 && *d > 0 => Ok((*n, *d, v.iter().map(|&x| x as f32).collect(), wide)),
        _ => Err(PyValueError::new_err(format!(
            "{what}: expected a non-empty 2-D array (a sample a row), got shape {shape:?}"
        ))),
    }
}

/// A result as an R x C array of float32, or float64 where the input was.
fn array<'py>(
    py: Python<'py>,
    v: Vec<f32>,
    r: usize,
    c: usize,
    wide: bool,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(if wide {
        let v: Vec<f64> = v.into_iter().map(f64::from).collect();
        PyArray1::from_vec(py, v).reshape(vec![r, c])?.into_any()
    } else {
        PyArray1::from_vec(py, v).reshape(vec![r, c])?.into_any()
    })
}

/// cv2's `mean` argument: None or an empty array to compute it, else 1 x D values.
fn given_mean(
    mean: Option<&Bound<'_, PyAny>>,
    dims: usize,
    what: &str,
) -> PyResult<Option<Vec<f32>>> {
    let Some(m) = mean.filter(|m| !m.is_none()) else {
        return Ok(None);
    };
    let (_, v) = floats(m, what)?;
    if v.is_empty() {
        return Ok(None);
    }
    if v.len() != dims {
        return Err(PyValueError::new_err(format!(
            "{what}: the mean has {} values, the samples {dims}",
            v.len()
        )));
    }
    Ok(Some(v.iter().map(|&x| x as f32).collect()))
}

fn compute(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    mean: Option<&Bound<'_, PyAny>>,
    max_components: i64,
    retained_variance: Option<f64>,
    what: &str,
) -> PyResult<(Pca, bool)> {
    let (_, dims, values, wide) = rows(data, what)?;
    let mean = given_mean(mean, dims, what)?;
    let keep = match retained_variance {
        Some(v) => Keep::RetainedVariance(v),
        None => Keep::Max(max_components.clamp(0, i64::from(u32::MAX)) as u32),
    };
    let gpu = default_gpu()?;
    let pca = py
        .detach(|| gpu.pca(&values, dims, mean.as_deref(), keep))
        .map_err(py_err)?;
    Ok((pca, wide))
}

/// cv2.PCACompute(data, mean, eigenvectors=None, maxComponents=0) or with retainedVariance:
/// (mean 1 x D, eigenvectors K x D), samples as rows; `mean` None (or empty) to compute it.
#[pyfunction]
#[pyo3(name = "PCACompute", signature = (data, mean, eigenvectors=None, maxComponents=0, retainedVariance=None))]
#[allow(non_snake_case)]
pub(crate) fn pca_compute<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    mean: Option<&Bound<'py, PyAny>>,
    eigenvectors: Option<&Bound<'py, PyAny>>,
    maxComponents: i64,
    retainedVariance: Option<f64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = eigenvectors;
    let (pca, wide) = compute(
        py,
        data,
        mean,
        maxComponents,
        retainedVariance,
        "PCACompute",
    )?;
    let (k, d) = (pca.components(), pca.dims);
    Ok((
        array(py, pca.mean, 1, d, wide)?,
        array(py, pca.eigenvectors, k, d, wide)?,
    ))
}

/// cv2.PCACompute2: (mean 1 x D, eigenvectors K x D, eigenvalues K x 1).
#[pyfunction]
#[pyo3(name = "PCACompute2", signature = (data, mean, eigenvectors=None, eigenvalues=None, maxComponents=0, retainedVariance=None))]
#[allow(non_snake_case)]
pub(crate) fn pca_compute2<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    mean: Option<&Bound<'py, PyAny>>,
    eigenvectors: Option<&Bound<'py, PyAny>>,
    eigenvalues: Option<&Bound<'py, PyAny>>,
    maxComponents: i64,
    retainedVariance: Option<f64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let _ = (eigenvectors, eigenvalues);
    let (pca, wide) = compute(
        py,
        data,
        mean,
        maxComponents,
        retainedVariance,
        "PCACompute2",
    )?;
    let (k, d) = (pca.components(), pca.dims);
    Ok((
        array(py, pca.mean, 1, d, wide)?,
        array(py, pca.eigenvectors, k, d, wide)?,
        array(py, pca.eigenvalues, k, 1, wide)?,
    ))
}

/// The subspace of cv2's (mean, eigenvectors) arguments.
fn subspace(mean: &Bound<'_, PyAny>, eigenvectors: &Bound<'_, PyAny>, what: &str) -> PyResult<Pca> {
    let (k, dims, vectors, _) = rows(eigenvectors, &format!("{what} (eigenvectors)"))?;
    let mean = given_mean(Some(mean), dims, &format!("{what} (mean)"))?.ok_or_else(|| {
        PyValueError::new_err(format!("{what}: the mean is needed (1 x {dims} values)"))
    })?;
    Ok(Pca {
        dims,
        mean,
        eigenvectors: vectors,
        // Only the count matters to the projections.
        eigenvalues: vec![0.0; k],
    })
}

/// cv2.PCAProject(data, mean, eigenvectors): the N x K coordinates `(data - mean) E'`.
#[pyfunction]
#[pyo3(name = "PCAProject", signature = (data, mean, eigenvectors, result=None))]
pub(crate) fn pca_project<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    mean: &Bound<'py, PyAny>,
    eigenvectors: &Bound<'py, PyAny>,
    result: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = result;
    let pca = subspace(mean, eigenvectors, "PCAProject")?;
    let (n, d, values, wide) = rows(data, "PCAProject")?;
    if d != pca.dims {
        return Err(PyValueError::new_err(format!(
            "PCAProject: the samples have {d} values, the eigenvectors {}",
            pca.dims
        )));
    }
    let gpu = default_gpu()?;
    let out = py
        .detach(|| gpu.pca_project(&values, &pca))
        .map_err(py_err)?;
    array(py, out, n, pca.components(), wide)
}

/// cv2.PCABackProject(data, mean, eigenvectors): the N x D samples `coords E + mean`.
#[pyfunction]
#[pyo3(name = "PCABackProject", signature = (data, mean, eigenvectors, result=None))]
pub(crate) fn pca_back_project<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    mean: &Bound<'py, PyAny>,
    eigenvectors: &Bound<'py, PyAny>,
    result: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let _ = result;
    let pca = subspace(mean, eigenvectors, "PCABackProject")?;
    let (n, k, values, wide) = rows(data, "PCABackProject")?;
    if k != pca.components() {
        return Err(PyValueError::new_err(format!(
            "PCABackProject: the coordinates have {k} values, the eigenvectors {} rows",
            pca.components()
        )));
    }
    let gpu = default_gpu()?;
    let out = py
        .detach(|| gpu.pca_back_project(&values, &pca))
        .map_err(py_err)?;
    array(py, out, n, pca.dims, wide)
}
