//! FFT accuracy on the GPU (lavapipe in CI) against rustfft in f64.
//!
//! The error measure is the relative L2 error ||gpu - ref|| / ||ref|| over the whole output.

use crate::common::{gpu, load, random};
use gpucv::{Complex, Direction, Gpu, GpuImage, GpuOptions, Gray};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

type C = Complex64;

fn random_complex(n: usize, seed: u64) -> Vec<[f32; 2]> {
    let r = random(n, 2, 1, seed).data;
    (0..n)
        .map(|i| [r[i] / 127.5 - 1.0, r[n + i] / 127.5 - 1.0])
        .collect()
}

/// f64 transform of each row (`forward` or unnormalised inverse).
fn ref_rows(data: &mut [C], w: usize, forward: bool) {
    let mut planner = FftPlanner::<f64>::new();
    let fft = if forward {
        planner.plan_fft_forward(w)
    } else {
        planner.plan_fft_inverse(w)
    };
    for row in data.chunks_mut(w) {
        fft.process(row);
    }
}

fn ref_cols(data: &mut [C], w: usize, h: usize, forward: bool) {
    let mut t = vec![C::new(0.0, 0.0); w * h];
    for y in 0..h {
        for x in 0..w {
            t[x * h + y] = data[y * w + x];
        }
    }
    ref_rows(&mut t, h, forward);
    for y in 0..h {
        for x in 0..w {
            data[y * w + x] = t[x * h + y];
        }
    }
}

fn ref_fft2(input: &[[f32; 2]], w: usize, h: usize, forward: bool) -> Vec<C> {
    let mut d: Vec<C> = input
        .iter()
        .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
        .collect();
    ref_rows(&mut d, w, forward);
    ref_cols(&mut d, w, h, forward);
    if !forward {
        let s = 1.0 / (w * h) as f64;
        d.iter_mut().for_each(|v| *v *= s);
    }
    d
}

fn rel_l2(actual: &[[f32; 2]], expected: &[C]) -> f64 {
    assert_eq!(actual.len(), expected.len());
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (a, e) in actual.iter().zip(expected) {
        let d = C::new(f64::from(a[0]), f64::from(a[1])) - e;
        num += d.norm_sqr();
        den += e.norm_sqr();
    }
    (num / den.max(1e-300)).sqrt()
}

fn rel_l2_real(actual: &[f32], expected: &[f32]) -> f64 {
    assert_eq!(actual.len(), expected.len());
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (a, e) in actual.iter().zip(expected) {
        num += (f64::from(*a) - f64::from(*e)).powi(2);
        den += f64::from(*e).powi(2);
    }
    (num / den.max(1e-300)).sqrt()
}

fn gpu_rows(g: &Gpu, data: &[[f32; 2]], w: u32, h: u32, dir: Direction) -> Vec<[f32; 2]> {
    let img = GpuImage::<Complex>::from_slice(g, w, h, data).unwrap();
    let mut rec = g.recorder();
    let out = rec.fft_rows(&img, dir).unwrap();
    rec.submit().unwrap();
    out.download(g).unwrap()
}

/// Every length the issue lists, plus lengths that take each plan: mixed radix, four-step
/// (6000 > 4096), Bluestein in one pass (97, 1031) and in three (2053, 4093).
#[test]
fn rows_match_rustfft_at_every_listed_length() {
    let g = gpu();
    for &n in &[
        1u32, 2, 3, 5, 7, 8, 16, 97, 480, 1000, 1031, 1080, 1920, 2053, 4093, 4096, 6000,
    ] {
        let rows = 3u32;
        let input = random_complex((n * rows) as usize, u64::from(n));
        for (dir, forward) in [(Direction::Forward, true), (Direction::Inverse, false)] {
            let out = gpu_rows(g, &input, n, rows, dir);
            let mut expected: Vec<C> = input
                .iter()
                .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
                .collect();
            ref_rows(&mut expected, n as usize, forward);
            if !forward {
                expected.iter_mut().for_each(|v| *v /= f64::from(n));
            }
            let err = rel_l2(&out, &expected);
            let (passes, m) = gpucv::fft::plan_summary(g, n).unwrap();
            // f32 has a unit roundoff of 6e-8; the stated bound leaves room for log N stages
            // (Bluestein runs three transforms of its inner length).
            let tol = if m == n { 2e-6 } else { 5e-6 };
            eprintln!("length {n} {dir:?}: {passes} passes, inner {m}, relative L2 {err:.2e}");
            assert!(
                err <= tol,
                "length {n} ({passes} passes, inner {m}) {dir:?}: relative L2 error {err:.3e} > {tol:e}"
            );
        }
    }
}

