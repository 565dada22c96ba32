//! Recording: many operations into one command encoder, one `queue.submit`.
//!
//! ```no_run
//! # fn main() -> gpucv::Result<()> {
//! use gpucv::{Gpu, GpuImage, Gray, Border};
//! let gpu = Gpu::new()?;
//! let img = GpuImage::<Gray>::from_slice(&gpu, 4, 4, &[1.0; 16])?;
//! let mut rec = gpu.recorder();
//! let blurred = rec.gaussian_blur(&img, 0, 1.5, Border::Reflect101)?;
//! let edges = rec.filter2d(&blurred, &gpucv::Kernel2d::new(3, 3, vec![0., -1., 0., -1., 4., -1., 0., -1., 0.])?, Border::Replicate)?;
//! let report = rec.submit()?;          // one submit; `blurred` never left the GPU
//! let pixels = edges.download(&gpu)?;  // read back only what is needed
//! println!("{report}");
//! # Ok(()) }
//! ```
//!
//! Every operation is its own compute pass; where the device has `TIMESTAMP_QUERY` the pass
//! writes timestamps at its start and end, and [`Report`] gives each operation's GPU time.
//! The buffers a recording touches stay alive until it is submitted, then return to the pool.

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::gpu::{Gpu, Pipeline};
use crate::image::{read_mapped, GpuImage, Gray, Pixel};
use crate::kernels::{Kernel, PixelKind, Spec, SpecValue};
use crate::pool::Lease;

const QUERIES_PER_SET: u32 = 256;

/// Time of one recorded operation.
#[derive(Clone, Debug)]
pub struct OpTiming {
    /// The operation, e.g. `gaussian_blur`.
    pub label: String,
    /// GPU time between the start and the end of its pass, in milliseconds.
    pub gpu_ms: f64,
}

/// How one dispatch used the device, as [`Recorder::log_dispatches`] records it for
/// `gpucv bench`.
#[derive(Clone, Debug)]
pub struct DispatchStat {
    /// The operation's label, e.g. `stereo_sgm`.
    pub op: String,
    /// Index of the operation in the recording (of [`Report::ops`]).
    pub op_index: usize,
    /// The kernel, e.g. `stereo/aggregate_lanes`.
    pub kernel: &'static str,
    /// Its specialisation, e.g. `LANES=8 WORDS=8 lanes_subgroup`.
    pub variant: String,
    /// Invocations per workgroup.
    pub workgroup_size: [u32; 3],
    /// Workgroups dispatched.
    pub workgroups: [u32; 3],
    /// Invocations launched (workgroups times their size).
    pub invocations: u64,
    /// Bytes of the bindings the kernel only reads (the uniform included): what it may read.
    pub bound_read: u64,
    /// Bytes of the bindings the kernel writes.
    pub bound_written: u64,
    /// The most iterations one invocation's longest loop runs, where the operation states it.
    pub longest_loop: Option<u64>,
    /// Why the work is sequential along that loop, where it inherently is.
    pub sequential: Option<&'static str>,
}

impl DispatchStat {
    /// Whether the dispatch cannot keep a GPU busy: fewer than 65,536 invocations for more
    /// work than that (more than 32 bytes written per invocation: a small pyramid level with
    /// an invocation per pixel is as parallel as its work), or a loop of more than 4,096
    /// iterations that is not inherently sequential.
    pub fn gpu_hostile(&self) -> bool {
        let few = self.invocations < 65_536 && self.invocations < self.bound_written / 32;
        few || (self.sequential.is_none() && self.longest_loop.is_some_and(|n| n > 4096))
    }
}

/// What a submitted recording measured.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// One entry per operation, in recording order; empty without `TIMESTAMP_QUERY`.
    pub ops: Vec<OpTiming>,
    /// One entry per dispatch, where [`Recorder::log_dispatches`] asked for them.
    pub dispatches: Vec<DispatchStat>,
}

