//! Files: imread and imwrite through gpucv's readers and writers.

use crate::prelude::*;

/// cv2.imread(filename, flags=IMREAD_COLOR) through gpucv's readers (PNG, JPEG, TIFF, PNM,
/// BMP, WebP, PFM): IMREAD_COLOR (1) gives BGR, IMREAD_GRAYSCALE (0) grey as cv2.cvtColor
/// converts (see the README on IMREAD_GRAYSCALE), IMREAD_UNCHANGED (-1) keeps alpha. 8-bit
/// files give uint8; 16-bit and float files float32 on the 0..255 scale. Unlike cv2, a file
/// that cannot be read raises OSError instead of returning None.
#[pyfunction]
#[pyo3(signature = (filename, flags=1))]
pub(crate) fn imread<'py>(
    py: Python<'py>,
    filename: std::path::PathBuf,
    flags: i32,
) -> PyResult<Bound<'py, PyAny>> {
    use gpucv::io::{Depth, HostImage};
    let (img, depth) = py
        .detach(|| gpucv::io::read_image_with_depth(&filename))
        .map_err(py_err)?;
    let img = if flags == 0 {
        img.to_gray(depth, Luma::Rec601)
    } else {
        img
    };
    let (w, h) = img.size();
    let (channels, flat): (usize, Vec<f32>) = match &img {
        HostImage::Gray { data, .. } if flags == 1 => {
            (3, data.iter().flat_map(|&v| [v, v, v]).collect())
        }
        HostImage::Gray { data, .. } => (1, data.clone()),
        HostImage::Rgba { data, .. } if flags == -1 => (
            4,
            data.iter().flat_map(|p| [p[2], p[1], p[0], p[3]]).collect(),
        ),
        HostImage::Rgba { data, .. } => (3, data.iter().flat_map(|p| [p[2], p[1], p[0]]).collect()),
    };
    let samples = if depth == Depth::U8 {
        Samples::U8(flat.iter().map(|&v| v as u8).collect())
    } else {
        Samples::F32(flat)
    };
    to_numpy(py, (w, h, samples), channels)
}

/// cv2.imwrite(filename, img): by extension, PNG, JPEG, TIFF, PGM/PPM, BMP, WebP (8-bit,
/// rounded and saturated) or PFM (float); three channels are BGR. Written to a temporary file
/// and renamed, so a failed write leaves nothing. Raises OSError on failure; returns True.
#[pyfunction]
pub(crate) fn imwrite(
    py: Python<'_>,
    filename: std::path::PathBuf,
    img: &Bound<'_, PyAny>,
) -> PyResult<bool> {
    use gpucv::io::HostImage;
    let px = host_pixels(img)?;
    let host = match px.channels {
        1 => HostImage::Gray {
            width: px.width,
            height: px.height,
            data: px.data.into_owned(),
        },
        c => HostImage::Rgba {
            width: px.width,
            height: px.height,
            data: px
                .data
                .chunks_exact(c)
                .map(|p| [p[2], p[1], p[0], if c == 4 { p[3] } else { 255.0 }])
                .collect(),
        },
    };
    py.detach(|| gpucv::io::write_image(&filename, &host))
        .map_err(py_err)?;
    Ok(true)
}

/// cv2.readOpticalFlow(path): a Middlebury .flo file as an H x W x 2 float32 array. Raises
/// OSError when the file cannot be read or is not a .flo file.
#[pyfunction]
#[pyo3(name = "readOpticalFlow")]
pub(crate) fn read_optical_flow<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyAny>> {
    let (w, h, flow) = py.detach(|| gpucv::flow::read_flo(&path)).map_err(py_err)?;
    pairs_array(py, w, h, &flow)
}

/// cv2.writeOpticalFlow(path, flow): an H x W x 2 float32 flow field as a Middlebury .flo
/// file, written to a temporary file and renamed. Raises OSError on failure; returns True.
#[pyfunction]
#[pyo3(name = "writeOpticalFlow")]
pub(crate) fn write_optical_flow(
    py: Python<'_>,
    path: std::path::PathBuf,
    flow: &Bound<'_, PyAny>,
) -> PyResult<bool> {
    let (w, h, field) = two_channel(flow, "writeOpticalFlow")?;
    py.detach(|| gpucv::flow::write_flo(&path, w, h, &field))
        .map_err(py_err)?;
    Ok(true)
}
