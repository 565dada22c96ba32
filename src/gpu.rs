//! The GPU context: adapter choice, device with the adapter's real limits, the pipeline cache
//! and the buffer pool. One `Gpu` serves any number of recordings, from any thread.

use std::any::{Any, TypeId};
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
    /// The most workgroup memory, in bytes, that kernels which size their tiles by it may
    /// plan for (the adapter's limit always applies; see [`Gpu::workgroup_storage`]). Lower
    /// values force the multi-pass FFT plans, for tests.
    pub max_workgroup_storage: Option<u32>,
    /// The layout of the hot kernels, instead of the one chosen by the adapter's type (see
    /// [`KernelShape`]); for tests and benchmarks of every shape on one adapter. A shape the
    /// device cannot run (subgroups without `Features::SUBGROUP`) falls back to the next one,
    /// and [`Gpu::shape_note`] says so.
    pub shape: Option<KernelShape>,
    /// Split long kernel loops into dispatches of at most this many loop iterations per
    /// invocation (all its loops together), as gpucv does on drivers that cut long loops (see
    /// [`Gpu::loop_budget`]); small values exercise the splitting in tests.
    pub loop_budget: Option<u32>,
}

/// How the hot kernels lay out their work. CPU adapters run few invocations with long private
/// loops best; GPUs need many invocations, coalesced memory traffic and cross-lane reductions.
/// Where the two differ a family keeps both, chosen by the adapter's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KernelShape {
    /// For CPU adapters (lavapipe, WARP): one invocation per line, point or pixel, with long
    /// loops over private arrays.
    Cpu,
    /// For GPUs with subgroup operations: the work of one line spread across the lanes of a
    /// subgroup, exchanged by shuffles, reduced by butterflies.
    Subgroup,
    /// For GPUs without subgroup operations: the same lanes, exchanging through workgroup
    /// memory and barriers.
    Workgroup,
}

impl KernelShape {
    /// The shape named `cpu`, `subgroup` or `workgroup`.
    pub fn parse(name: &str) -> Option<KernelShape> {
        match name.trim().to_ascii_lowercase().as_str() {
            "cpu" => Some(KernelShape::Cpu),
            "subgroup" => Some(KernelShape::Subgroup),
            "workgroup" => Some(KernelShape::Workgroup),
            _ => None,
        }
    }

    /// Lower-case name, as `gpucv info` and the bench print it.
    pub fn name(self) -> &'static str {
        match self {
            KernelShape::Cpu => "cpu",
            KernelShape::Subgroup => "subgroup",
            KernelShape::Workgroup => "workgroup",
        }
    }
}

/// A GPU device and queue with gpucv's pipelines and buffer pool.
///
/// `Gpu` is `Send + Sync`: share it with an `Arc` and record from several threads.
pub struct Gpu {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    info: Option<wgpu::AdapterInfo>,
    pipelines: Mutex<HashMap<(Kernel, Spec), Arc<Pipeline>>>,
    pub(crate) pool: Arc<Pool>,
    errors: Arc<Mutex<Vec<Error>>>,
    lost: Arc<Mutex<Option<String>>>,
    binding_limit: u64,
    timestamps: bool,
    timestamp_note: Option<&'static str>,
    workgroup_storage: u32,
    caches: Mutex<HashMap<TypeId, Arc<dyn Any + Send + Sync>>>,
    shape: KernelShape,
    shape_note: Option<String>,
    subgroup_sizes: Option<(u32, u32)>,
    loop_budget: Option<u32>,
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

/// A compiled kernel specialisation, with what `gpucv bench` reports of its dispatches.
#[derive(Debug)]
pub(crate) struct Pipeline {
    raw: wgpu::ComputePipeline,
    pub kernel: Kernel,
    pub spec: Spec,
    /// Invocations per workgroup along x, y, z.
    pub workgroup_size: [u32; 3],
    /// Group-0 bindings the kernel writes.
    pub written: Vec<u32>,
}

impl std::ops::Deref for Pipeline {
    type Target = wgpu::ComputePipeline;

