//! Descriptor matching as `cv2.BFMatcher` is used: `BFMatcher(normType, crossCheck)` with
//! `match` and `knnMatch`, returning `DMatch` objects.

use crate::prelude::*;
use gpucv::matching::descriptors::{Descriptors, MatchMask, Norm};

/// OpenCV's norm codes.
const NORM_L1: i32 = 2;
const NORM_L2: i32 = 4;
const NORM_HAMMING: i32 = 6;

/// A match, as `cv2.DMatch`: `queryIdx`, `trainIdx`, `imgIdx` (always 0: one train set) and
/// `distance`.
#[pyclass(frozen, name = "DMatch")]
pub(crate) struct PyDMatch {
    #[pyo3(get, name = "queryIdx")]
    query: u32,
    #[pyo3(get, name = "trainIdx")]
    train: u32,
    #[pyo3(get, name = "imgIdx")]
    img: u32,
    #[pyo3(get)]
    distance: f32,
}

#[pymethods]
impl PyDMatch {
    fn __repr__(&self) -> String {
        format!(
            "DMatch(queryIdx={}, trainIdx={}, distance={})",
            self.query, self.train, self.distance
        )
    }
}

fn dmatch(m: gpucv::matching::descriptors::DMatch) -> PyDMatch {
    PyDMatch {
        query: m.query,
        train: m.train,
        img: 0,
        distance: m.distance,
    }
}

/// Brute-force matching on the GPU, as `cv2.BFMatcher(normType=NORM_L2, crossCheck=False)`:
/// NORM_L1 and NORM_L2 take float32 (or uint8) descriptors, NORM_HAMMING uint8 ones, one
/// descriptor a row. `knnMatch(query, train, k, mask=None)` gives each query's k nearest
/// (nearest first, equal distances in train order, as cv2's); `match(query, train,
/// mask=None)` each query's nearest, and with `crossCheck` only pairs that are each other's
/// nearest. `mask` is a uint8 `len(query) x len(train)` array, non-zero where a pair may match.
/// Unlike cv2 it keeps no train collection (`add`/`train`): the train descriptors are an
/// argument.
#[pyclass(frozen, name = "BFMatcher")]
pub(crate) struct PyBfMatcher {
    norm: Norm,
    cross_check: bool,
}

/// A 2D array of descriptors, one a row, as the norm takes them.
fn descriptors(
    gpu: &gpucv::Gpu,
    arr: &Bound<'_, PyAny>,
    norm: Norm,
    what: &str,
) -> PyResult<Descriptors> {
    let shape_err = |shape: &[usize]| {
        PyValueError::new_err(format!(
            "{what}: descriptors are a 2D array, one a row, got shape {shape:?}"
        ))
    };
    if norm == Norm::Hamming {
        let a: PyReadonlyArrayDyn<'_, u8> = arr.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what}: NORM_HAMMING takes uint8 descriptors"))
        })?;
        let &[rows, cols] = a.shape() else {
            return Err(shape_err(a.shape()));
        };
        let data: Vec<u8> = a.as_array().iter().copied().collect();
        return Descriptors::from_bytes(gpu, rows, cols, &data).map_err(py_err);
    }
    let (shape, data): (Vec<usize>, Vec<f32>) =
        if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, f32>>() {
            (a.shape().to_vec(), a.as_array().iter().copied().collect())
        } else if let Ok(a) = arr.extract::<PyReadonlyArrayDyn<'_, u8>>() {
            (
                a.shape().to_vec(),
                a.as_array().iter().map(|&v| f32::from(v)).collect(),
            )
        } else {
            return Err(PyTypeError::new_err(format!(
                "{what}: NORM_L1 and NORM_L2 take float32 or uint8 descriptors"
            )));
        };
    let &[rows, cols] = shape.as_slice() else {
        return Err(shape_err(&shape));
    };
    Descriptors::from_f32(gpu, rows, cols, &data).map_err(py_err)
}

