//! Shared test helpers: one GPU context for the whole test binary, image loading, and
//! comparison with a stated tolerance that leaves the actual and difference images behind.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use gpucv::cpu::CpuImage;
use gpucv::io::{read_image, HostImage};
use gpucv::{Gpu, GpuImage, Gray, Rgba};

/// The test GPU. Fails (never skips) when no adapter exists: CI must run these tests.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| match Gpu::new() {
        Ok(g) => g,
        Err(e) => panic!("GPU tests need an adapter (lavapipe in CI): {e}"),
    })
}

/// A context of the given kernel shape, checked to be that shape (on lavapipe, which has
/// subgroups, every shape runs): for the tests that run both shapes of a kernel.
pub fn gpu_of_shape(shape: gpucv::KernelShape) -> Gpu {
    let g = Gpu::with_options(gpucv::GpuOptions {
        shape: Some(shape),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(g.shape(), shape, "{:?}", g.shape_note());
    g
}

/// A device and queue made as an embedding app makes its own: the default adapter, no
/// features, default limits.
pub fn own_device() -> (wgpu::Device, wgpu::Queue) {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .unwrap();
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap()
}

pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn to_cpu(img: HostImage) -> CpuImage {
    match img {
        HostImage::Gray {
            width,
            height,
            data,
        } => CpuImage::new(width as usize, height as usize, 1, data),
        HostImage::Rgba {
            width,
            height,
            data,
        } => CpuImage::new(
            width as usize,
            height as usize,
            4,
            data.into_iter().flatten().collect(),
        ),
    }
}

/// Any image file as a CPU image (an output a test wrote, say).
pub fn load_path(path: &Path) -> CpuImage {
    to_cpu(read_image(path).unwrap())
}

/// A test image as a CPU image (grey: 1 channel; colour: 4 channels with alpha).
pub fn load(name: &str) -> CpuImage {
    to_cpu(read_image(&data(name)).unwrap())
}

/// An OpenCV reference (PFM; colour references have R, G, B and alpha 255).
pub fn opencv(name: &str) -> CpuImage {
    to_cpu(read_image(&data(&format!("opencv/{name}.pfm"))).unwrap())
}

/// Deterministic pseudo-random image in 0..255.
pub fn random(width: usize, height: usize, channels: usize, seed: u64) -> CpuImage {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let data = (0..width * height * channels)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 255.0
        })
        .collect();
    CpuImage::new(width, height, channels, data)
}

pub fn upload_gray(img: &CpuImage) -> GpuImage<Gray> {
    assert_eq!(img.channels, 1);
    GpuImage::from_slice(gpu(), img.width as u32, img.height as u32, &img.data).unwrap()
}

pub fn upload_rgba(img: &CpuImage) -> GpuImage<Rgba> {
    assert_eq!(img.channels, 4);
    let px: Vec<[f32; 4]> = img
        .data
        .chunks(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    GpuImage::from_slice(gpu(), img.width as u32, img.height as u32, &px).unwrap()
}

pub fn download_gray(img: &GpuImage<Gray>) -> CpuImage {
    CpuImage::new(
        img.width() as usize,
        img.height() as usize,
        1,
        img.download(gpu()).unwrap(),
    )
}

pub fn download_rgba(img: &GpuImage<Rgba>) -> CpuImage {
    let px = img.download(gpu()).unwrap();
    CpuImage::new(
        img.width() as usize,
        img.height() as usize,
        4,
        px.into_iter().flatten().collect(),
    )
}

/// Asserts |actual - expected| <= tol on every value of the first `channels` channels
/// (`None`: all). On failure writes the actual and the |difference| images (PFM) under
/// tests/output/ and reports the worst pixel.
pub fn assert_close(
    name: &str,
    actual: &CpuImage,
    expected: &CpuImage,
    tol: f32,
    channels: Option<usize>,
) {
    assert_eq!(
        (actual.width, actual.height),
        (expected.width, expected.height),
        "{name}: size"
    );
    let ch = channels
        .unwrap_or(actual.channels)
        .min(actual.channels)
        .min(expected.channels);
    let mut worst = (0.0f32, 0usize, 0usize, 0usize);
    let mut diff = vec![0.0f32; actual.width * actual.height];
    for y in 0..actual.height {
        for x in 0..actual.width {
            for c in 0..ch {
                let a = actual.data[(y * actual.width + x) * actual.channels + c];
                let e = expected.data[(y * expected.width + x) * expected.channels + c];
                let d = if a.is_nan() || e.is_nan() {
                    f32::INFINITY
                } else {
                    (a - e).abs()
                };
                diff[y * actual.width + x] = diff[y * actual.width + x].max(d);
                if d > worst.0 {
                    worst = (d, x, y, c);
                }
            }
        }
    }
    if worst.0 > tol {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/output");
        let _ = std::fs::create_dir_all(&dir);
        let plane = |img: &CpuImage| HostImage::Gray {
            width: img.width as u32,
            height: img.height as u32,
            data: img.data.iter().step_by(img.channels).copied().collect(),
        };
        let _ = gpucv::io::write_image(&dir.join(format!("{name}.actual.pfm")), &plane(actual));
        let _ = gpucv::io::write_image(
            &dir.join(format!("{name}.diff.pfm")),
            &HostImage::Gray {
                width: actual.width as u32,
                height: actual.height as u32,
                data: diff,
            },
        );
        panic!(
            "{name}: max |diff| {} > tolerance {tol} at ({}, {}) channel {} (see tests/output/{name}.*.pfm)",
            worst.0, worst.1, worst.2, worst.3
        );
    }
}

/// cv2.getGaussianKernel(ksize, sigma) (float64, from tests/data/make_opencv_refs.py), as
/// the f32 taps a float filter takes.
pub fn opencv_gaussian_taps(ksize: u32, sigma: f64) -> Vec<f32> {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let entry = m["gaussian_taps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["ksize"] == ksize && e["sigma"].as_f64() == Some(sigma))
        .unwrap_or_else(|| panic!("no cv2.getGaussianKernel({ksize}, {sigma}) in the manifest"));
    entry["taps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect()
}
