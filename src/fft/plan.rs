//! FFT plans: how a transform of one length is split into passes of `shaders/fft/axis_pass`,
//! with the tables (twiddles, chirp, chirp spectrum) computed once in f64 and kept on the GPU.
//!
//! * A length whose prime factors are 2, 3, 5 and 7 and that fits one workgroup's memory runs
//!   in one pass (radices 16, 8, 4, 2, 7, 5, 3).
//! * A longer such length N = M1 * M2 runs as a four-step FFT: M2 transforms of length M1
//!   with a twiddle, then M1 of length M2, through a temporary buffer (two passes).
//! * Any other length runs Bluestein's algorithm with an inner length M >= 2N - 1 that is
//!   7-smooth: one pass when M fits workgroup memory, otherwise three.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::kernels::{Spec, SpecValue};

/// Stages a workgroup can run (`R0..R11` of the kernel).
pub(crate) const MAX_STAGES: usize = 12;

/// One in-workgroup transform: its length, radices and tiling.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Shape {
    pub n: u32,
    pub radices: Vec<u32>,
    /// Transforms per workgroup.
    pub count: u32,
    /// Invocations per workgroup.
    pub wg: u32,
}

impl Shape {
    /// The workgroup of a transform of length `n` with `cap` complex values of workgroup
    /// memory. `wide` is the GPU shape: as many invocations as the widest stage has
    /// butterflies (up to 256) and as few transforms per workgroup as keep it busy, so that a
    /// 1024x1024 pass launches 131,072 invocations rather than 16,384. The CPU shape (lavapipe)
    /// packs the workgroup memory with transforms and runs 64 invocations (fewer fibres to
    /// switch at each barrier).
    pub fn new(n: u32, cap: u32, wide: bool) -> Option<Shape> {
        let radices = radices(n)?;
        if radices.len() > MAX_STAGES || n > cap.max(1) {
            return None;
        }
        let (count, wg) = if wide {
            let count = (256 / n).clamp(1, (cap / n).max(1));
            let smallest = radices.iter().copied().min().unwrap_or(1);
            let butterflies = count * n / smallest;
            (count, butterflies.next_power_of_two().clamp(32, 256))
        } else {
            let count = (cap / n).clamp(1, 64);
            (count, (count * n).next_power_of_two().clamp(8, 64))
        };
        Some(Shape {
            n,
            radices,
            count,
            wg,
        })
    }

    /// The kernel specialisation for a pass with these modes and flags.
    pub fn spec(&self, load: u32, store: u32, flags: u32) -> Spec {
        const NAMES: [&str; MAX_STAGES] = [
            "R0", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9", "R10", "R11",
        ];
        let mut spec = Spec::plain()
            .with("N", SpecValue::U32(self.n))
            .with("COUNT", SpecValue::U32(self.count))
            .with("WG", SpecValue::U32(self.wg))
            .with("NSTAGES", SpecValue::U32(self.radices.len() as u32))
            .with("LOAD_MODE", SpecValue::U32(load))
            .with("STORE_MODE", SpecValue::U32(store))
            .with("FLAGS", SpecValue::U32(flags));
        for (i, name) in NAMES.iter().enumerate() {
            let r = self.radices.get(i).copied().unwrap_or(1);
            spec = spec.with(name, SpecValue::U32(r));
        }
        spec
    }

    /// Where the forward (decimation-in-frequency) stages leave frequency `k`.
    pub fn position(&self, k: u32) -> u32 {
        let (mut pos, mut rem, mut span) = (0, k, self.n);
        for &r in &self.radices {
            let m = span / r;
            pos += (rem % r) * m;
            rem /= r;
            span = m;
        }
        pos
    }
}