fn mask_of(
    gpu: &gpucv::Gpu,
    mask: Option<&Bound<'_, PyAny>>,
    queries: usize,
    trains: usize,
) -> PyResult<Option<MatchMask>> {
    let Some(m) = mask else {
        return Ok(None);
    };
    let a: PyReadonlyArrayDyn<'_, u8> = m
        .extract()
        .map_err(|_| PyTypeError::new_err("mask: a uint8 array, len(query) x len(train)"))?;
    if a.shape() != [queries, trains] {
        return Err(PyValueError::new_err(format!(
            "mask: shape {:?}, the descriptors make {queries} x {trains} pairs",
            a.shape()
        )));
    }
    let allowed: Vec<bool> = a.as_array().iter().map(|&v| v != 0).collect();
    MatchMask::new(gpu, queries, trains, &allowed)
        .map(Some)
        .map_err(py_err)
}

#[pymethods]
impl PyBfMatcher {
    #[new]
    #[pyo3(signature = (normType=NORM_L2, crossCheck=false))]
    #[allow(non_snake_case)]
    fn new(normType: i32, crossCheck: bool) -> PyResult<Self> {
        let norm = match normType {
            NORM_L1 => Norm::L1,
            NORM_L2 => Norm::L2,
            NORM_HAMMING => Norm::Hamming,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "BFMatcher: normType {normType} is not NORM_L1 (2), NORM_L2 (4) or NORM_HAMMING (6)"
                )))
            }
        };
        Ok(PyBfMatcher {
            norm,
            cross_check: crossCheck,
        })
    }

    /// Each query's k nearest train descriptors, a list per query, nearest first.
    #[pyo3(signature = (queryDescriptors, trainDescriptors, k, mask=None))]
    #[allow(non_snake_case)]
    fn knnMatch(
        &self,
        py: Python<'_>,
        queryDescriptors: &Bound<'_, PyAny>,
        trainDescriptors: &Bound<'_, PyAny>,
        k: u32,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<Vec<PyDMatch>>> {
        if self.cross_check && k != 1 {
            return Err(PyValueError::new_err(
                "BFMatcher with crossCheck matches with k = 1 only",
            ));
        }
        let gpu = default_gpu()?;
        let q = descriptors(&gpu, queryDescriptors, self.norm, "knnMatch (query)")?;
        let t = descriptors(&gpu, trainDescriptors, self.norm, "knnMatch (train)")?;
        let m = mask_of(&gpu, mask, q.len(), t.len())?;
        let norm = self.norm;
        let found = if self.cross_check {
            py.detach(|| gpu.match_descriptors(&q, &t, norm, true, m.as_ref()))
                .map_err(py_err)?
                .into_iter()
                .map(|m| vec![m])
                .collect()
        } else {
            py.detach(|| gpu.knn_match(&q, &t, k, norm, m.as_ref()))
                .map_err(py_err)?
        };
        Ok(found
            .into_iter()
            .map(|row| row.into_iter().map(dmatch).collect())
            .collect())
    }

    /// Each query's nearest train descriptor (with crossCheck, mutual nearest pairs only).
    #[pyo3(name = "match", signature = (queryDescriptors, trainDescriptors, mask=None))]
    #[allow(non_snake_case)]
    fn match_(
        &self,
        py: Python<'_>,
        queryDescriptors: &Bound<'_, PyAny>,
        trainDescriptors: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PyDMatch>> {
        let gpu = default_gpu()?;
        let q = descriptors(&gpu, queryDescriptors, self.norm, "match (query)")?;
        let t = descriptors(&gpu, trainDescriptors, self.norm, "match (train)")?;
        let m = mask_of(&gpu, mask, q.len(), t.len())?;
        let (norm, cross) = (self.norm, self.cross_check);
        Ok(py
            .detach(|| gpu.match_descriptors(&q, &t, norm, cross, m.as_ref()))
            .map_err(py_err)?
            .into_iter()
            .map(dmatch)
            .collect())
    }
}
