//! Recording an axis transform: the passes of a plan over a source and a destination buffer,
//! through pooled temporaries, in chunks of transforms that fit the binding and dispatch limits.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::kernels::Kernel;
use crate::pool::Lease;
use crate::recording::Recorder;

use super::plan::{AxisPlan, Layout, Shape};
use super::Direction;

/// How a side of a pass reads or writes its elements (`MODE_*` of `fft/axis_pass.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    Complex = 0,
    Real = 1,
    /// Rows 2t and 2t + 1 of a real image as one complex row.
    RealPair = 2,
    /// The half spectra of rows from the spectra of packed row pairs (load only).
    SplitPair = 3,
    /// The full spectrum of a packed row pair from two half-spectrum rows (load only).
    MergePair = 4,
}

const F_CHIRP_IN: u32 = 1;
const F_CHIRP_OUT: u32 = 2;
const F_TWIDDLE_OUT: u32 = 4;
const F_CONVOLVE: u32 = 8;
const F_LO_FAST_IN: u32 = 16;
const F_LO_FAST_OUT: u32 = 32;

/// One side of a job: element (t, n) is at `off + t * st + n * sn` (pair modes: `st` is the
/// row length of the paired buffer).
#[derive(Clone, Copy)]
pub(crate) struct Side<'a> {
    pub buffer: &'a wgpu::Buffer,
    /// Bytes of the buffer to bind.
    pub bytes: u64,
    pub off: u32,
    pub st: u32,
    pub sn: u32,
    pub mode: Mode,
}

/// A batch of `batch` transforms of the plan's length from `src` to `dst`.
pub(crate) struct AxisJob<'a> {
    pub src: Side<'a>,
    pub dst: Side<'a>,
    pub batch: u32,
    pub dir: Direction,
    pub scale: f32,
    /// For the pair modes: rows and width of the real image.
    pub pair_rows: u32,
    pub pair_width: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuSide {
    off: u32,
    st: u32,
    sn: u32,
    t0: u32,
    nb: u32,
    ni: u32,
    valid: u32,
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    src: GpuSide,
    dst: GpuSide,
    batch: u32,
    tl: u32,
    th: u32,
    _flags: u32,
    pr_rows: u32,
    pr_w: u32,
    _pad: u32,
    dir: f32,
    tw_off: u32,
    big_off: u32,
    chirp_off: u32,
    bhat_off: u32,
    bhat_stride: u32,
    scale: f32,
    chirp_sign: f32,
    big_sign: f32,
}

/// Which buffer a pass side uses.
#[derive(Clone, Copy)]
enum Buf {
    Src,
    Dst,
    Temp(usize),
}

/// One pass of a chunk.
struct PassDesc<'s> {
    shape: &'s Shape,
    tw: u32,
    src: (Buf, GpuSide),
    dst: (Buf, GpuSide),
    /// Transforms along `lo` (within a workgroup) and along `hi` (workgroup rows).
    lo_count: u32,
    hi_count: u32,
    tl: u32,
    th: u32,
    flags: u32,
    dir: f32,
    big_sign: f32,
    bhat_stride: u32,
    scale: f32,
}

fn side(s: &Side<'_>, t0: u32, nb: u32, ni: u32, valid: u32) -> GpuSide {
    GpuSide {
        off: s.off,
        st: s.st,
        sn: s.sn,
        t0,
        nb,
        ni,
        valid,
        _pad: 0,
    }
}

fn temp_side(m: u32, nb: u32, ni: u32) -> GpuSide {
    GpuSide {
        off: 0,
        st: m,
        sn: 1,
        t0: 0,
        nb,
        ni,
        valid: m,
        _pad: 0,
    }
}

fn sign(dir: Direction) -> f32 {
    match dir {
        Direction::Forward => -1.0,
        Direction::Inverse => 1.0,
    }
}

