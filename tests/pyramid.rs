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
