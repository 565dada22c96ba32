//! gpucv-viewer: every gpucv pipeline live in an eframe window, on eframe's own wgpu device
//! (`Gpu::from_wgpu`); results reach the screen as storage textures egui draws, without a
//! CPU readback.

mod app;
pub mod pipelines;
pub mod present;

pub use app::{Options, SourceKind, View, ViewerApp};
pub use pipelines::{Params, Pipeline};

/// The device eframe (and the tests' harness) should create: the adapter's own limits (gpucv's
/// kernels bind whole images) and `TIMESTAMP_QUERY` where the adapter has it (the per-stage GPU
/// times).
pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    wgpu::DeviceDescriptor {
        label: Some("gpucv viewer device"),
        required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
        required_limits: adapter.limits(),
        ..Default::default()
    }
}

/// `setup` with [`device_descriptor`] when it creates its own device.
pub fn with_viewer_device(setup: egui_wgpu::WgpuSetup) -> egui_wgpu::WgpuSetup {
    match setup {
        egui_wgpu::WgpuSetup::CreateNew(mut c) => {
            c.device_descriptor = std::sync::Arc::new(device_descriptor);
            egui_wgpu::WgpuSetup::CreateNew(c)
        }
        other => other,
    }
}
