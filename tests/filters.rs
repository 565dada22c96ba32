//! GPU kernels against their CPU twins (gpucv::cpu) and imageproc, on random and real
//! images, every border mode, odd sizes from 1x1 up, grey and colour.

mod common;

use common::*;
use gpucv::cpu::{self, CpuImage};
use gpucv::filter::gaussian_kernel;
use gpucv::{Border, GpuImage, Gray, Kernel2d, Luma, Rgba8};

const BORDERS: [Border; 5] = [
    Border::Constant(17.0),
    Border::Replicate,
    Border::Reflect,
    Border::Wrap,
    Border::Reflect101,
];

/// Sizes that exercise partial tiles, images narrower than the kernel, and 1x1.
const SIZES: [(usize, usize); 5] = [(1, 1), (3, 7), (33, 17), (70, 41), (5, 130)];

fn random_kernel(w: u32, h: u32, seed: u64) -> Kernel2d {
    let r = random(w as usize, h as usize, 1, seed);
    Kernel2d::new(w, h, r.data.iter().map(|v| v / 255.0 - 0.5).collect()).unwrap()
}

#[test]
fn filter2d_matches_cpu_for_every_border_and_size() {
    let g = gpu();
    for (i, &(w, h)) in SIZES.iter().enumerate() {
        let img = random(w, h, 1, i as u64);
        let gi = upload_gray(&img);
        for (kw, kh) in [(3, 3), (7, 7), (5, 1), (3, 9), (31, 31)] {
            let k = random_kernel(kw, kh, (kw * 100 + kh) as u64);
            for b in BORDERS {
                let mut rec = g.recorder();
                let out = rec.filter2d(&gi, &k, b).unwrap();
                rec.submit().unwrap();
                // f32 on the GPU against f64 on the CPU; sums of up to 961 taps of |w| <= 0.5.
                let tol = 1e-5 * 255.0 * (kw * kh) as f32;
                assert_close(
                    &format!("filter2d_{w}x{h}_k{kw}x{kh}_{b:?}"),
                    &download_gray(&out),
                    &cpu::filter2d(&img, &k, b),
                    tol,
                    None,
                );
            }
        }
    }
}

#[test]
fn separable_matches_cpu_for_every_border_and_size() {
    let g = gpu();
    for (i, &(w, h)) in SIZES.iter().enumerate() {
        let img = random(w, h, 1, 10 + i as u64);
        let gi = upload_gray(&img);
        for (nx, ny) in [(3, 3), (1, 9), (15, 5), (31, 31), (7, 17)] {
            let kx = random_kernel(nx, 1, nx as u64).weights().to_vec();
            let ky = random_kernel(1, ny, 50 + ny as u64).weights().to_vec();
            for b in BORDERS {
                let mut rec = g.recorder();
                let out = rec.sep_filter2d(&gi, &kx, &ky, b).unwrap();
                rec.submit().unwrap();
                let tol = 1e-5 * 255.0 * (nx + ny) as f32;
                assert_close(
                    &format!("sep_{w}x{h}_k{nx}x{ny}_{b:?}"),
                    &download_gray(&out),
                    &cpu::sep_filter2d(&img, &kx, &ky, b),
                    tol,
                    None,
                );
            }
        }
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
        let taps = gaussian_kernel(k, f64::from(sigma));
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
    let g = gpu();
    let real = load("camera_128x96.png");
    let gray8 =
        image::GrayImage::from_raw(128, 96, real.data.iter().map(|&v| v as u8).collect()).unwrap();
    let gi = upload_gray(&real);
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
            &format!("imageproc_median{k}"),
            &download_gray(&out),
            &expected,
            0.0,
            None,
        );
    }
    for (i, &(w, h)) in SIZES.iter().enumerate() {
        let img = random(w, h, 4, 30 + i as u64);
        let gi = upload_rgba(&img);
        for k in [3u32, 5] {
            let mut rec = g.recorder();
            let out = rec.median_blur(&gi, k).unwrap();
            rec.submit().unwrap();
            assert_close(
                &format!("median_rgba_{w}x{h}_{k}"),
                &download_rgba(&out),
                &cpu::median_blur(&img, k as usize),
                0.0,
                None,
            );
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
    let taps = gaussian_kernel(9, 2.0);
    let mut rec = g.recorder();
    let a = rec.filter2d(&gi, &k, Border::Reflect101).unwrap();
    let b = rec.gaussian_blur(&gi, 9, 2.0, Border::Wrap).unwrap();
    rec.submit().unwrap();
    assert_close(
        "rgba_filter2d",
        &download_rgba(&a),
        &cpu::filter2d(&img, &k, Border::Reflect101),
        1e-5 * 255.0 * 35.0,
        None,
    );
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
