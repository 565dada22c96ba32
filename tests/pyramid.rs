//! Gaussian pyramids on the GPU (pyrDown / pyrUp themselves are checked against OpenCV in
//! tests/opencv_refs.rs).

mod common;

use common::{assert_close, download_gray, gpu, load, opencv, upload_gray};
use gpucv::pyramid::max_levels;
use gpucv::Border;

#[test]
fn a_pyramid_of_four_levels_in_one_submission() {
    let g = gpu();
    let img = upload_gray(&load("camera_128x96.png"));
    let mut rec = g.recorder();
    let levels = rec.gaussian_pyramid(&img, 4, Border::Reflect101).unwrap();
    let ops = rec.len();
    rec.submit().unwrap();
    assert_eq!(ops, 3, "three pyrDown operations, one submission");
    let sizes: Vec<(u32, u32)> = levels.iter().map(|l| (l.width(), l.height())).collect();
    assert_eq!(sizes, [(128, 96), (64, 48), (32, 24), (16, 12)]);
    // Level 1 is cv2.pyrDown of the image, exactly.
    assert_close(
        "pyramid level 1",
        &download_gray(&levels[1]),
        &opencv("camera_pyrdown"),
        1e-5,
        None,
    );
}

#[test]
fn pyramid_limits_are_typed_errors() {
    let g = gpu();
    assert_eq!(max_levels(128, 96), 8);
    assert_eq!(max_levels(1, 1), 1);
    assert_eq!(max_levels(3, 1), 3);
    let img = upload_gray(&load("camera_128x96.png"));
    let mut rec = g.recorder();
    let e = rec
        .gaussian_pyramid(&img, 9, Border::Reflect101)
        .unwrap_err();
    assert!(e.to_string().contains("1 to 8"), "{e}");
    assert!(rec.gaussian_pyramid(&img, 0, Border::Reflect101).is_err());
    let e = rec.pyr_up_to(&img, 254, 192).unwrap_err();
    assert!(e.to_string().contains("256x192"), "{e}");
    assert!(rec.pyr_down(&img, Border::Constant(0.0)).is_err());
}

#[test]
fn laplacian_pyramid_matches_opencv_and_collapses_to_the_input() {
    let g = gpu();
    let cpu = load("camera_128x96.png");
    let img = upload_gray(&cpu);
    let mut rec = g.recorder();
    let lap = rec.laplacian_pyramid(&img, 5, Border::Reflect101).unwrap();
    let back = rec.collapse_laplacian(&lap).unwrap();
    rec.submit().unwrap();
    let sizes: Vec<(u32, u32)> = lap.iter().map(|l| (l.width(), l.height())).collect();
    assert_eq!(sizes, [(128, 96), (64, 48), (32, 24), (16, 12), (8, 6)]);
    // Level 0 is img - cv2.pyrUp(cv2.pyrDown(img)).
    assert_close(
        "laplacian level 0",
        &download_gray(&lap[0]),
        &opencv("camera_laplevel0"),
        1e-4,
        None,
    );
    // Collapsing returns the f32 input (0..255 here) within 1e-5.
    assert_close("collapse", &download_gray(&back), &cpu, 1e-5, None);
}

#[test]
fn colour_laplacian_pyramid_of_an_odd_size_collapses_exactly() {
    let g = gpu();
    // Values in [0, 1]: within 1e-5 is then within ~100 f32 steps; at 0..255 one rounding
    // (1.5e-5 at 200) already exceeds it, and the collapse is within one rounding.
    let mut cpu = common::random(37, 23, 4, 11);
    cpu.data.iter_mut().for_each(|v| *v /= 255.0);
    let img = common::upload_rgba(&cpu);
    let mut rec = g.recorder();
    let lap = rec.laplacian_pyramid(&img, 4, Border::Replicate).unwrap();
    let back = rec.collapse_laplacian(&lap).unwrap();
    rec.submit().unwrap();
    assert_eq!((lap[1].width(), lap[1].height()), (19, 12));
    assert_close(
        "collapse rgba",
        &common::download_rgba(&back),
        &cpu,
        1e-5,
        None,
    );
}

#[test]
fn pyramid_blend_matches_the_opencv_construction() {
    let g = gpu();
    let a = upload_gray(&load("camera_128x96.png"));
    let b = upload_gray(&load("coins_128x96.png"));
    let mask: Vec<f32> = (0..128 * 96)
        .map(|i| if i % 128 < 64 { 1.0 } else { 0.0 })
        .collect();
    let mask = gpucv::GpuImage::from_slice(g, 128, 96, &mask).unwrap();
    let mut rec = g.recorder();
    let out = rec
        .pyramid_blend(&a, &b, &mask, 4, Border::Reflect101)
        .unwrap();
    rec.submit().unwrap();
    // The same Laplacian/Gaussian pyramids and collapse through cv2 in float32.
    assert_close(
        "pyramid blend",
        &download_gray(&out),
        &opencv("camera_coins_blend4"),
        1e-3,
        None,
    );
    // Far from the seam the blend is the image on that side.
    let px = download_gray(&out);
    let ca = load("camera_128x96.png");
    let cb = load("coins_128x96.png");
    for y in [10usize, 50, 90] {
        assert!((px.data[y * 128 + 5] - ca.data[y * 128 + 5]).abs() < 1.0);
        assert!((px.data[y * 128 + 122] - cb.data[y * 128 + 122]).abs() < 1.0);
    }
    // Sizes must agree.
    let small = upload_gray(&common::random(64, 96, 1, 3));
    let mut rec = g.recorder();
    let e = rec
        .pyramid_blend(&a, &small, &mask, 4, Border::Reflect101)
        .unwrap_err();
    assert!(e.to_string().contains("128x96"), "{e}");
}