    fn deref(&self) -> &wgpu::ComputePipeline {
        &self.raw
    }
}

impl Pipeline {
    /// The specialisation in words, e.g. `LANES=8 WORDS=8 lanes_subgroup`.
    pub fn variant(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        match self.spec.px {
            crate::kernels::PixelKind::None => {}
            crate::kernels::PixelKind::Gray => parts.push("gray".into()),
            crate::kernels::PixelKind::Rgba => parts.push("rgba".into()),
        }
        for (name, v) in &self.spec.consts {
            match v {
                crate::kernels::SpecValue::U32(v) => parts.push(format!("{name}={v}")),
                crate::kernels::SpecValue::I32(v) => parts.push(format!("{name}={v}")),
            }
        }
        for (_, module) in &self.spec.imports {
            parts.push((*module).to_string());
        }
        parts.join(" ")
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
    /// Mesa lavapipe is the fallback. `GPUCV_SHAPE` (`cpu`, `subgroup` or `workgroup`) forces
    /// the [`KernelShape`].
    pub fn new() -> Result<Gpu> {
        let shape = match std::env::var("GPUCV_SHAPE") {
            Ok(s) if !s.is_empty() => Some(KernelShape::parse(&s).ok_or_else(|| {
                Error::param(
                    "GPUCV_SHAPE",
                    format!("it must be cpu, subgroup or workgroup, got `{s}`"),
                )
            })?),
            _ => None,
        };
        Gpu::with_options(GpuOptions {
            shape,
            ..GpuOptions::default()
        })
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
        let features =
            chosen.features() & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SUBGROUP);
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
        let errors: Arc<Mutex<Vec<Error>>> = Arc::default();
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(typed(e));
        }));
        let lost: Arc<Mutex<Option<String>>> = Arc::default();
        let mark = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            let why = match reason {
                wgpu::DeviceLostReason::Destroyed => "the device was destroyed".to_string(),
                _ if message.is_empty() => "the driver reported the loss".to_string(),
                _ => message,
            };
            *mark.lock().unwrap_or_else(|p| p.into_inner()) = Some(why);
        });
        let mut gpu = Gpu::build(device, queue, Some(chosen.get_info()), errors, lost);
        gpu.apply(options);
        Ok(gpu)
    }

    /// Wraps a device and queue that the caller owns (an egui or Bevy app's), so that gpucv
    /// shares it. gpucv uses the device's limits and, where the device was created with them,
    /// `TIMESTAMP_QUERY` and `SUBGROUP`. The caller's error handler is left as it is.
    pub fn from_wgpu(device: wgpu::Device, queue: wgpu::Queue) -> Gpu {
        let info = device.adapter_info();
        let old = old_lavapipe(&info);
        let mut gpu = Gpu::build(device, queue, Some(info), Arc::default(), Arc::default());
        if gpu.timestamps && old {
            gpu.timestamps = false;
            gpu.timestamp_note = Some(OLD_LAVAPIPE_TIMESTAMPS);
        }
        gpu
    }

    /// As [`Gpu::from_wgpu`], with options (a forced [`KernelShape`], say).
    pub fn from_wgpu_with_options(
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: GpuOptions,
    ) -> Gpu {
        let mut gpu = Gpu::from_wgpu(device, queue);
        gpu.apply(options);
        gpu
    }

    fn build(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: Option<wgpu::AdapterInfo>,
        errors: Arc<Mutex<Vec<Error>>>,
        lost: Arc<Mutex<Option<String>>>,
    ) -> Gpu {
        let limits = device.limits();
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let subgroup_sizes = info
            .as_ref()
            .filter(|_| device.features().contains(wgpu::Features::SUBGROUP))
            .map(|i| (i.subgroup_min_size, i.subgroup_max_size));
        let loop_budget = info
            .as_ref()
            .is_none_or(old_lavapipe)
            .then_some(CAPPED_LOOP_BUDGET);
        let is_cpu = info
            .as_ref()
            .is_some_and(|i| i.device_type == wgpu::DeviceType::Cpu);
        let shape = if is_cpu {
            KernelShape::Cpu
        } else if subgroup_sizes.is_some() {
            KernelShape::Subgroup
        } else {
            KernelShape::Workgroup
        };
        Gpu {
            shape,
            shape_note: None,
            subgroup_sizes,
            loop_budget,
            pool: Pool::new(device.clone()),
            binding_limit: limits.max_storage_buffer_binding_size,
            device,
            queue,
            info,
            pipelines: Mutex::default(),
            errors,
            lost,
            timestamps,
            timestamp_note: None,
            workgroup_storage: limits.max_compute_workgroup_storage_size,
            caches: Mutex::default(),
        }
    }

    fn apply(&mut self, options: GpuOptions) {
        if let Some(b) = options.max_binding_bytes {
            self.binding_limit = self.binding_limit.min(b.max(256));
        }
        if options.disable_timestamps {
            self.timestamps = false;
        }
        if let Some(n) = options.max_workgroup_storage {
            self.workgroup_storage = self.workgroup_storage.min(n.max(64));
        }
        if let Some(n) = options.loop_budget {
            self.loop_budget = Some(n.clamp(1, CAPPED_LOOP_BUDGET));
        }
        if let Some(shape) = options.shape {
            self.shape = shape;
            if shape == KernelShape::Subgroup && self.subgroup_sizes.is_none() {
                self.shape = KernelShape::Workgroup;
                self.shape_note = Some(
                    "the subgroup shape was asked for, but the device has no subgroup \
                     operations (Features::SUBGROUP): using the workgroup shape"
                        .into(),
                );
            }
        }
    }

    /// The layout of the hot kernels on this context: chosen by the adapter's type (CPU
    /// adapters [`KernelShape::Cpu`], GPUs with subgroups [`KernelShape::Subgroup`], others
    /// [`KernelShape::Workgroup`]) or forced by [`GpuOptions::shape`].
    pub fn shape(&self) -> KernelShape {
        self.shape
    }

    /// Why the shape differs from the one asked for, if it does.
    pub fn shape_note(&self) -> Option<&str> {
        self.shape_note.as_deref()
    }

    /// The device's subgroup sizes (smallest, largest) where it has subgroup operations.
    pub fn subgroup_sizes(&self) -> Option<(u32, u32)> {
        self.subgroup_sizes
    }

    /// The most loop iterations (all its loops together) one invocation runs before gpucv
    /// splits the work over several dispatches: `Some` where the driver may stop an
    /// invocation's loops after 65,535 iterations
    /// (Mesa lavapipe older than 25, or a driver gpucv cannot name), or as
    /// [`GpuOptions::loop_budget`] sets it; `None` where loops run to their end.
    pub fn loop_budget(&self) -> Option<u32> {
        self.loop_budget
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

    /// Workgroup memory, in bytes, that kernels sizing their tiles by it may plan for: the
    /// adapter's limit, or less where [`GpuOptions::max_workgroup_storage`] says so.
    pub fn workgroup_storage(&self) -> u32 {
        self.workgroup_storage
    }

    /// A per-context cache of type `T`, made by `T::default()` on first use and shared by every
    /// later caller on this context. A family keeps what it builds once per device here (the
    /// FFT its plans, for example) without the core knowing the type: one value per type, so a
    /// family uses a type of its own.
    pub fn cache<T: Default + Send + Sync + 'static>(&self) -> Arc<T> {
        let mut caches = self.caches.lock().unwrap_or_else(|e| e.into_inner());
        let entry = caches
            .entry(TypeId::of::<T>())
            .or_insert_with(|| Arc::new(T::default()));
        Arc::clone(entry)
            .downcast::<T>()
            .unwrap_or_else(|_| unreachable!("the cache is keyed by the value's own type"))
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

    /// Why GPU timestamps are off although the device has them, where gpucv turned them off.
    pub fn timestamp_note(&self) -> Option<&'static str> {
        self.timestamp_note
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
    pub(crate) fn pipeline(&self, kernel: Kernel, spec: &Spec) -> Result<Arc<Pipeline>> {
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
        let (workgroup_size, written) = (pre.workgroup_size, pre.written.clone());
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
        let pipeline = Arc::new(Pipeline {
            raw: pipeline,
            kernel,
            spec: spec.clone(),
            workgroup_size,
            written,
        });
        self.pipelines
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, pipeline.clone());
        Ok(pipeline)
    }

    /// Waits for all submitted work; returns the first GPU error reported since the last call
    /// ([`Error::DeviceLost`] before any other once the device is gone).
    pub(crate) fn wait(&self) -> Result<()> {
        self.check_alive()?;
        let polled = self.device.poll(wgpu::PollType::wait_indefinitely());
        self.check_alive()?;
        polled.map_err(|e| Error::Gpu(e.to_string()))?;
        let mut errs = self.errors.lock().unwrap_or_else(|e| e.into_inner());
        if !errs.is_empty() {
            let first = errs.remove(0);
            errs.clear();
            return Err(first);
        }
        Ok(())
    }

    /// [`Error::DeviceLost`] once the device is lost (destroyed, reset by the driver, or
    /// removed); `Ok` before. Known for devices gpucv opened: on the caller's device
    /// ([`Gpu::from_wgpu`]) the device-lost callback stays the caller's.
    pub fn check_alive(&self) -> Result<()> {
        // wgpu calls the device-lost callback from a poll.
        let _ = self.device.poll(wgpu::PollType::Poll);
        match &*self.lost.lock().unwrap_or_else(|e| e.into_inner()) {
            Some(why) => Err(Error::DeviceLost(why.clone())),
            None => Ok(()),
        }
    }
}

