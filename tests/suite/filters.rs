//! GPU kernels against their CPU twins (gpucv::cpu) and imageproc, on random and real
//! images, every border mode, odd sizes from 1x1 up, grey and colour.

use crate::common::*;
use gpucv::cpu::{self, CpuImage};
use gpucv::filter::gaussian_kernel;
use gpucv::{Border, GpuImage, Gray, Kernel2d, KernelShape, Luma, Rgba, Rgba8};
use serde_json::Value;

const BORDERS: [Border; 5] = [
    Border::Constant(17.0),
    Border::Replicate,
    Border::Reflect,
    Border::Wrap,
    Border::Reflect101,
];

/// Sizes that exercise partial tiles, images narrower than the kernel, and 1x1.
const SIZES: [(usize, usize); 5] = [(1, 1), (3, 7), (33, 17), (70, 41), (5, 130)];

fn manifest() -> Value {
    serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap()).unwrap()
}

#[test]
fn gaussian_taps_are_opencvs() {
    // gaussian_kernel rounds its f64 taps to f32 once: within u of each of OpenCV's f64 taps
    // (plus the two f64 computations' own rounding, a few 2^-53 of a tap below 1).
    let m = manifest();
    let cases = m["gaussian_taps"].as_array().unwrap();
    assert!(cases.len() >= 5);
    for e in cases {
        let (n, sigma) = (
            e["ksize"].as_u64().unwrap() as u32,
            e["sigma"].as_f64().unwrap(),
        );
        let ours = gaussian_kernel(n, sigma);
        let cv: Vec<f64> = e["taps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(ours.len(), cv.len(), "ksize {n}");
        for (a, b) in ours.iter().zip(&cv) {
            assert!(
                (f64::from(*a) - b).abs() <= U * b + 8.0 * f64::EPSILON,
                "getGaussianKernel({n}, {sigma}): {a} vs {b}"
            );
        }
    }
}

fn random_kernel(w: u32, h: u32, seed: u64) -> Kernel2d {
    let r = random(w as usize, h as usize, 1, seed);
    Kernel2d::new(w, h, r.data.iter().map(|v| v / 255.0 - 0.5).collect()).unwrap()
}

/// The unit roundoff of f32.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// `cv2.filter2D` in f64 (the independent reference), with a bound on the f32 error of the
/// GPU's sum at each pixel. The kernel adds its taps one at a time, kernel rows top to bottom,
/// each left to right (shaders/filter/filter2d.wgsl): each step rounds the product (u |k x|,
/// none where it is fused) and the partial sum (u |S_m|), so the error is at most
/// u (sum_m |S_m| + sum_m |k_m x_m|) to first order (Higham's running error bound); the
/// taps and the pixels are the same f32 values on both sides. For random taps the partial
/// sums grow like sqrt(m), so this is far below the order-free n u sum |k x| (3.5 grey levels
/// for 31x31 taps of |k| <= 0.5 on 0..255).
fn filter2d_f64(img: &CpuImage, k: &Kernel2d, b: Border) -> (Vec<f64>, Vec<f64>) {
    let (kw, kh) = (k.width() as i64, k.height() as i64);
    let (rx, ry) = (kw / 2, kh / 2);
    let mut out = Vec::with_capacity(img.data.len());
    let mut bound = Vec::with_capacity(img.data.len());
    for y in 0..img.height as i64 {
        for x in 0..img.width as i64 {
            for c in 0..img.channels {
                let (mut s, mut running) = (0.0f64, 0.0f64);
                for j in 0..kh {
                    for i in 0..kw {
                        let w = f64::from(k.weights()[(j * kw + i) as usize]);
                        let t = w * f64::from(img.at(x + i - rx, y + j - ry, c, b));
                        s += t;
                        running += s.abs() + t.abs();
                    }
                }
                out.push(s);
                // (1 + 1e-3): the second-order terms, for n u < 1e-4.
                bound.push(U * running * 1.001);
            }
        }
    }
    (out, bound)
}

/// Asserts |actual - expected| <= bound at every value (per-pixel bounds).
fn assert_within(name: &str, actual: &[f32], expected: &[f64], bound: &[f64]) {
    assert_eq!(actual.len(), expected.len(), "{name}: size");
    for i in 0..actual.len() {
        let d = (f64::from(actual[i]) - expected[i]).abs();
        assert!(
            d <= bound[i],
            "{name}: value {i}: {} vs {} (|diff| {d} > bound {})",
            actual[i],
            expected[i],
            bound[i]
        );
    }
}

/// Both shapes of filter2D (rows streamed through registers with every tap unrolled on CPU
/// adapters, a tile in workgroup memory on GPUs), every border, sizes with partial tiles and
/// rows of whole vec4s (64 wide), colour on the streamed shape.
#[test]
fn filter2d_matches_cpu_for_every_border_and_size() {
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = crate::common::gpu_of_shape(shape);
        for (i, &(w, h)) in SIZES.iter().chain(&[(64, 75)]).enumerate() {
            let img = random(w, h, 1, i as u64);
            let gi = GpuImage::<Gray>::from_slice(&g, w as u32, h as u32, &img.data).unwrap();
            for (kw, kh) in [(3, 3), (7, 7), (5, 1), (3, 9), (31, 31)] {
                let k = random_kernel(kw, kh, (kw * 100 + kh) as u64);
                for b in BORDERS {
                    let mut rec = g.recorder();
                    let out = rec.filter2d(&gi, &k, b).unwrap();
                    rec.submit().unwrap();
                    let (want, bound) = filter2d_f64(&img, &k, b);
                    assert_within(
                        &format!("filter2d_{shape:?}_{w}x{h}_k{kw}x{kh}_{b:?}"),
                        &out.download(&g).unwrap(),
                        &want,
                        &bound,
                    );
                }
            }
        }
    }
}

