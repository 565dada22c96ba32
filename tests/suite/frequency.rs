//! Frequency-domain filtering on the GPU against independent references: the spatial
//! `filter2d` (GPU and CPU), and spectra computed with rustfft in f64 on the CPU.

use crate::common::{download_gray, gpu, load, random, upload_gray};
use gpucv::cpu::{self, CpuImage};
use gpucv::fft::{Pass, SpectrumView};
use gpucv::{Border, Error, Kernel2d};
use rustfft::num_complex::Complex64 as C;

fn camera() -> CpuImage {
    let img = load("camera_256.png");
    let data = img.data.chunks(img.channels).map(|p| p[0]).collect();
    CpuImage::new(img.width, img.height, 1, data)
}

fn astronaut() -> CpuImage {
    let img = load("astronaut_256.png");
    let data = img
        .data
        .chunks(img.channels)
        .map(|p| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2])
        .collect();
    CpuImage::new(img.width, img.height, 1, data)
}

fn crop(img: &CpuImage, w: usize, h: usize) -> CpuImage {
    let data = (0..w * h)
        .map(|i| img.data[(i / w) * img.width + i % w])
        .collect();
    CpuImage::new(w, h, 1, data)
}

fn max_abs(a: &CpuImage, b: &CpuImage) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    a.data
        .iter()
        .zip(&b.data)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn random_kernel(w: u32, h: u32, seed: u64) -> Kernel2d {
    let r = random(w as usize, h as usize, 1, seed).data;
    let sum: f32 = r.iter().sum();
    Kernel2d::new(w, h, r.iter().map(|v| v / sum).collect()).unwrap()
}

/// Unnormalised 2D transform in f64 (rows then columns) of row-major `d`, in place.
fn transform_2d(d: &mut [C], w: usize, h: usize, forward: bool) {
    let mut p = rustfft::FftPlanner::<f64>::new();
    let (fw, fh) = if forward {
        (p.plan_fft_forward(w), p.plan_fft_forward(h))
    } else {
        (p.plan_fft_inverse(w), p.plan_fft_inverse(h))
    };
    for row in d.chunks_mut(w) {
        fw.process(row);
    }
    let mut col = vec![C::new(0.0, 0.0); h];
    for x in 0..w {
        for y in 0..h {
            col[y] = d[y * w + x];
        }
        fh.process(&mut col);
        for y in 0..h {
            d[y * w + x] = col[y];
        }
    }
}

/// Full 2D spectrum of a real image.
fn spectrum(img: &CpuImage) -> Vec<C> {
    let mut d: Vec<C> = img
        .data
        .iter()
        .map(|&v| C::new(f64::from(v), 0.0))
        .collect();
    transform_2d(&mut d, img.width, img.height, true);
    d
}

/// The real part of the inverse 2D transform (divided by the size, as numpy).
fn inverse_real(spec: &[C], w: usize, h: usize) -> CpuImage {
    let mut d = spec.to_vec();
    transform_2d(&mut d, w, h, false);
    let s = 1.0 / (w * h) as f64;
    CpuImage::new(w, h, 1, d.iter().map(|v| (v.re * s) as f32).collect())
}

fn gaussian_mask(w: usize, h: usize, sigma: f64) -> Vec<f64> {
    let mut m = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let fx = if x > w / 2 {
                x as f64 - w as f64
            } else {
                x as f64
            } / w as f64;
            let fy = if y > h / 2 {
                y as f64 - h as f64
            } else {
                y as f64
            } / h as f64;
            m[y * w + x] =
                (-2.0 * std::f64::consts::PI.powi(2) * sigma * sigma * (fx * fx + fy * fy)).exp();
        }
    }
    m
}