/// The multi-pass plans at small sizes: a context whose FFT workgroups hold only 64 values
/// runs four-step transforms for 480 and 1000 and three-pass Bluestein for 97.
#[test]
fn multi_pass_plans_match_rustfft() {
    let g = Gpu::with_options(GpuOptions {
        max_workgroup_storage: Some(64 * 8),
        ..GpuOptions::default()
    })
    .unwrap();
    for &n in &[97u32, 480, 1000, 1080, 64, 65] {
        let input = random_complex((n * 5) as usize, u64::from(n) + 7);
        let out = gpu_rows(&g, &input, n, 5, Direction::Forward);
        let mut expected: Vec<C> = input
            .iter()
            .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
            .collect();
        ref_rows(&mut expected, n as usize, true);
        let err = rel_l2(&out, &expected);
        let (passes, _) = gpucv::fft::plan_summary(&g, n).unwrap();
        assert!(
            n <= 64 || passes > 1,
            "length {n} should need several passes"
        );
        assert!(err <= 5e-6, "length {n}: relative L2 error {err:.3e}");
    }
}

#[test]
fn fft2_1024_random_matches_rustfft_and_round_trips() {
    let g = gpu();
    let (w, h) = (1024u32, 1024u32);
    let input = random_complex((w * h) as usize, 11);
    let img = GpuImage::<Complex>::from_slice(g, w, h, &input).unwrap();
    let mut rec = g.recorder();
    let spec = rec.fft2(&img, Direction::Forward).unwrap();
    let back = rec.fft2(&spec, Direction::Inverse).unwrap();
    rec.submit().unwrap();
    let spec = spec.download(g).unwrap();
    let back = back.download(g).unwrap();
    let expected = ref_fft2(&input, w as usize, h as usize, true);
    let err = rel_l2(&spec, &expected);
    eprintln!(
        "1024x1024 forward {err:.2e}, round trip {:.2e}",
        rel_l2(
            &back,
            &input
                .iter()
                .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
                .collect::<Vec<_>>()
        )
    );
    assert!(
        err <= 2e-6,
        "1024x1024 forward: relative L2 error {err:.3e}"
    );
    let orig: Vec<C> = input
        .iter()
        .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
        .collect();
    let rt = rel_l2(&back, &orig);
    assert!(
        rt <= 1e-6,
        "1024x1024 round trip: relative L2 error {rt:.3e}"
    );
    // Parseval: sum |x|^2 = sum |X|^2 / N.
    let ex: f64 = orig.iter().map(|v| v.norm_sqr()).sum();
    let es: f64 = spec
        .iter()
        .map(|v| f64::from(v[0]).powi(2) + f64::from(v[1]).powi(2))
        .sum::<f64>()
        / f64::from(w * h);
    assert!(
        ((es - ex) / ex).abs() <= 1e-5,
        "Parseval: {ex} in the image, {es} in the spectrum"
    );
}

#[test]
fn fft2_real_photo_non_square() {
    // A real photograph (1.0 imaginary part zero), 256 x 256 and odd-sized crops of it.
    let g = gpu();
    let img = load("astronaut_256.png");
    let gray: Vec<f32> = img.data.chunks(img.channels).map(|p| p[0]).collect();
    for &(w, h) in &[(256usize, 256usize), (97, 200), (255, 7), (1, 1), (1, 3)] {
        let input: Vec<[f32; 2]> = (0..w * h)
            .map(|i| [gray[(i / w) * 256 + i % w], 0.0])
            .collect();
        let gi = GpuImage::<Complex>::from_slice(g, w as u32, h as u32, &input).unwrap();
        let mut rec = g.recorder();
        let s = rec.fft2(&gi, Direction::Forward).unwrap();
        rec.submit().unwrap();
        let err = rel_l2(&s.download(g).unwrap(), &ref_fft2(&input, w, h, true));
        assert!(err <= 2e-6, "{w}x{h}: relative L2 error {err:.3e}");
    }
}

fn rfft2_check(g: &Gpu, w: u32, h: u32, seed: u64) {
    let input: Vec<f32> = random(w as usize, h as usize, 1, seed).data;
    let img = GpuImage::<Gray>::from_slice(g, w, h, &input).unwrap();
    let mut rec = g.recorder();
    let spec = rec.rfft2(&img).unwrap();
    let back = rec.irfft2(&spec, w).unwrap();
    rec.submit().unwrap();
    assert_eq!((spec.width(), spec.height()), (w / 2 + 1, h));
    let complex: Vec<[f32; 2]> = input.iter().map(|&v| [v, 0.0]).collect();
    let full = ref_fft2(&complex, w as usize, h as usize, true);
    let half = (w / 2 + 1) as usize;
    let expected: Vec<C> = (0..h as usize * half)
        .map(|i| full[(i / half) * w as usize + i % half])
        .collect();
    let err = rel_l2(&spec.download(g).unwrap(), &expected);
    eprintln!("rfft2 {w}x{h}: {err:.2e}");
    assert!(err <= 2e-6, "rfft2 {w}x{h}: relative L2 error {err:.3e}");
    let rt = rel_l2_real(&back.download(g).unwrap(), &input);
    if w * h < 300_000 {
        let mut rec = g.recorder();
        let all = rec.fft2_real(&img).unwrap();
        rec.submit().unwrap();
        let e = rel_l2(&all.download(g).unwrap(), &full);
        assert!(e <= 2e-6, "fft2_real {w}x{h}: relative L2 error {e:.3e}");
    }
    assert!(
        rt <= 1e-6,
        "irfft2(rfft2) {w}x{h}: relative L2 error {rt:.3e}"
    );
}