/// Lavapipe before Mesa 25 takes timestamps in its rasteriser: once the device has drawn
/// anything, a compute pass's timestamps are written after its work and read near zero.
/// Devices gpucv opens never draw; on the caller's device (which may) they are turned off.
const OLD_LAVAPIPE_TIMESTAMPS: &str = "GPU timestamps are off: lavapipe before Mesa 25 writes \
     them in its rasteriser, so on a device that also draws they miss the compute work (Mesa 25, \
     which scripts/setup.sh installs, times it right)";

/// The typed error of a wgpu error the device reported.
fn typed(e: wgpu::Error) -> Error {
    match e {
        wgpu::Error::OutOfMemory { .. } => Error::OutOfMemory(e.to_string()),
        other => Error::Gpu(other.to_string()),
    }
}

/// Mesa's version in a driver description such as `Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)`.
pub fn mesa_version(driver_info: &str) -> Option<(u32, u32)> {
    let rest = &driver_info[driver_info.find("Mesa ")? + 5..];
    let mut parts = rest.split(|c: char| !c.is_ascii_digit());
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next().and_then(|m| m.parse().ok()).unwrap_or(0);
    Some((major, minor))
}

/// Loop iterations per invocation where loops are cut at 65,535, with room for the loops'
/// own bookkeeping.
const CAPPED_LOOP_BUDGET: u32 = 60_000;