/// cv2.filter2D with 15x15 and 31x31 random kernels on a crop of the cameraman
/// (tests/data/make_opencv_refs.py). OpenCV 5.1's result is the f64 correlation rounded once
/// to f32 (checked here: within u |y| of the f64 reference, plus the f64 sum's own
/// n 2^-53 sum |k x|); gpucv is within its running error bound of the f64 reference; so the
/// two are within the sum of both.
#[test]
fn large_filter2d_kernels_match_opencv() {
    let g = gpu();
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let full = load("camera_128x96.png");
    let mut checked = 0;
    for entry in manifest["outputs"].as_array().unwrap() {
        if entry["checked_in"] != "tests/suite/filters.rs" {
            continue;
        }
        assert_eq!(entry["op"], "filter2d");
        let (cw, ch) = (
            entry["crop"][0].as_u64().unwrap() as usize,
            entry["crop"][1].as_u64().unwrap() as usize,
        );
        let crop = CpuImage::new(
            cw,
            ch,
            1,
            (0..ch)
                .flat_map(|y| full.data[y * full.width..y * full.width + cw].to_vec())
                .collect(),
        );
        let rows = entry["kernel"].as_str().unwrap();
        let rows = manifest["kernels"][rows].as_array().unwrap();
        let n = rows.len() as u32;
        let taps: Vec<f32> = rows
            .iter()
            .flat_map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap() as f32)
            })
            .collect();
        let k = Kernel2d::new(n, n, taps).unwrap();
        let b = Border::parse(entry["border"].as_str().unwrap()).unwrap();
        let mut rec = g.recorder();
        let out = rec.filter2d(&upload_gray(&crop), &k, b).unwrap();
        rec.submit().unwrap();
        let name = entry["file"].as_str().unwrap().trim_end_matches(".pfm");
        let cv = opencv(name);
        let (want, bound) = filter2d_f64(&crop, &k, b);
        // sum |k x| <= the running sum; the f64 reference's error is 2^-53 n times that.
        let f64_err: Vec<f64> = bound
            .iter()
            .map(|r| r / U * f64::EPSILON * f64::from(n * n))
            .collect();
        let cv_bound: Vec<f64> = want
            .iter()
            .zip(&f64_err)
            .map(|(y, e)| U * y.abs() + e)
            .collect();
        assert_within(&format!("{name} (OpenCV)"), &cv.data, &want, &cv_bound);
        let ours = download_gray(&out).data;
        let gpu_bound: Vec<f64> = bound.iter().zip(&f64_err).map(|(b, e)| b + e).collect();
        assert_within(&format!("{name} (gpucv)"), &ours, &want, &gpu_bound);
        let both: Vec<f64> = gpu_bound
            .iter()
            .zip(&cv_bound)
            .map(|(a, b)| a + b)
            .collect();
        let cv64: Vec<f64> = cv.data.iter().map(|&v| f64::from(v)).collect();
        assert_within(&format!("{name} (gpucv vs OpenCV)"), &ours, &cv64, &both);
        let worst = both.iter().fold(0.0f64, |m, &v| m.max(v));
        println!("{name}: gpucv within {worst:.2e} of OpenCV at worst (bound)");
        checked += 1;
    }
    assert_eq!(checked, 2, "the 15x15 and 31x31 references");
}