impl Report {
    /// Sum of the operations' GPU times.
    pub fn total_ms(&self) -> f64 {
        self.ops.iter().map(|o| o.gpu_ms).sum()
    }
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.ops.is_empty() {
            return write!(f, "(no GPU timestamps on this adapter)");
        }
        for o in &self.ops {
            writeln!(f, "{:<28} {:>9.3} ms", o.label, o.gpu_ms)?;
        }
        write!(f, "{:<28} {:>9.3} ms", "total", self.total_ms())
    }
}

/// One row band of an image operation, as the kernel's [`ImageParams`] header describes it.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ImageParams {
    pub width: u32,
    pub height: u32,
    pub dst_row0: u32,
    pub dst_base: u32,
    pub src_row0: u32,
    pub src_base: u32,
    pub border: u32,
    pub rows: u32,
    pub flags: u32,
    pub _pad: [u32; 3],
    pub border_value: [f32; 4],
}

/// `FLAG_QUAD_ROWS` of `shaders/shared/image.wgsl`.
const FLAG_QUAD_ROWS: u32 = 1;
/// `FLAG_NEAR_BORDER` of `shaders/shared/image.wgsl`.
const FLAG_NEAR_BORDER: u32 = 2;

/// How an image kernel is laid out: its workgroup tile and the rows of halo it reads.
pub(crate) struct ImageOp<'a> {
    pub label: &'a str,
    pub kernel: Kernel,
    pub spec: Spec,
    /// Output pixels per workgroup (x, y).
    pub tile: (u32, u32),
    /// Source rows read above and below each output row.
    pub halo: u32,
    /// Largest distance, in either direction, at which the kernel reads for a valid output.
    pub reach: u32,
    pub border: u32,
    pub border_value: [f32; 4],
    /// Kernel-specific uniform bytes after the header.
    pub extra: &'a [u8],
    /// Extra buffers (weights, tables), bound whole from binding 3 on.
    pub buffers: &'a [&'a wgpu::Buffer],
}

/// Records operations for one submission. Create with [`Gpu::recorder`].
pub struct Recorder<'g> {
    pub(crate) gpu: &'g Gpu,
    encoder: wgpu::CommandEncoder,
    keep: Vec<Arc<Lease>>,
    query_sets: Vec<wgpu::QuerySet>,
    labels: Vec<String>,
    log: Option<DispatchLog>,
}

/// The dispatch statistics of a recording that logs them.
#[derive(Default)]
struct DispatchLog {
    stats: Vec<DispatchStat>,
    /// Bytes read and written through each bind group made while logging.
    bound: RefCell<HashMap<wgpu::BindGroup, (u64, u64)>>,
    /// The loop statement of the next [`Recorder::run_looped`].
    next_loop: Option<(u64, Option<&'static str>)>,
}

impl Gpu {
    /// Starts a recording.
    pub fn recorder(&self) -> Recorder<'_> {
        Recorder {
            gpu: self,
            encoder: self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("gpucv.recording"),
                }),
            keep: Vec::new(),
            query_sets: Vec::new(),
            labels: Vec::new(),
            log: None,
        }
    }
}

impl Gpu {
    /// Records with `f` and submits: `gpu.recorder_with(|rec| { ...; Ok(()) })`.
    pub fn recorder_with(&self, f: impl FnOnce(&mut Recorder<'_>) -> Result<()>) -> Result<Report> {
        let mut rec = self.recorder();
        f(&mut rec)?;
        rec.submit()
    }
}

impl<'g> Recorder<'g> {
    /// The context this recording belongs to.
    pub fn gpu(&self) -> &'g Gpu {
        self.gpu
    }