/// Lavapipe before Mesa 25 ends an invocation's loops after about 65,535 iterations, all its
/// loops counted together; Mesa 25's runs them to the end (`tests/suite/engine.rs` checks both).
/// Lavapipe older than Mesa 25 (or whose version gpucv cannot read): it ends long loops
/// early, and its compute timestamps go through the rasteriser (see [`Gpu::timestamp_note`]).
fn old_lavapipe(info: &wgpu::AdapterInfo) -> bool {
    let lavapipe = info.name.contains("llvmpipe") || info.driver.contains("llvmpipe");
    lavapipe && mesa_version(&info.driver_info).is_none_or(|(major, _)| major < 25)
}

#[cfg(test)]
mod tests {
    #[test]
    fn device_errors_are_typed() {
        // wgpu's out-of-memory error (which lavapipe cannot be made to raise safely: under a
        // memory limit it crashes inside the driver) becomes Error::OutOfMemory.
        let oom = wgpu::Error::OutOfMemory {
            source: Box::new(std::io::Error::other("vkAllocateMemory failed")),
        };
        assert!(matches!(super::typed(oom), crate::Error::OutOfMemory(_)));
        let validation = wgpu::Error::Validation {
            source: Box::new(std::io::Error::other("bad binding")),
            description: "bad binding".into(),
        };
        assert!(matches!(super::typed(validation), crate::Error::Gpu(_)));
    }

    #[test]
    fn mesa_versions_are_read_from_the_driver_description() {
        assert_eq!(
            super::mesa_version("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"),
            Some((25, 0))
        );
        assert_eq!(
            super::mesa_version("Mesa 22.3.6 (LLVM 15.0.6)"),
            Some((22, 3))
        );
        assert_eq!(super::mesa_version("NVIDIA 550.54"), None);
    }

    #[test]
    fn gpu_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<super::Gpu>();
    }
}