/// Radices for `n` if its prime factors are 2, 3, 5 and 7 (empty for n = 1).
pub(crate) fn radices(mut n: u32) -> Option<Vec<u32>> {
    if n == 0 {
        return None;
    }
    let mut twos = 0usize;
    while n.is_multiple_of(2) {
        n /= 2;
        twos += 1;
    }
    // The fewest stages of radix 16 at most, as even as possible: 2^10 = 16 * 8 * 8.
    let stages = twos.div_ceil(4);
    let mut out: Vec<u32> = (0..stages)
        .map(|i| 1 << (twos / stages + usize::from(i < twos % stages)))
        .collect();
    for p in [7, 5, 3] {
        while n.is_multiple_of(p) {
            n /= p;
            out.push(p);
        }
    }
    (n == 1).then_some(out)
}

fn smooth_at_least(n: u64) -> u64 {
    (n..)
        .find(|&m| m <= u64::from(u32::MAX) && radices(m as u32).is_some())
        .unwrap_or(n)
}

/// The split of a 7-smooth `n` into `m1 * m2`, both fitting `cap`, closest to balanced.
fn split(n: u32, cap: u32, wide: bool) -> Option<(Shape, Shape)> {
    let mut best: Option<(u32, u32)> = None;
    for m1 in 2..=cap.min(n / 2) {
        if !n.is_multiple_of(m1) || n / m1 > cap {
            continue;
        }
        let m2 = n / m1;
        let worse = |b: (u32, u32)| b.0.abs_diff(b.1) > m1.abs_diff(m2);
        if best.is_none_or(worse) {
            best = Some((m1, m2));
        }
    }
    let (m1, m2) = best?;
    Some((Shape::new(m1, cap, wide)?, Shape::new(m2, cap, wide)?))
}

/// How an axis transform is carried out.
#[derive(Debug)]
pub(crate) enum Layout {
    /// One pass in workgroup memory.
    Single(Shape),
    /// Two passes: M2 transforms of length M1, then M1 of length M2.
    FourStep(Shape, Shape),
    /// Bluestein in one pass of inner length M.
    Bluestein(Shape),
    /// Bluestein with an inner four-step transform of length M = M1 * M2 (three passes).
    BluesteinFourStep(Shape, Shape),
}

/// A cached plan for one transform length.
#[derive(Debug)]
pub(crate) struct AxisPlan {
    pub n: u32,
    /// Inner length: n, or Bluestein's M.
    pub m: u32,
    pub layout: Layout,
    pub tables: wgpu::Buffer,
    /// Offsets (in complex values) of the stage twiddles of the first and second shape.
    pub tw: [u32; 2],
    pub big: u32,
    pub chirp: u32,
    pub bhat: u32,
}

impl AxisPlan {
    /// Number of passes over memory.
    pub fn passes(&self) -> usize {
        match self.layout {
            Layout::Single(_) | Layout::Bluestein(_) => 1,
            Layout::FourStep(..) => 2,
            Layout::BluesteinFourStep(..) => 3,
        }
    }
}

/// The layout gpucv uses for length `n` with `cap` complex values per workgroup, in the GPU
/// shape where `wide` (see [`Shape::new`]).
pub(crate) fn layout(n: u32, cap: u32, wide: bool) -> Result<(Layout, u32)> {
    if n == 0 {
        return Err(Error::param(
            "FFT length",
            "a transform needs at least one value",
        ));
    }
    if radices(n).is_some() {
        if let Some(s) = Shape::new(n, cap, wide) {
            return Ok((Layout::Single(s), n));
        }
        if let Some((a, b)) = split(n, cap, wide) {
            return Ok((Layout::FourStep(a, b), n));
        }
    }
    let m = smooth_at_least(2 * u64::from(n) - 1);
    let too_long = || {
        Error::param(
            "FFT length",
            format!(
                "a length of {n} needs an inner transform of {m}, more than this adapter's \
                 {cap} x {cap} values of workgroup memory allow"
            ),
        )
    };
    let m = u32::try_from(m).map_err(|_| too_long())?;
    if let Some(s) = Shape::new(m, cap, wide) {
        return Ok((Layout::Bluestein(s), m));
    }
    let (a, b) = split(m, cap, wide).ok_or_else(too_long)?;
    Ok((Layout::BluesteinFourStep(a, b), m))
}

