//! Embedding gpucv in an application that owns its wgpu device (as an egui or Bevy app does):
//! the app creates the device, hands a clone to `Gpu::from_wgpu`, and both share it.
//!
//! Run with `cargo run --example embed_own_device`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 1. The application's own device, created however the application likes. Here it asks for
    //    TIMESTAMP_QUERY where the adapter has it, so that gpucv can time its operations.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("my app"),
        required_features: features,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;

    // 2. gpucv on that device. wgpu handles are reference-counted: the app keeps its own.
    let gpu = gpucv::Gpu::from_wgpu(device.clone(), queue.clone());

    // 3. An image, a chain of operations recorded into one submission, one readback.
    let (w, h) = (64u32, 48u32);
    let pixels: Vec<f32> = (0..w * h)
        .map(|i| {
            if (i % w / 8 + i / w / 8) % 2 == 0 {
                0.0
            } else {
                255.0
            }
        })
        .collect();
    let img = gpucv::GpuImage::<gpucv::Gray>::from_slice(&gpu, w, h, &pixels)?;
    let mut rec = gpu.recorder();
    let blurred = rec.gaussian_blur(&img, 0, 1.5, gpucv::Border::Reflect101)?;
    let cleaned = rec.median_blur(&blurred, 3)?;
    let report = rec.submit()?;
    let out = cleaned.download(&gpu)?;

    println!("adapter: {}", adapter.get_info().name);
    println!("{report}");
    println!("pixel (7, 0) went from {} to {:.2}", pixels[7], out[7]);
    // The app's device is still its own to use.
    let _ = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 256,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    Ok(())
}