#[test]
fn rfft2_matches_rustfft_and_inverts() {
    let g = gpu();
    for &(w, h) in &[
        (1920u32, 1080u32),
        (1000, 1000),
        (480, 97),
        (97, 480),
        (7, 3),
        (2, 1),
        (1, 1),
        (1, 2),
        (3, 1),
    ] {
        rfft2_check(g, w, h, u64::from(w * 31 + h));
    }
}

#[test]
fn rfft2_multi_pass_plans() {
    let g = Gpu::with_options(GpuOptions {
        max_workgroup_storage: Some(64 * 8),
        ..GpuOptions::default()
    })
    .unwrap();
    for &(w, h) in &[(97u32, 130u32), (130, 97), (64, 65)] {
        rfft2_check(&g, w, h, u64::from(w + h));
    }
}

#[test]
fn fft2_4096_matches_rustfft() {
    let g = gpu();
    let n = 4096u32;
    let input = random_complex((n * n) as usize, 5);
    let img = GpuImage::<Complex>::from_slice(g, n, n, &input).unwrap();
    let mut rec = g.recorder();
    let spec = rec.fft2(&img, Direction::Forward).unwrap();
    rec.submit().unwrap();
    let err = rel_l2(
        &spec.download(g).unwrap(),
        &ref_fft2(&input, n as usize, n as usize, true),
    );
    eprintln!("4096x4096 forward {err:.2e}");
    assert!(err <= 5e-6, "4096x4096: relative L2 error {err:.3e}");
}

#[test]
fn fft_cols_match_rustfft() {
    let g = gpu();
    let (w, h) = (37u32, 1080u32);
    let input = random_complex((w * h) as usize, 3);
    let img = GpuImage::<Complex>::from_slice(g, w, h, &input).unwrap();
    let mut rec = g.recorder();
    let out = rec.fft_cols(&img, Direction::Forward).unwrap();
    rec.submit().unwrap();
    let mut expected: Vec<C> = input
        .iter()
        .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
        .collect();
    ref_cols(&mut expected, w as usize, h as usize, true);
    let err = rel_l2(&out.download(g).unwrap(), &expected);
    assert!(err <= 2e-6, "columns of 1080: relative L2 error {err:.3e}");
}

/// The GPU shape of the FFT passes (as many invocations as a stage has butterflies, few
/// transforms per workgroup, reads across neighbouring transforms) against rustfft on
/// lavapipe: every plan (one pass, four-step, Bluestein in one and three passes), the real
/// transforms, and more invocations per pass than the CPU shape launches.
#[test]
fn gpu_shaped_passes_match_rustfft() {
    let wide = Gpu::with_options(GpuOptions {
        shape: Some(gpucv::KernelShape::Workgroup),
        ..GpuOptions::default()
    })
    .unwrap();
    for &n in &[1u32, 7, 16, 97, 480, 1000, 1024, 1920, 4093, 6000] {
        let input = random_complex((n * 3) as usize, u64::from(n) + 11);
        let out = gpu_rows(&wide, &input, n, 3, Direction::Forward);
        let mut expected: Vec<C> = input
            .iter()
            .map(|v| C::new(f64::from(v[0]), f64::from(v[1])))
            .collect();
        ref_rows(&mut expected, n as usize, true);
        let (_, m) = gpucv::fft::plan_summary(&wide, n).unwrap();
        let tol = if m == n { 2e-6 } else { 5e-6 };
        let err = rel_l2(&out, &expected);
        assert!(err <= tol, "length {n}: relative L2 error {err:.3e}");
    }
    for &(w, h) in &[(1024u32, 64u32), (97, 480), (7, 3)] {
        rfft2_check(&wide, w, h, u64::from(w + 3 * h));
    }
    // A 1024-column pass: the CPU shape packs 4 transforms in 64 invocations, the GPU shape
    // gives each transform 128 (its radix-8 stages have 128 butterflies).
    let invocations = |g: &Gpu| {
        let img = GpuImage::<Complex>::from_slice(g, 1024, 64, &random_complex(65536, 3)).unwrap();
        let mut rec = g.recorder();
        rec.log_dispatches();
        rec.fft_rows(&img, Direction::Forward).unwrap();
        let report = rec.submit().unwrap();
        report.dispatches.iter().map(|d| d.invocations).sum::<u64>()
    };
    assert_eq!(invocations(gpu()), 16 * 64);
    assert_eq!(invocations(&wide), 64 * 128);
}