fn unit(turns: f64) -> [f32; 2] {
    let a = -2.0 * std::f64::consts::PI * turns;
    [a.cos() as f32, a.sin() as f32]
}

/// exp(-2 pi i e / n) for e in 0..n.
fn roots(n: u32) -> Vec<[f32; 2]> {
    (0..n).map(|e| unit(f64::from(e) / f64::from(n))).collect()
}

fn build(gpu: &Gpu, n: u32) -> Result<AxisPlan> {
    let wide = gpu.shape() != crate::gpu::KernelShape::Cpu;
    let (layout, m) = layout(n, workgroup_cap(gpu), wide)?;
    let mut table: Vec<[f32; 2]> = Vec::new();
    let mut tw = [0u32; 2];
    let (mut big, mut chirp, mut bhat) = (0u32, 0u32, 0u32);
    let shapes: Vec<Shape> = match &layout {
        Layout::Single(s) | Layout::Bluestein(s) => vec![s.clone()],
        Layout::FourStep(a, b) | Layout::BluesteinFourStep(a, b) => vec![a.clone(), b.clone()],
    };
    for (i, s) in shapes.iter().enumerate() {
        tw[i] = table.len() as u32;
        table.extend(roots(s.n));
    }
    if shapes.len() == 2 {
        big = table.len() as u32;
        table.extend(roots(m));
    }
    if matches!(layout, Layout::Bluestein(_) | Layout::BluesteinFourStep(..)) {
        // chirp c[j] = exp(-pi i j^2 / n), with j^2 reduced mod 2n in integers for accuracy.
        let two_n = 2 * u64::from(n);
        let phase = |j: u64| ((j * j) % two_n) as f64 / two_n as f64;
        chirp = table.len() as u32;
        table.extend((0..u64::from(n)).map(|j| unit(phase(j))));
        // b[j] = conj(c[j]) at j and M - j; its spectrum over M, divided by M for the inverse.
        let mut b = vec![rustfft::num_complex::Complex64::new(0.0, 0.0); m as usize];
        for j in 0..u64::from(n) {
            let a = 2.0 * std::f64::consts::PI * phase(j);
            let v = rustfft::num_complex::Complex64::new(a.cos(), a.sin());
            b[j as usize] = v;
            if j > 0 {
                b[m as usize - j as usize] = v;
            }
        }
        rustfft::FftPlanner::<f64>::new()
            .plan_fft_forward(m as usize)
            .process(&mut b);
        let scale = 1.0 / f64::from(m);
        let at = |k: u32| {
            let v = b[k as usize] * scale;
            [v.re as f32, v.im as f32]
        };
        bhat = table.len() as u32;
        match &layout {
            Layout::Bluestein(s) => {
                // Stored where the forward stages leave each frequency.
                let mut perm = vec![[0f32; 2]; m as usize];
                for k in 0..m {
                    perm[s.position(k) as usize] = at(k);
                }
                table.extend(perm);
            }
            Layout::BluesteinFourStep(a, s2) => {
                // Row k1 of the second pass holds frequencies k1 + M1 * k2.
                let mut perm = vec![[0f32; 2]; m as usize];
                for k1 in 0..a.n {
                    for k2 in 0..s2.n {
                        perm[(k1 * s2.n + s2.position(k2)) as usize] = at(k1 + a.n * k2);
                    }
                }
                table.extend(perm);
            }
            _ => unreachable!(),
        }
    }
    let bytes: &[u8] = bytemuck::cast_slice(&table);
    let tables = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("gpucv.fft.tables"),
        size: (bytes.len() as u64).next_multiple_of(16).max(16),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    gpu.queue.write_buffer(&tables, 0, bytes);
    Ok(AxisPlan {
        n,
        m,
        layout,
        tables,
        tw,
        big,
        chirp,
        bhat,
    })
}

/// The FFT's per-context cache (in [`Gpu::cache`]): one plan per transform length.
#[derive(Default)]
struct Plans(Mutex<HashMap<u32, Arc<AxisPlan>>>);