    /// Number of operations recorded so far.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether nothing has been recorded.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// The encoder, for callers who append their own commands between gpucv operations.
    pub fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        &mut self.encoder
    }

    /// Keeps a buffer alive (out of the pool) until this recording is submitted.
    pub(crate) fn keep(&mut self, lease: &Arc<Lease>) {
        self.keep.push(lease.clone());
    }

    /// Checks that an operation's input belongs to this context and keeps it until submit.
    pub(crate) fn input<P: Pixel>(&mut self, img: &GpuImage<P>, what: &str) -> Result<()> {
        if !img.lease.belongs_to(&self.gpu.pool) {
            return Err(Error::param(
                "image",
                format!("the input of {what} was made on another gpucv context; upload it with this one"),
            ));
        }
        self.keep(&img.lease);
        Ok(())
    }

    /// A new image for an operation's output, kept until submit.
    pub(crate) fn output<P: Pixel>(&mut self, width: u32, height: u32) -> Result<GpuImage<P>> {
        let img = GpuImage::<P>::new(self.gpu, width, height)?;
        self.keep(&img.lease);
        Ok(img)
    }

    /// A buffer for a list that kernels append to: at least `words` words (an image of rows
    /// of 4096, as buffers are images here), its first 4 words (the counters) cleared.
    pub(crate) fn list(&mut self, words: u32) -> Result<GpuImage<Gray>> {
        const ROW: u32 = 4096;
        let list = self.output::<Gray>(ROW, words.max(4).div_ceil(ROW))?;
        self.encoder().clear_buffer(list.buffer(), 0, Some(16));
        Ok(list)
    }

    /// A read-only storage buffer holding `data` (weights, tables), kept until submit.
    pub(crate) fn storage_data(&mut self, data: &[u8]) -> Arc<Lease> {
        self.filled(data, wgpu::BufferUsages::STORAGE, "gpucv.data")
    }

    /// A uniform buffer holding `data`, kept until submit.
    pub(crate) fn uniform(&mut self, data: &[u8]) -> Arc<Lease> {
        self.filled(data, wgpu::BufferUsages::UNIFORM, "gpucv.params")
    }

    fn filled(&mut self, data: &[u8], usage: wgpu::BufferUsages, label: &str) -> Arc<Lease> {
        let lease = self.gpu.lease(
            data.len() as u64,
            usage | wgpu::BufferUsages::COPY_DST,
            label,
        );
        self.gpu.queue.write_buffer(lease.buffer(), 0, data);
        self.keep(&lease);
        lease
    }

    /// Opens a compute pass for one operation, with timestamps where available.
    fn begin_pass(&mut self, label: &str) -> wgpu::ComputePass<'_> {
        let index = self.labels.len() as u32;
        self.labels.push(label.to_string());
        let timestamps = if self.gpu.has_timestamps() {
            let set = (index * 2) / QUERIES_PER_SET;
            if set as usize == self.query_sets.len() {
                self.query_sets
                    .push(self.gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                        label: Some("gpucv.timestamps"),
                        ty: wgpu::QueryType::Timestamp,
                        count: QUERIES_PER_SET,
                    }));
            }
            let first = (index * 2) % QUERIES_PER_SET;
            Some(wgpu::ComputePassTimestampWrites {
                query_set: &self.query_sets[set as usize],
                beginning_of_pass_write_index: Some(first),
                end_of_pass_write_index: Some(first + 1),
            })
        } else {
            None
        };
        self.encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timestamps,
            })
    }

    /// Records, for every dispatch from here on, its kernel, variant, invocations, bound
    /// bytes and stated loop length ([`Report::dispatches`]): what `gpucv bench` reports.
    pub fn log_dispatches(&mut self) {
        if self.log.is_none() {
            self.log = Some(DispatchLog::default());
        }
    }

    /// As [`Recorder::run`], stating the iterations of the longest loop an invocation runs
    /// and, where the work is inherently sequential along it, why.
    pub(crate) fn run_looped(
        &mut self,
        label: &str,
        dispatches: &[(Arc<Pipeline>, wgpu::BindGroup, [u32; 3])],
        longest_loop: u64,
        sequential: Option<&'static str>,
    ) {
        if let Some(log) = &mut self.log {
            log.next_loop = Some((longest_loop, sequential));
        }
        self.run(label, dispatches);
    }

    /// Records one operation made of `(pipeline, bind group, workgroups)` dispatches.
    pub(crate) fn run(
        &mut self,
        label: &str,
        dispatches: &[(Arc<Pipeline>, wgpu::BindGroup, [u32; 3])],
    ) {
        if let Some(log) = &mut self.log {
            let op_index = self.labels.len();
            let stated = log.next_loop.take();
            for (pipeline, bind_group, groups) in dispatches {
                let per: u64 = pipeline
                    .workgroup_size
                    .iter()
                    .map(|&n| u64::from(n))
                    .product();
                let count: u64 = groups.iter().map(|&n| u64::from(n)).product();
                let (bound_read, bound_written) = log
                    .bound
                    .borrow()
                    .get(bind_group)
                    .copied()
                    .unwrap_or_default();
                log.stats.push(DispatchStat {
                    op: label.to_string(),
                    op_index,
                    kernel: pipeline.kernel.name(),
                    variant: pipeline.variant(),
                    workgroup_size: pipeline.workgroup_size,
                    workgroups: *groups,
                    invocations: per * count,
                    bound_read,
                    bound_written,
                    longest_loop: stated.map(|s| s.0),
                    sequential: stated.and_then(|s| s.1),
                });
            }
        }
        let mut pass = self.begin_pass(label);
        for (pipeline, bind_group, groups) in dispatches {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], groups[2]);
        }
    }

    /// One dispatch of an image-to-image kernel that keeps its source and its `size` output
    /// each in one storage binding (resampling: pyramids, resize, warps), over 16x16
    /// workgroups of output pixels. Binds the uniform `params`, the source, the output, then
    /// `extra`.
    pub(crate) fn whole_image_pass<P: Pixel>(
        &mut self,
        pass: WholeImage<'_>,
        src: &GpuImage<P>,
        size: (u32, u32),
        params: &[u32],
        extra: &[wgpu::BufferBinding<'_>],
    ) -> Result<GpuImage<P>> {
        let WholeImage {
            label,
            kernel,
            holds,
            block,
        } = pass;
        let limit = self.gpu.binding_limit();
        let bytes = src
            .byte_len()
            .max(u64::from(size.0) * u64::from(size.1) * u64::from(P::BYTES));
        if bytes + 16 > limit {
            return Err(Error::TooLarge {
                width: src.width().max(size.0),
                height: src.height().max(size.1),
                bytes,
                limit_name: holds,
                limit,
            });
        }
        self.input(src, label)?;
        let dst = self.output::<P>(size.0, size.1)?;
        let pipeline = self
            .gpu
            .pipeline(kernel, &whole_image_spec(P::KIND, block))?;
        let uniform = self.uniform(bytemuck::cast_slice(params));
        let mut bindings = vec![
            uniform.buffer().as_entire_buffer_binding(),
            src.binding(),
            dst.binding(),
        ];
        bindings.extend(extra.iter().cloned());
        let bind_group = self.bind_group(&pipeline, &bindings);
        self.run(
            label,
            &[(
                pipeline,
                bind_group,
                [
                    size.0.div_ceil(16 * block.0),
                    size.1.div_ceil(16 * block.1),
                    1,
                ],
            )],
        );
        Ok(dst)
    }

    /// Bind group of a pipeline's group 0 from buffer bindings numbered 0, 1, 2, ...
    pub(crate) fn bind_group(
        &self,
        pipeline: &Pipeline,
        bindings: &[wgpu::BufferBinding<'_>],
    ) -> wgpu::BindGroup {
        let group = self.make_bind_group(pipeline, bindings);
        if let Some(log) = &self.log {
            let mut bytes = (0, 0);
            for (i, b) in bindings.iter().enumerate() {
                let size = b.size.map_or(b.buffer.size() - b.offset, |s| s.get());
                if pipeline.written.contains(&(i as u32)) {
                    bytes.1 += size;
                } else {
                    bytes.0 += size;
                }
            }
            log.bound.borrow_mut().insert(group.clone(), bytes);
        }
        group
    }

    fn make_bind_group(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bindings: &[wgpu::BufferBinding<'_>],
    ) -> wgpu::BindGroup {
        let layout = pipeline.get_bind_group_layout(0);
        let entries: Vec<wgpu::BindGroupEntry<'_>> = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: wgpu::BindingResource::Buffer(b.clone()),
            })
            .collect();
        self.gpu
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("gpucv.bind"),
                layout: &layout,
                entries: &entries,
            })
    }

    /// Records an image-to-image kernel over `src` into `dst`, split into row bands where an
    /// image would exceed the storage binding limit.
    pub(crate) fn image_op<A: Pixel, B: Pixel>(
        &mut self,
        op: ImageOp<'_>,
        src: &GpuImage<A>,
        dst: &GpuImage<B>,
    ) -> Result<()> {
        src.same_size(dst, op.label)?;
        self.input(src, op.label)?;
        self.keep(&dst.lease);
        let pipeline = self.gpu.pipeline(op.kernel, &op.spec)?;
        let (w, h) = (src.width(), src.height());
        let limit = self.gpu.binding_limit();
        let align = u64::from(self.gpu.limits().min_storage_buffer_offset_alignment);
        let row_bytes = u64::from(w) * u64::from(A::BYTES.max(B::BYTES));
        // Rows per band so that the source band with its halo, plus the alignment slack,
        // fits one binding; a whole number of workgroup tiles.
        let max_rows = ((limit.saturating_sub(align + 16)) / row_bytes) as u32;
        let band = if max_rows >= h + 2 * op.halo {
            h
        } else {
            let usable = max_rows.saturating_sub(2 * op.halo);
            // A whole number of workgroup tiles where they fit (the tall tiles of the CPU
            // shapes may not: every kernel takes a partial tile, as at the image's end).
            let rows = if usable >= op.tile.1 {
                usable - usable % op.tile.1
            } else {
                usable
            };
            if rows == 0 || (op.border == 3 && op.halo > 0) {
                return Err(Error::TooLarge {
                    width: w,
                    height: h,
                    bytes: u64::from(h + 2 * op.halo) * row_bytes,
                    limit_name: if op.border == 3 {
                        "max_storage_buffer_binding_size (the wrap border cannot be split into bands; use reflect-101)"
                    } else {
                        "max_storage_buffer_binding_size"
                    },
                    limit,
                });
            }
            rows
        };
        let mut dispatches = Vec::new();
        let mut y0 = 0;
        while y0 < h {
            let rows = band.min(h - y0);
            let s0 = y0.saturating_sub(op.halo);
            let s1 = (y0 + rows + op.halo).min(h);
            let (src_binding, src_base) = src.bind_rows(self.gpu, s0, s1 - s0);
            let (dst_binding, dst_base) = dst.bind_rows(self.gpu, y0, rows);
            let header = ImageParams {
                width: w,
                height: h,
                dst_row0: y0,
                dst_base,
                src_row0: s0,
                src_base,
                border: op.border,
                rows,
                flags: if w % 4 == 0 && src_base % 4 == 0 && dst_base % 4 == 0 {
                    FLAG_QUAD_ROWS
                } else {
                    0
                } | if op.reach < w.min(h) {
                    FLAG_NEAR_BORDER
                } else {
                    0
                },
                _pad: [0; 3],
                border_value: op.border_value,
            };
            let mut bytes = bytemuck::bytes_of(&header).to_vec();
            bytes.extend_from_slice(op.extra);
            bytes.resize(bytes.len().next_multiple_of(16), 0);
            let params = self.uniform(&bytes);
            let mut bindings = vec![
                params.buffer().as_entire_buffer_binding(),
                src_binding,
                dst_binding,
            ];
            bindings.extend(op.buffers.iter().map(|b| b.as_entire_buffer_binding()));
            let bind_group = self.bind_group(&pipeline, &bindings);
            dispatches.push((
                pipeline.clone(),
                bind_group,
                [w.div_ceil(op.tile.0), rows.div_ceil(op.tile.1), 1],
            ));
            y0 += rows;
        }
        self.run(op.label, &dispatches);
        Ok(())
    }

    /// Finishes the recording, submits it once, waits, and returns the operations' GPU times.
    pub fn submit(self) -> Result<Report> {
        self.submit_async().wait()
    }

    /// Finishes the recording and submits it once, without waiting: for a render loop that
    /// checks [`Submission::is_done`] each frame. Outputs may be used in later recordings at
    /// once (the queue keeps the order).
    pub fn submit_async(mut self) -> Submission<'g> {
        let n = self.labels.len() as u32 * 2;
        let mut staging = None;
        if n > 0 && !self.query_sets.is_empty() {
            let bytes = u64::from(n) * 8;
            let resolve = self.gpu.lease(
                bytes,
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                "gpucv.timestamps.resolve",
            );
            let readback = self.gpu.lease(
                bytes,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                "gpucv.timestamps.readback",
            );
            for (i, set) in self.query_sets.iter().enumerate() {
                let first = i as u32 * QUERIES_PER_SET;
                let count = (n - first).min(QUERIES_PER_SET);
                self.encoder.resolve_query_set(
                    set,
                    0..count,
                    resolve.buffer(),
                    u64::from(first) * 8,
                );
            }
            self.encoder
                .copy_buffer_to_buffer(resolve.buffer(), 0, readback.buffer(), 0, bytes);
            self.keep(&resolve);
            staging = Some((readback, bytes));
        }
        self.gpu.queue.submit([self.encoder.finish()]);
        let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = done.clone();
        self.gpu.queue.on_submitted_work_done(move || {
            flag.store(true, std::sync::atomic::Ordering::Release);
        });
        // The pool may lend these buffers again now: later GPU work is queued after this.
        self.keep.clear();
        Submission {
            gpu: self.gpu,
            labels: std::mem::take(&mut self.labels),
            staging,
            done,
            dispatches: self.log.take().map(|l| l.stats).unwrap_or_default(),
        }
    }
}

