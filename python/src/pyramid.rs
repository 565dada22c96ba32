//! Image pyramids: pyrDown, pyrUp, buildPyramid.

use crate::prelude::*;

/// cv2.pyrDown(src, borderType): half size, rounded up.
#[pyfunction]
#[pyo3(name = "pyrDown", signature = (src, dst=None, dstsize=None, borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn pyr_down<'py>(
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

pub(crate) fn pyr_down_op(border_type: i32) -> PyResult<Op> {
    let b = border(border_type)?;
    Ok(Box::new(move |rec, img| {
        Ok(per_plane!(img, |g| rec.pyr_down(&g, b)?))
    }))
}

/// cv2.pyrUp(src, dstsize=None): twice the size, or `dstsize` (each side 2n or 2n - 1).
#[pyfunction]
#[pyo3(name = "pyrUp", signature = (src, dst=None, dstsize=None))]
pub(crate) fn pyr_up<'py>(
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

/// cv2.buildPyramid(src, maxlevel, borderType): [src, pyrDown(src), ...], maxlevel + 1
/// images, in one submission.
#[pyfunction]
#[pyo3(name = "buildPyramid", signature = (src, maxlevel, dst=None, borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn build_pyramid<'py>(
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