/// The most complex values one FFT workgroup holds: what the workgroup memory the context
/// allows (8 bytes a value) holds, at most 8,192.
fn workgroup_cap(gpu: &Gpu) -> u32 {
    (gpu.workgroup_storage() / 8).clamp(8, 8192)
}

impl Gpu {
    /// The plan for transforms of length `n`, made once per context.
    pub(crate) fn fft_plan(&self, n: u32) -> Result<Arc<AxisPlan>> {
        let plans = self.cache::<Plans>();
        if let Some(p) = plans.0.lock().unwrap().get(&n) {
            return Ok(p.clone());
        }
        let plan = Arc::new(build(self, n)?);
        let kept = plans.0.lock().unwrap().entry(n).or_insert(plan).clone();
        Ok(kept)
    }
}

/// Specialisations of `fft/axis_pass` for the validation test: the shapes of a spread of
/// lengths, with the workgroup memory of lavapipe (4,096 complex values).
pub(crate) fn validation_specs() -> Vec<Spec> {
    let mut specs: Vec<Spec> = Vec::new();
    let sizes = (1..=64).chain([
        97, 125, 243, 343, 480, 1000, 1024, 1080, 1920, 2048, 2187, 4096, 4093,
    ]);
    for (n, wide) in sizes.flat_map(|n| [(n, false), (n, true)]) {
        if let Ok((layout, _)) = layout(n, 4096, wide) {
            let shapes = match &layout {
                Layout::Single(s) | Layout::Bluestein(s) => vec![s.clone()],
                Layout::FourStep(a, b) | Layout::BluesteinFourStep(a, b) => {
                    vec![a.clone(), b.clone()]
                }
            };
            for s in shapes {
                // Every shape in the plain complex pass; the modes and flags of the real
                // transforms, four-step and Bluestein passes on a few shapes.
                let mut combos = vec![(0, 0, 0)];
                if [1, 7, 97, 480, 1000, 4093].contains(&n) {
                    combos.extend([
                        (1, 0, 0),
                        (2, 0, 0),
                        (3, 0, 16),
                        (0, 0, 48),
                        (4, 2, 0),
                        (2, 0, 11),
                        (0, 0, 52),
                        (0, 0, 53),
                        (0, 0, 12),
                        (0, 2, 34),
                        (0, 1, 0),
                    ]);
                }
                for (load, store, flags) in combos {
                    let spec = s.spec(load, store, flags);
                    if !specs.contains(&spec) {
                        specs.push(spec);
                    }
                }
            }
        }
    }
    specs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radices_cover_smooth_numbers() {
        assert_eq!(radices(1), Some(vec![]));
        assert_eq!(radices(4096), Some(vec![16, 16, 16]));
        assert_eq!(radices(1024), Some(vec![16, 8, 8]));
        assert_eq!(radices(32), Some(vec![8, 4]));
        assert_eq!(radices(2), Some(vec![2]));
        assert_eq!(radices(1000), Some(vec![8, 5, 5, 5]));
        assert_eq!(radices(1080), Some(vec![8, 5, 3, 3, 3]));
        assert_eq!(radices(97), None);
        for n in 1..5000u32 {
            if let Some(r) = radices(n) {
                assert_eq!(r.iter().product::<u32>(), n);
            }
        }
    }

    #[test]
    fn positions_are_a_permutation() {
        for n in [1, 2, 8, 12, 1000, 2187] {
            let s = Shape::new(n, 4096, false).unwrap();
            let mut seen = vec![false; n as usize];
            for k in 0..n {
                seen[s.position(k) as usize] = true;
            }
            assert!(seen.iter().all(|&b| b), "n = {n}");
        }
    }

    #[test]
    fn every_length_to_8192_has_a_layout() {
        for (n, wide) in (1..=8192).flat_map(|n| [(n, false), (n, true)]) {
            let (l, m) = layout(n, 4096, wide).unwrap();
            assert!(m >= n);
            if let Layout::Bluestein(_) | Layout::BluesteinFourStep(..) = l {
                assert!(m >= 2 * n - 1);
            }
        }
    }
}
