//! The GPU context: adapter choice, device with the adapter's real limits, the pipeline cache
//! and the buffer pool. One `Gpu` serves any number of recordings, from any thread.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};
use crate::kernels::{self, Kernel, Spec};
use crate::pool::{Lease, Pool, PoolStats};

/// Options for [`Gpu::with_options`].
#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Process images in row bands so that no storage binding exceeds this many bytes, even
    /// where the adapter allows more (the adapter's limit always applies). For tests of band
    /// splitting and for drivers that misreport their limit.
    pub max_binding_bytes: Option<u64>,
    /// Do not record GPU timestamps even where the adapter supports them.
    pub disable_timestamps: bool,
    /// The most complex values one FFT workgroup holds (the adapter's workgroup memory
    /// always limits it). Lower values force the multi-pass FFT plans, for tests.
    pub fft_workgroup_elements: Option<u32>,
}

/// A GPU device and queue with gpucv's pipelines and buffer pool.
///
/// `Gpu` is `Send + Sync`: share it with an `Arc` and record from several threads.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: Option<wgpu::AdapterInfo>,
    pipelines: Mutex<HashMap<(Kernel, Spec), Arc<wgpu::ComputePipeline>>>,
    pub(crate) pool: Arc<Pool>,
    errors: Arc<Mutex<Vec<String>>>,
    binding_limit: u64,
    timestamps: bool,
    pub(crate) fft_cap: u32,
    pub(crate) fft_plans: Mutex<HashMap<u32, Arc<crate::fft::plan::AxisPlan>>>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("adapter", &self.adapter_name())
            .field("binding_limit", &self.binding_limit)
            .field("timestamps", &self.timestamps)
            .finish()
    }
}

fn device_type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

impl Gpu {
    /// Opens the best adapter: `WGPU_BACKEND` (e.g. `vulkan`, `metal`, `dx12`) limits the
    /// backends, `WGPU_ADAPTER_NAME` picks an adapter whose name contains it (case-insensitive);
    /// otherwise a discrete GPU is preferred over an integrated one, and a CPU adapter such as
    /// Mesa lavapipe is the fallback.
    pub fn new() -> Result<Gpu> {
        Gpu::with_options(GpuOptions::default())
    }

