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
    apply(py, src, None, pyr_up_op(dstsize))
}

/// cv2.pyrUp's operation (twice the size, or `dstsize`), as a module function and a recording
/// run it.
pub(crate) fn pyr_up_op(dstsize: Option<(u32, u32)>) -> Op {
    Box::new(move |rec, img| {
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

/// gpucv's pyramid blending (Burt and Adelson): `a` and `b` (one size and layout) joined
/// under `mask` (grey, the weight of `a`: float32 in [0, 1], or uint8 0..255), each band of
/// their Laplacian pyramids mixed by the mask's Gaussian pyramid at that band's scale, in one
/// submission. A hard mask gives a seamless join. No cv2 counterpart.
#[pyfunction]
#[pyo3(name = "pyramidBlend", signature = (a, b, mask, levels=5, borderType=4))]
#[allow(non_snake_case)]
pub(crate) fn pyramid_blend<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    mask: &Bound<'py, PyAny>,
    levels: u32,
    borderType: i32,
) -> PyResult<Bound<'py, PyAny>> {
    let what = "pyramidBlend";
    let pa = host_pixels(a)?;
    let pb = host_pixels(b)?;
    if (pa.width, pa.height, pa.channels, pa.eight_bit)
        != (pb.width, pb.height, pb.channels, pb.eight_bit)
    {
        return Err(PyValueError::new_err(format!(
            "{what}: a and b must have one shape and dtype"
        )));
    }
    let mut m = grey_input(host_pixels(mask)?, "pyramidBlend (the mask)")?;
    if m.eight_bit {
        m.data.to_mut().iter_mut().for_each(|v| *v /= 255.0);
    }
    let bo = border(borderType)?;
    let layout = Layout {
        channels: pa.channels,
        eight_bit: pa.eight_bit,
    };
    let gpu = default_gpu()?;
    let out = py
        .detach(|| -> gpucv::Result<_> {
            let mut rec = gpu.recorder();
            let ia = upload(&gpu, &mut rec, &pa)?;
            let ib = upload(&gpu, &mut rec, &pb)?;
            let gm = GpuImage::<Gray>::from_slice(&gpu, m.width, m.height, &m.data)?;
            let out = match (ia, ib) {
                (Planes::Gray(x), Planes::Gray(y)) => {
                    Planes::Gray(rec.pyramid_blend(&x, &y, &gm, levels, bo)?)
                }
                (Planes::Rgba(x), Planes::Rgba(y)) => {
                    Planes::Rgba(rec.pyramid_blend(&x, &y, &gm, levels, bo)?)
                }
                _ => unreachable!("one layout, checked"),
            };
            rec.submit()?;
            download(&gpu, &out, layout)
        })
        .map_err(py_err)?;
    to_numpy(py, out, layout.channels)
}