/// Both shapes of the separable filter (rows streamed through registers on CPU adapters, a
/// tile in workgroup memory on GPUs), grey and colour, every border, sizes with partial
/// tiles and rows of whole vec4s (64 wide).
#[test]
fn separable_matches_cpu_for_every_border_and_size() {
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = crate::common::gpu_of_shape(shape);
        for (i, &(w, h)) in SIZES.iter().chain(&[(64, 75)]).enumerate() {
            let img = random(w, h, 1, 10 + i as u64);
            let gi = GpuImage::<Gray>::from_slice(&g, w as u32, h as u32, &img.data).unwrap();
            for (nx, ny) in [(3, 3), (1, 9), (15, 5), (31, 31), (7, 17)] {
                let kx = random_kernel(nx, 1, nx as u64).weights().to_vec();
                let ky = random_kernel(1, ny, 50 + ny as u64).weights().to_vec();
                for b in BORDERS {
                    let mut rec = g.recorder();
                    let out = rec.sep_filter2d(&gi, &kx, &ky, b).unwrap();
                    rec.submit().unwrap();
                    let tol = 1e-5 * 255.0 * (nx + ny) as f32;
                    let out = out.download(&g).unwrap();
                    assert_close(
                        &format!("sep_{shape:?}_{w}x{h}_k{nx}x{ny}_{b:?}"),
                        &CpuImage::new(w, h, 1, out),
                        &cpu::sep_filter2d(&img, &kx, &ky, b),
                        tol,
                        None,
                    );
                }
            }
        }
        // Colour: each channel as the grey filter of that channel.
        let (w, h) = (37, 29);
        let img = random(w, h, 4, 77);
        let gi = GpuImage::<Rgba>::from_slice(
            &g,
            w as u32,
            h as u32,
            bytemuck::cast_slice::<f32, [f32; 4]>(&img.data),
        )
        .unwrap();
        let kx = random_kernel(5, 1, 5).weights().to_vec();
        let ky = random_kernel(1, 7, 57).weights().to_vec();
        let mut rec = g.recorder();
        let out = rec.sep_filter2d(&gi, &kx, &ky, Border::Reflect101).unwrap();
        rec.submit().unwrap();
        let out: Vec<f32> = out.download(&g).unwrap().into_iter().flatten().collect();
        assert_close(
            &format!("sep_{shape:?}_rgba"),
            &CpuImage::new(w, h, 4, out),
            &cpu::sep_filter2d(&img, &kx, &ky, Border::Reflect101),
            1e-5 * 255.0 * 12.0,
            None,
        );
    }
}

#[test]
fn gaussian_and_box_match_imageproc_with_replicated_border() {
    // imageproc pads "by continuity", which is the replicate border.
    let g = gpu();
    let img = load("coins_128x96.png");
    let luma =
        image::ImageBuffer::<image::Luma<f32>, Vec<f32>>::from_raw(128, 96, img.data.clone())
            .unwrap();
    let gi = upload_gray(&img);
    for (k, sigma) in [(5u32, 1.0f32), (9, 2.0), (31, 3.5)] {
        let taps = opencv_gaussian_taps(k, f64::from(sigma));
        let reference = imageproc::filter::separable_filter_equal(&luma, &taps);
        let mut rec = g.recorder();
        let out = rec.gaussian_blur(&gi, k, sigma, Border::Replicate).unwrap();
        rec.submit().unwrap();
        let expected = CpuImage::new(128, 96, 1, reference.into_raw());
        assert_close(
            &format!("imageproc_gauss{k}"),
            &download_gray(&out),
            &expected,
            2e-4,
            None,
        );
    }
    let ones = vec![1.0f32 / 25.0; 25];
    let reference = imageproc::filter::filter::<_, f32, _, image::Luma<f32>>(
        &luma,
        imageproc::kernel::Kernel::new(&ones, 5, 5),
        |v| v,
    );
    let mut rec = g.recorder();
    let boxed = rec.box_filter(&gi, 5, 5, true, Border::Replicate).unwrap();
    let general = rec
        .filter2d(
            &gi,
            &Kernel2d::new(5, 5, ones.clone()).unwrap(),
            Border::Replicate,
        )
        .unwrap();
    rec.submit().unwrap();
    let expected = CpuImage::new(128, 96, 1, reference.into_raw());
    assert_close(
        "imageproc_box5",
        &download_gray(&boxed),
        &expected,
        1e-4,
        None,
    );
    assert_close(
        "imageproc_filter5",
        &download_gray(&general),
        &expected,
        1e-4,
        None,
    );
}