#[test]
fn fft_convolution_equals_spatial_convolution_for_every_border() {
    // A real photograph on the 0..255 scale. The FFT's float error is relative to the
    // image's energy; the bound is 1e-3 grey levels (4e-6 of the 255 peak).
    let g = gpu();
    let src = crop(&camera(), 200, 150);
    let img = upload_gray(&src);
    for (i, border) in [
        Border::Reflect101,
        Border::Replicate,
        Border::Reflect,
        Border::Wrap,
        Border::Constant(3.0),
    ]
    .into_iter()
    .enumerate()
    {
        let k = random_kernel(7, 5, 40 + i as u64);
        let mut rec = g.recorder();
        let spatial = rec.filter2d(&img, &k, border).unwrap();
        let freq = rec.fft_convolve(&img, &k, border).unwrap();
        rec.submit().unwrap();
        let (s, f) = (download_gray(&spatial), download_gray(&freq));
        let err = max_abs(&s, &f);
        eprintln!("{border:?}: max |fft - spatial| = {err:.2e}");
        assert!(
            err <= 255.0 * 1e-4,
            "{border:?}: FFT vs spatial differ by {err}"
        );
        let cpu_err = max_abs(&f, &cpu::filter2d(&src, &k, border));
        assert!(
            cpu_err <= 255.0 * 1e-4,
            "{border:?}: FFT vs CPU differ by {cpu_err}"
        );
    }
}

#[test]
fn large_kernels_go_through_the_fft() {
    // 45x33 is beyond the spatial kernel's 31 taps; `convolve` takes the FFT path.
    let g = gpu();
    let src = crop(&astronaut(), 120, 90);
    let img = upload_gray(&src);
    let k = random_kernel(45, 33, 9);
    let mut rec = g.recorder();
    let out = rec.convolve(&img, &k, Border::Reflect101).unwrap();
    rec.submit().unwrap();
    let expected = cpu::filter2d(&src, &k, Border::Reflect101);
    let err = max_abs(&download_gray(&out), &expected);
    assert!(err <= 1e-3, "45x33 kernel: {err}");
}

#[test]
fn gaussian_low_and_high_pass_match_the_f64_reference() {
    let g = gpu();
    let src = crop(&camera(), 160, 120);
    let img = upload_gray(&src);
    let sigma = 3.0;
    let mut rec = g.recorder();
    let low = rec.fft_gaussian(&img, sigma, Pass::Low).unwrap();
    let high = rec.fft_gaussian(&img, sigma, Pass::High).unwrap();
    rec.submit().unwrap();
    let (low, high) = (download_gray(&low), download_gray(&high));
    let s = spectrum(&src);
    let m = gaussian_mask(160, 120, sigma);
    let expected: Vec<C> = s.iter().zip(&m).map(|(v, m)| v * *m).collect();
    let expected = inverse_real(&expected, 160, 120);
    let err = max_abs(&low, &expected);
    assert!(err <= 1e-2, "low-pass vs f64 reference: {err}");
    // High-pass is the complement: low + high gives the image back.
    let sum = CpuImage::new(
        160,
        120,
        1,
        low.data
            .iter()
            .zip(&high.data)
            .map(|(a, b)| a + b)
            .collect(),
    );
    let err = max_abs(&sum, &src);
    assert!(err <= 1e-2, "low + high vs the image: {err}");
    // The low-pass blurs: its total variation is well below the image's.
    let tv = |im: &CpuImage| -> f32 { im.data.windows(2).map(|w| (w[1] - w[0]).abs()).sum() };
    assert!(tv(&low) < 0.5 * tv(&src));
}

#[test]
fn hybrid_image_is_low_a_plus_high_b() {
    let g = gpu();
    let (a, b) = (crop(&camera(), 128, 96), crop(&astronaut(), 128, 96));
    let (ga, gb) = (upload_gray(&a), upload_gray(&b));
    let mut rec = g.recorder();
    let hybrid = rec.hybrid_image(&ga, &gb, 4.0, 2.0).unwrap();
    let low = rec.fft_gaussian(&ga, 4.0, Pass::Low).unwrap();
    let high = rec.fft_gaussian(&gb, 2.0, Pass::High).unwrap();
    rec.submit().unwrap();
    let (h, l, hi) = (
        download_gray(&hybrid),
        download_gray(&low),
        download_gray(&high),
    );
    let sum = CpuImage::new(
        128,
        96,
        1,
        l.data.iter().zip(&hi.data).map(|(x, y)| x + y).collect(),
    );
    let err = max_abs(&h, &sum);
    assert!(err <= 1e-2, "hybrid vs low(a) + high(b): {err}");
}

