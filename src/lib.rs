//! # gpucv
//!
//! A GPU-portable compute-shader engine for classical computer vision: WGSL kernels on wgpu
//! (Vulkan, Metal, DX12, and Mesa lavapipe for headless tests), with OpenCV's semantics.
//!
//! * [`Gpu`] opens an adapter ([`Gpu::new`]) or wraps the caller's device ([`Gpu::from_wgpu`]).
//! * [`GpuImage`] holds pixels on the GPU, typed by format ([`Gray`], [`Rgba`], [`Rgba8`],
//!   and [`Complex`] for spectra).
//! * [`Recorder`] records many operations into one submission; intermediates stay on the GPU.
//! * The operations are methods of [`Recorder`], one module per family ([`filter`], [`color`],
//!   [`fft`], [`derivative`]).
//! * [`cpu`] has a plain CPU twin of every kernel, which the tests compare against.
//!
//! Values of 8-bit images are kept on the 0..255 scale as floats (see [`image`]).
#![deny(missing_docs)]

pub mod bench;
pub mod border;
pub mod calib;
pub mod cluster;
pub mod color;
pub mod cpu;
mod cv_rng;
pub mod demo;
pub mod derivative;
pub mod edges;
mod error;
pub mod features;
pub mod fft;
pub mod filter;
pub mod flow;
pub mod geometry;
pub mod hough;
/// The matrix library of the host-side geometry (f64 `DMat3`, `DVec3`), re-exported.
pub use glam;
mod gpu;
pub mod image;
pub mod io;
pub mod kernels;
pub mod matching;
pub mod pca;
mod pool;
pub mod pyramid;
mod recording;
pub mod stereo;
pub mod stitch;

pub use border::Border;
pub use color::Luma;
pub use error::{Error, Result};
pub use fft::Direction;
pub use filter::Kernel2d;
pub use gpu::{mesa_version, Gpu, GpuOptions, KernelShape};
pub use image::{Complex, FloatPixel, GpuImage, Gray, Pixel, Rgba, Rgba8};
pub use pool::PoolStats;
pub use recording::{DispatchStat, OpTiming, Recorder, Report, Submission};

/// Every (kernel, specialisation) pair gpucv may compile, gathered from the families that own
/// the kernels (each declares its own), so that the tests validate all of them with naga.
pub fn kernel_specs() -> Vec<(kernels::Kernel, kernels::Spec)> {
    let mut specs = vec![(kernels::Kernel::CopyVec4, kernels::Spec::plain())];
    for family in [
        color::kernel_specs,
        filter::kernel_specs,
        fft::kernel_specs,
        derivative::kernel_specs,
        pyramid::kernel_specs,
        geometry::kernel_specs,
        edges::kernel_specs,
        hough::kernel_specs,
        cluster::kernel_specs,
        pca::kernel_specs,
        calib::kernel_specs,
        matching::kernel_specs,
        stitch::kernel_specs,
        stereo::kernel_specs,
        features::kernel_specs,
        flow::kernel_specs,
    ] {
        specs.extend(family());
    }
    specs
}