#[test]
fn median_matches_imageproc_and_cpu_exactly() {
    // Both shapes: rows streamed through registers (CPU adapters), a tile in workgroup memory.
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = &crate::common::gpu_of_shape(shape);
        let real = load("camera_128x96.png");
        let gray8 =
            image::GrayImage::from_raw(128, 96, real.data.iter().map(|&v| v as u8).collect())
                .unwrap();
        let gi = GpuImage::<Gray>::from_slice(g, 128, 96, &real.data).unwrap();
        for k in [3u32, 5] {
            let mut rec = g.recorder();
            let out = rec.median_blur(&gi, k).unwrap();
            rec.submit().unwrap();
            let reference = imageproc::filter::median_filter(&gray8, k / 2, k / 2);
            let expected = CpuImage::new(
                128,
                96,
                1,
                reference.into_raw().into_iter().map(f32::from).collect(),
            );
            // The median of integers is one of them: exact.
            assert_close(
                &format!("imageproc_median{k} {shape:?}"),
                &CpuImage::new(128, 96, 1, out.download(g).unwrap()),
                &expected,
                0.0,
                None,
            );
        }
        for (i, &(w, h)) in SIZES.iter().enumerate() {
            let img = random(w, h, 4, 30 + i as u64);
            let grey = random(w, h, 1, 50 + i as u64);
            let ci = GpuImage::<Rgba>::from_slice(
                g,
                w as u32,
                h as u32,
                bytemuck::cast_slice::<f32, [f32; 4]>(&img.data),
            )
            .unwrap();
            let gi = GpuImage::<Gray>::from_slice(g, w as u32, h as u32, &grey.data).unwrap();
            for k in [3u32, 5] {
                let mut rec = g.recorder();
                let out = rec.median_blur(&ci, k).unwrap();
                let grey_out = rec.median_blur(&gi, k).unwrap();
                rec.submit().unwrap();
                let out: Vec<f32> = out.download(g).unwrap().into_iter().flatten().collect();
                assert_close(
                    &format!("median_rgba_{w}x{h}_{k} {shape:?}"),
                    &CpuImage::new(w, h, 4, out),
                    &cpu::median_blur(&img, k as usize),
                    0.0,
                    None,
                );
                assert_close(
                    &format!("median_grey_{w}x{h}_{k} {shape:?}"),
                    &CpuImage::new(w, h, 1, grey_out.download(g).unwrap()),
                    &cpu::median_blur(&grey, k as usize),
                    0.0,
                    None,
                );
            }
        }
    }
}

#[test]
fn bilateral_matches_cpu_grey_and_colour() {
    let g = gpu();
    for (i, &(w, h)) in SIZES.iter().enumerate() {
        for channels in [1usize, 4] {
            let img = random(w, h, channels, 40 + i as u64);
            for (d, sc, ss, b) in [
                (5, 30.0f32, 3.0f32, Border::Reflect101),
                (0, 50.0, 2.0, Border::Constant(0.0)),
                (9, 10.0, 5.0, Border::Wrap),
            ] {
                let radius = gpucv::filter::bilateral_radius(d, ss) as usize;
                let expected = cpu::bilateral_filter(&img, radius, sc, ss, b);
                let mut rec = g.recorder();
                let actual = if channels == 1 {
                    let out = rec
                        .bilateral_filter(&upload_gray(&img), d, sc, ss, b)
                        .unwrap();
                    rec.submit().unwrap();
                    download_gray(&out)
                } else {
                    let out = rec
                        .bilateral_filter(&upload_rgba(&img), d, sc, ss, b)
                        .unwrap();
                    rec.submit().unwrap();
                    download_rgba(&out)
                };
                // exp() and the f32 weighted mean: a relative 1e-5 of 255.
                assert_close(
                    &format!("bilateral_{w}x{h}x{channels}_d{d}"),
                    &actual,
                    &expected,
                    3e-3,
                    None,
                );
            }
        }
    }
}