/// A submitted recording. [`Submission::wait`] gives its [`Report`].
pub struct Submission<'g> {
    gpu: &'g Gpu,
    labels: Vec<String>,
    staging: Option<(Arc<Lease>, u64)>,
    done: Arc<std::sync::atomic::AtomicBool>,
    dispatches: Vec<DispatchStat>,
}

impl Submission<'_> {
    /// Whether the GPU has finished this work (polls the device, never blocks).
    pub fn is_done(&self) -> bool {
        let _ = self.gpu.device.poll(wgpu::PollType::Poll);
        self.done.load(std::sync::atomic::Ordering::Acquire)
    }

    /// Waits for the work and returns the operations' GPU times.
    pub fn wait(self) -> Result<Report> {
        let mut report = Report {
            dispatches: self.dispatches,
            ..Report::default()
        };
        match self.staging {
            Some((staging, bytes)) => {
                let ticks: Vec<u64> = read_mapped(self.gpu, staging.buffer(), bytes)?;
                let period_ns = f64::from(self.gpu.queue.get_timestamp_period());
                for (i, label) in self.labels.into_iter().enumerate() {
                    let (t0, t1) = (ticks[2 * i], ticks[2 * i + 1]);
                    report.ops.push(OpTiming {
                        label,
                        gpu_ms: t1.saturating_sub(t0) as f64 * period_ns * 1e-6,
                    });
                }
            }
            None => self.gpu.wait()?,
        }
        Ok(report)
    }
}

/// The kernel of a [`Recorder::whole_image_pass`], its label, and what must fit in one
/// binding (named in the error when it does not).
/// The specialisation of a [`WholeImage`] pass's kernel: the pixel type, and `BH` where an
/// invocation owns more than one row.
pub(crate) fn whole_image_spec(px: PixelKind, block: (u32, u32)) -> Spec {
    if block.1 > 1 {
        Spec::px(px).with("BH", SpecValue::U32(block.1))
    } else {
        Spec::px(px)
    }
}

pub(crate) struct WholeImage<'a> {
    pub label: &'a str,
    pub kernel: Kernel,
    pub holds: &'static str,
    /// Output pixels each invocation of the 16 x 16 workgroup owns (across, down); a kernel
    /// that owns more than one row is specialised with that number as `BH`.
    pub block: (u32, u32),
}