    /// As [`Gpu::new`], with options.
    pub fn with_options(options: GpuOptions) -> Result<Gpu> {
        let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let usable: Vec<wgpu::Adapter> = adapters
            .into_iter()
            .filter(|a| {
                a.get_downlevel_capabilities()
                    .flags
                    .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
            })
            .collect();
        let names = || {
            let list: Vec<String> = usable
                .iter()
                .map(|a| {
                    let i = a.get_info();
                    format!("{} ({:?})", i.name, i.backend)
                })
                .collect();
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(", ")
            }
        };
        let chosen = match std::env::var("WGPU_ADAPTER_NAME") {
            Ok(wanted) if !wanted.is_empty() => {
                let w = wanted.to_lowercase();
                match usable
                    .iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&w))
                {
                    Some(a) => a.clone(),
                    None => {
                        return Err(Error::AdapterNotFound {
                            wanted,
                            available: names(),
                        })
                    }
                }
            }
            _ => match usable
                .iter()
                .min_by_key(|a| device_type_rank(a.get_info().device_type))
            {
                Some(a) => a.clone(),
                None => {
                    return Err(Error::NoAdapter {
                        detail: format!(" (backends tried: {backends:?})"),
                    })
                }
            },
        };
        let features = chosen.features() & wgpu::Features::TIMESTAMP_QUERY;
        let limits = chosen.limits();
        let (device, queue) = pollster::block_on(chosen.request_device(&wgpu::DeviceDescriptor {
            label: Some("gpucv"),
            required_features: features,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Device(e.to_string()))?;
        let errors: Arc<Mutex<Vec<String>>> = Arc::default();
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(e.to_string());
        }));
        let mut gpu = Gpu::build(device, queue, Some(chosen.get_info()), errors);
        gpu.apply(options);
        Ok(gpu)
    }

    /// Wraps a device and queue that the caller owns (an egui or Bevy app's), so that gpucv
    /// shares it. gpucv uses the device's limits and, where the device was created with it,
    /// `TIMESTAMP_QUERY`. The caller's error handler is left as it is.
    pub fn from_wgpu(device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        Gpu::build(device, queue, None, Arc::default())
    }

    fn build(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: Option<wgpu::AdapterInfo>,
        errors: Arc<Mutex<Vec<String>>>,
    ) -> Gpu {
        let limits = device.limits();
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        Gpu {
            pool: Pool::new(device.clone()),
            binding_limit: limits.max_storage_buffer_binding_size,
            device,
            queue,
            info,
            pipelines: Mutex::default(),
            errors,
            timestamps,
            fft_cap: (limits.max_compute_workgroup_storage_size / 8).clamp(1, 8192),
            fft_plans: Mutex::default(),
        }
    }

    fn apply(&mut self, options: GpuOptions) {
        if let Some(b) = options.max_binding_bytes {
            self.binding_limit = self.binding_limit.min(b.max(256));
        }
        if options.disable_timestamps {
            self.timestamps = false;
        }
        if let Some(n) = options.fft_workgroup_elements {
            self.fft_cap = self.fft_cap.min(n.max(8));
        }
    }

    /// The device (shared with the caller).
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue (shared with the caller).
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The adapter's description, when gpucv opened it.
    pub fn adapter_info(&self) -> Option<&wgpu::AdapterInfo> {
        self.info.as_ref()
    }

    /// The adapter's name, or `caller's device`.
    pub fn adapter_name(&self) -> String {
        self.info
            .as_ref()
            .map(|i| i.name.clone())
            .unwrap_or_else(|| "caller's device".into())
    }

    /// The device's limits.
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Largest storage binding gpucv uses, in bytes; larger images are processed in bands.
    pub fn binding_limit(&self) -> u64 {
        self.binding_limit
    }

    /// Whether the adapter is a CPU implementation (lavapipe, WARP), which some kernels
    /// tune for.
    pub fn is_cpu(&self) -> bool {
        self.info
            .as_ref()
            .is_some_and(|i| i.device_type == wgpu::DeviceType::Cpu)
    }

    /// Whether recordings carry per-operation GPU timestamps.
    pub fn has_timestamps(&self) -> bool {
        self.timestamps
    }

    /// What the buffer pool holds.
    pub fn pool_stats(&self) -> PoolStats {
        self.pool.stats()
    }

    /// Releases the pool's free buffers.
    pub fn trim_pool(&self) {
        self.pool.trim();
    }

    /// Number of compiled pipelines in the cache.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .len()
    }

    pub(crate) fn lease(&self, size: u64, usage: wgpu::BufferUsages, label: &str) -> Arc<Lease> {
        self.pool.get(size, usage, label)
    }

    /// The pipeline of a kernel specialisation, compiled on first use and cached.
    pub(crate) fn pipeline(
        &self,
        kernel: Kernel,
        spec: &Spec,
    ) -> Result<Arc<wgpu::ComputePipeline>> {
        let key = (kernel, spec.clone());
        if let Some(p) = self
            .pipelines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&key)
        {
            return Ok(p.clone());
        }
        // Validate on the host first: naga's error names the WGSL file and line.
        let pre = kernels::validate(kernel, spec)?;
        let label = format!("gpucv.{}", kernel.name());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&label),
                source: wgpu::ShaderSource::Wgsl(pre.source.into()),
            });
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&label),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                cache: None,
            });
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(Error::Shader {
                kernel: kernel.name().into(),
                location: "pipeline creation".into(),
                message: err.to_string(),
            });
        }
        let pipeline = Arc::new(pipeline);
        self.pipelines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, pipeline.clone());
        Ok(pipeline)
    }

    /// Waits for all submitted work; returns the first GPU error reported since the last call.
    pub(crate) fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(e.to_string()))?;
        let mut errs = self.errors.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(first) = errs.first().cloned() {
            errs.clear();
            return Err(Error::Gpu(first));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn gpu_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<super::Gpu>();
    }
}