#[test]
fn colour_filters_work_per_channel() {
    let g = gpu();
    let img = load("astronaut_128x96.png");
    let gi = upload_rgba(&img);
    let k = random_kernel(7, 5, 3);
    let taps = opencv_gaussian_taps(9, 2.0);
    let mut rec = g.recorder();
    let a = rec.filter2d(&gi, &k, Border::Reflect101).unwrap();
    let b = rec.gaussian_blur(&gi, 9, 2.0, Border::Wrap).unwrap();
    rec.submit().unwrap();
    let (want, bound) = filter2d_f64(&img, &k, Border::Reflect101);
    assert_within("rgba_filter2d", &download_rgba(&a).data, &want, &bound);
    assert_close(
        "rgba_gauss",
        &download_rgba(&b),
        &cpu::sep_filter2d(&img, &taps, &taps, Border::Wrap),
        2e-4,
        None,
    );
}

#[test]
fn rgba8_round_trip_and_grey_conversion() {
    let g = gpu();
    let photo = image::open(data("astronaut_128x96.png"))
        .unwrap()
        .to_rgba8();
    let packed = GpuImage::<Rgba8>::from_rgba8(g, &photo).unwrap();
    let mut rec = g.recorder();
    let floats = rec.unpack_rgba8(&packed).unwrap();
    let gray601 = rec.to_gray(&floats, Luma::Rec601).unwrap();
    let gray709 = rec.to_gray(&floats, Luma::Rec709).unwrap();
    let repacked = rec.pack_rgba8(&floats).unwrap();
    rec.submit().unwrap();
    assert_eq!(
        repacked.to_rgba8(g).unwrap(),
        photo,
        "unpack then pack is the identity"
    );
    let cpu_img = CpuImage::new(
        128,
        96,
        4,
        photo.as_raw().iter().map(|&v| f32::from(v)).collect(),
    );
    assert_close("rgba_unpack", &download_rgba(&floats), &cpu_img, 0.0, None);
    assert_close(
        "gray601",
        &download_gray(&gray601),
        &cpu::to_gray(&cpu_img, Luma::Rec601.weights()),
        1e-4,
        None,
    );
    assert_close(
        "gray709",
        &download_gray(&gray709),
        &cpu::to_gray(&cpu_img, Luma::Rec709.weights()),
        1e-4,
        None,
    );
}

#[test]
fn pack_rounds_half_to_even_and_saturates() {
    let g = gpu();
    let px = [[-3.0f32, 0.5, 1.5, 254.5], [255.7, 2.5, 1000.0, 0.49]];
    let img = GpuImage::<gpucv::Rgba>::from_slice(g, 2, 1, &px).unwrap();
    let mut rec = g.recorder();
    let packed = rec.pack_rgba8(&img).unwrap();
    rec.submit().unwrap();
    assert_eq!(
        packed.download(g).unwrap(),
        vec![[0, 0, 2, 254], [255, 2, 255, 0]]
    );
}

#[test]
fn upload_with_stride_skips_padding() {
    let g = gpu();
    let data: Vec<f32> = (0..5 * 3).map(|i| i as f32).collect();
    let img = GpuImage::<Gray>::from_slice_with_stride(g, 3, 3, 5, &data).unwrap();
    assert_eq!(
        img.download(g).unwrap(),
        vec![0., 1., 2., 5., 6., 7., 10., 11., 12.]
    );
    let short = GpuImage::<Gray>::from_slice_with_stride(g, 3, 3, 5, &data[..11]);
    assert!(
        matches!(short, Err(gpucv::Error::DataLength { .. })),
        "{short:?}"
    );
}