#[test]
fn log_spectrum_and_phase_match_numpy_semantics() {
    // log(1 + |fftshift(fft2(x))|) and angle(fftshift(fft2(x))) from rustfft in f64, on odd
    // and even sizes (fftshift moves frequency 0 to index n / 2).
    let g = gpu();
    for &(w, h) in &[(128usize, 96usize), (97, 63)] {
        let src = crop(&astronaut(), w, h);
        let img = upload_gray(&src);
        let mut rec = g.recorder();
        let log = rec.log_spectrum(&img).unwrap();
        let phase = rec.phase_spectrum(&img).unwrap();
        rec.submit().unwrap();
        let (log, phase) = (download_gray(&log), download_gray(&phase));
        let s = spectrum(&src);
        let peak = s.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for y in 0..h {
            for x in 0..w {
                let u = (x + w - w / 2) % w;
                let v = (y + h - h / 2) % h;
                let f = s[v * w + u];
                let want = (1.0 + f.norm()).ln();
                let got = f64::from(log.data[y * w + x]);
                assert!(
                    (got - want).abs() <= 1e-4 * want.max(1.0),
                    "{w}x{h} log spectrum at ({x}, {y}): {got} vs {want}"
                );
                if f.norm() > 1e-4 * peak {
                    let d = (f64::from(phase.data[y * w + x]) - f.arg())
                        .rem_euclid(2.0 * std::f64::consts::PI);
                    let d = d.min(2.0 * std::f64::consts::PI - d);
                    assert!(d <= 1e-3, "{w}x{h} phase at ({x}, {y}): off by {d}");
                }
            }
        }
    }
}

#[test]
fn phase_swap_keeps_the_phase_image_structure() {
    let g = gpu();
    let (a, b) = (crop(&camera(), 128, 96), crop(&astronaut(), 128, 96));
    let (ga, gb) = (upload_gray(&a), upload_gray(&b));
    let mut rec = g.recorder();
    let same = rec.swap_phase(&ga, &ga).unwrap();
    let swapped = rec.swap_phase(&ga, &gb).unwrap();
    let view = rec.rfft2(&gb).unwrap();
    let mag = rec
        .spectrum_view(&view, 128, SpectrumView::Magnitude)
        .unwrap();
    rec.submit().unwrap();
    // An image's own phase and magnitude give it back.
    let err = max_abs(&download_gray(&same), &a);
    assert!(err <= 1e-2, "swap_phase(a, a) vs a: {err}");
    // Against the f64 reference |F_b| exp(i arg F_a).
    let (fa, fb) = (spectrum(&a), spectrum(&b));
    let mixed: Vec<C> = fa
        .iter()
        .zip(&fb)
        .map(|(p, m)| {
            if p.norm() > 0.0 {
                p * (m.norm() / p.norm())
            } else {
                C::new(m.norm(), 0.0)
            }
        })
        .collect();
    let expected = inverse_real(&mixed, 128, 96);
    let err = max_abs(&download_gray(&swapped), &expected);
    assert!(err <= 1e-2, "swap_phase vs f64 reference: {err}");
    // The magnitude view is |F| of b, centred.
    let mag = download_gray(&mag);
    let centre = mag.data[48 * 128 + 64];
    let dc: f32 = b.data.iter().sum();
    assert!((centre - dc).abs() <= 1e-5 * dc, "DC {centre} vs {dc}");
}

#[test]
fn bad_input_gives_typed_errors() {
    let g = gpu();
    let a = upload_gray(&random(32, 16, 1, 1));
    let b = upload_gray(&random(16, 32, 1, 2));
    let mut rec = g.recorder();
    let e = rec.hybrid_image(&a, &b, 2.0, 1.0).unwrap_err();
    assert!(matches!(e, Error::SizeMismatch(_)), "{e}");
    let e = rec.swap_phase(&a, &b).unwrap_err();
    assert!(matches!(e, Error::SizeMismatch(_)), "{e}");
    for sigma in [0.0, -1.0, f64::NAN] {
        let e = rec.fft_gaussian(&a, sigma, Pass::Low).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
        let e = rec.hybrid_image(&a, &a, sigma, 1.0).unwrap_err();
        assert!(e.to_string().contains("sigma"), "{e}");
    }
    let s = rec.rfft2(&a).unwrap();
    let e = rec.irfft2(&s, 20).unwrap_err();
    assert!(e.to_string().contains("17 columns"), "{e}");
}