impl Recorder<'_> {
    /// Records `job` with `plan` as one operation (one compute pass, one timing).
    pub(crate) fn fft_axis<'p>(
        &mut self,
        label: &str,
        plan: &'p AxisPlan,
        job: &AxisJob<'_>,
    ) -> Result<()> {
        let limit = self.gpu.binding_limit();
        for s in [&job.src, &job.dst] {
            if s.bytes > limit {
                return Err(Error::param(
                    "image",
                    format!(
                        "the FFT keeps a whole image in one storage binding; {} bytes exceed this adapter's max_storage_buffer_binding_size of {limit}",
                        s.bytes
                    ),
                ));
            }
        }
        let (n, m) = (plan.n, plan.m);
        let dir = sign(job.dir);
        // Chunks of transforms: temporaries of `chunk * m` values must fit one binding, and
        // a dispatch has at most 65,535 workgroups per dimension.
        let temps = match plan.layout {
            Layout::Single(_) | Layout::Bluestein(_) => 0,
            Layout::FourStep(..) => 1,
            Layout::BluesteinFourStep(..) => 2,
        };
        let chunk = match &plan.layout {
            Layout::Single(s) | Layout::Bluestein(s) => job.batch.min(65_535 * s.count),
            _ => {
                let per = u64::from(m) * 8;
                let fit = (limit / per).min(65_535) as u32;
                if fit == 0 {
                    return Err(Error::param(
                        "FFT length",
                        format!("a transform of length {n} does not fit one storage binding"),
                    ));
                }
                job.batch.min(fit)
            }
        };
        let temp_bytes = u64::from(chunk) * u64::from(m) * 8;
        let temp_leases: Vec<Arc<Lease>> = (0..temps)
            .map(|_| {
                let bytes = temp_bytes;
                let lease = self
                    .gpu
                    .lease(bytes, wgpu::BufferUsages::STORAGE, "gpucv.fft.temp");
                self.keep(&lease);
                lease
            })
            .collect();
        let chirp_sign = -dir; // forward: the chirp as stored; inverse: its conjugate
        let src_fast = |s: &Side<'_>| if s.sn != 1 { F_LO_FAST_IN } else { 0 };
        let dst_fast = |s: &Side<'_>| if s.sn != 1 { F_LO_FAST_OUT } else { 0 };
        let mut dispatches = Vec::new();
        let mut t0 = 0;
        while t0 < job.batch {
            let c = chunk.min(job.batch - t0);
            // The first pass of a four-step plan: M2 transforms of length M1 over the column
            // view (logical index n1 * M2 + n2) of each source transform, twiddled into a
            // temporary; `extra` adds Bluestein's chirp.
            let column_pass =
                |a: &'p Shape, m2: u32, extra: u32, dir: f32, big_sign: f32| PassDesc {
                    shape: a,
                    tw: plan.tw[0],
                    src: (Buf::Src, side(&job.src, t0, 1, m2, n)),
                    dst: (Buf::Temp(0), temp_side(m, 1, m2)),
                    lo_count: m2,
                    hi_count: c,
                    tl: 0,
                    th: 1,
                    flags: extra
                        | F_TWIDDLE_OUT
                        | F_LO_FAST_OUT
                        | (F_LO_FAST_IN * u32::from(job.src.sn == 1)),
                    dir,
                    big_sign,
                    bhat_stride: 0,
                    scale: 1.0,
                };
            let passes: Vec<PassDesc<'p>> = match &plan.layout {
                Layout::Single(s) | Layout::Bluestein(s) => {
                    let bluestein = matches!(plan.layout, Layout::Bluestein(_));
                    vec![PassDesc {
                        shape: s,
                        tw: plan.tw[0],
                        src: (Buf::Src, side(&job.src, t0, 0, 1, n)),
                        dst: (Buf::Dst, side(&job.dst, t0, 0, 1, n)),
                        lo_count: c,
                        hi_count: 1,
                        tl: 1,
                        th: 0,
                        flags: src_fast(&job.src)
                            | dst_fast(&job.dst)
                            | if bluestein {
                                F_CHIRP_IN | F_CHIRP_OUT | F_CONVOLVE
                            } else {
                                0
                            },
                        // Bluestein's inner transforms run forward then inverse whatever `dir`.
                        dir: if bluestein { -1.0 } else { dir },
                        big_sign: 1.0,
                        bhat_stride: 0,
                        scale: job.scale,
                    }]
                }
                Layout::FourStep(a, b) => {
                    let (m1, m2) = (a.n, b.n);
                    vec![
                        column_pass(a, m2, 0, dir, -dir),
                        PassDesc {
                            shape: b,
                            tw: plan.tw[1],
                            src: (Buf::Temp(0), temp_side(m, m2, 1)),
                            dst: (Buf::Dst, side(&job.dst, t0, 1, m1, n)),
                            lo_count: m1,
                            hi_count: c,
                            tl: 0,
                            th: 1,
                            flags: F_LO_FAST_OUT * u32::from(job.dst.sn == 1),
                            dir,
                            big_sign: 1.0,
                            bhat_stride: 0,
                            scale: job.scale,
                        },
                    ]
                }
                Layout::BluesteinFourStep(a, b) => {
                    let m2 = b.n;
                    vec![
                        column_pass(a, m2, F_CHIRP_IN, -1.0, 1.0),
                        PassDesc {
                            shape: b,
                            tw: plan.tw[1],
                            src: (Buf::Temp(0), temp_side(m, m2, 1)),
                            dst: (Buf::Temp(1), temp_side(m, m2, 1)),
                            lo_count: a.n,
                            hi_count: c,
                            tl: 0,
                            th: 1,
                            flags: F_CONVOLVE | F_TWIDDLE_OUT,
                            dir: -1.0,
                            big_sign: -1.0,
                            bhat_stride: m2,
                            scale: 1.0,
                        },
                        PassDesc {
                            shape: a,
                            tw: plan.tw[0],
                            src: (Buf::Temp(1), temp_side(m, 1, m2)),
                            dst: (Buf::Dst, side(&job.dst, t0, 1, m2, n)),
                            lo_count: m2,
                            hi_count: c,
                            tl: 0,
                            th: 1,
                            flags: F_CHIRP_OUT
                                | F_LO_FAST_IN
                                | (F_LO_FAST_OUT * u32::from(job.dst.sn == 1)),
                            dir: 1.0,
                            big_sign: 1.0,
                            bhat_stride: 0,
                            scale: job.scale,
                        },
                    ]
                }
            };
            let last = passes.len() - 1;
            for (i, p) in passes.into_iter().enumerate() {
                let load = if i == 0 { job.src.mode } else { Mode::Complex };
                let store = if i == last {
                    job.dst.mode
                } else {
                    Mode::Complex
                };
                // In the CPU shape (lavapipe) reading each transform's elements in turn beats
                // reading across neighbouring transforms; GPUs want the latter (coalescing).
                let flags = if self.gpu.shape() == crate::gpu::KernelShape::Cpu {
                    p.flags & !(F_LO_FAST_IN | F_LO_FAST_OUT)
                } else {
                    p.flags
                };
                let spec = p.shape.spec(load as u32, store as u32, flags);
                let pipeline = self.gpu.pipeline(Kernel::FftAxisPass, &spec)?;
                let params = Params {
                    src: p.src.1,
                    dst: p.dst.1,
                    batch: p.lo_count,
                    tl: p.tl,
                    th: p.th,
                    _flags: flags,
                    pr_rows: job.pair_rows,
                    pr_w: job.pair_width,
                    _pad: 0,
                    dir: p.dir,
                    tw_off: p.tw,
                    big_off: plan.big,
                    chirp_off: plan.chirp,
                    bhat_off: plan.bhat,
                    bhat_stride: p.bhat_stride,
                    scale: p.scale,
                    chirp_sign,
                    big_sign: p.big_sign,
                };
                let uniform = self.uniform(bytemuck::bytes_of(&params));
                let bind = |b: Buf| -> wgpu::BufferBinding<'_> {
                    match b {
                        Buf::Src => binding(job.src.buffer, job.src.bytes),
                        Buf::Dst => binding(job.dst.buffer, job.dst.bytes),
                        Buf::Temp(i) => binding(temp_leases[i].buffer(), temp_bytes),
                    }
                };
                let bind_group = self.bind_group(
                    &pipeline,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        bind(p.src.0),
                        bind(p.dst.0),
                        plan.tables.as_entire_buffer_binding(),
                    ],
                );
                let groups = [p.lo_count.div_ceil(p.shape.count), p.hi_count, 1];
                dispatches.push((pipeline, bind_group, groups));
            }
            t0 += c;
        }
        self.run(label, &dispatches);
        Ok(())
    }
}

fn binding(buffer: &wgpu::Buffer, bytes: u64) -> wgpu::BufferBinding<'_> {
    wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: std::num::NonZeroU64::new(bytes.next_multiple_of(4).max(4)),
    }
}
