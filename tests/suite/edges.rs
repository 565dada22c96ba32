//! Canny edges against cv2.Canny (OpenCV 5.1, tests/data/make_opencv_refs.py) on real
//! photographs, and the hysteresis against an independent CPU flood fill.

use crate::common::{download_gray, gpu, load, upload_gray};
use gpucv::edges::Canny;
use gpucv::{GpuImage, Gray, KernelShape};

/// (pixels that differ, F-score of the edge pixels) of two 0/255 maps. The F-score of maps
/// with no edge pixel in common is 0, and so is that of two empty maps: an empty result must
/// not pass as a perfect one.
fn agreement(a: &[f32], b: &[f32]) -> (usize, f64) {
    let (mut tp, mut fp, mut fn_) = (0usize, 0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        match (x > 127.0, y > 127.0) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, true) => fn_ += 1,
            _ => {}
        }
    }
    let f = if tp == 0 {
        0.0
    } else {
        2.0 * tp as f64 / (2 * tp + fp + fn_) as f64
    };
    (fp + fn_, f)
}

#[test]
fn the_f_score_of_empty_or_disjoint_maps_is_zero() {
    let empty = [0.0f32; 16];
    let mut one = [0.0f32; 16];
    one[5] = 255.0;
    let mut other = [0.0f32; 16];
    other[6] = 255.0;
    assert_eq!(agreement(&empty, &empty), (0, 0.0));
    assert_eq!(agreement(&empty, &one), (1, 0.0));
    assert_eq!(agreement(&one, &other), (2, 0.0));
    assert_eq!(agreement(&one, &one), (0, 1.0));
}

#[test]
fn canny_equals_opencv_on_real_photographs() {
    let g = gpu();
    let inputs = [
        ("camera256", "camera_256.png"),
        ("astro256", "astronaut_256_gray.png"),
        ("coins", "coins_128x96.png"),
    ];
    let cases = [
        (50, 150, 3, false),
        (50, 150, 3, true),
        (100, 200, 3, false),
        (100, 200, 3, true),
        (500, 1500, 5, false),
        (300, 900, 5, true),
        (2000, 6000, 7, false),
        (1500, 4000, 7, true),
    ];
    let mut report = Vec::new();
    for (name, file) in inputs {
        let img = upload_gray(&load(file));
        let mut rec = g.recorder();
        let outs: Vec<_> = cases
            .iter()
            .map(|&(lo, hi, ap, l2)| {
                rec.canny(
                    &img,
                    &Canny::new(f64::from(lo), f64::from(hi)).aperture(ap).l2(l2),
                )
                .unwrap()
            })
            .collect();
        rec.submit().unwrap();
        for (out, &(lo, hi, ap, l2)) in outs.iter().zip(&cases) {
            let cv = load(&format!(
                "opencv/canny_{name}_{lo}_{hi}_k{ap}_{}.png",
                if l2 { "l2" } else { "l1" }
            ));
            let ours = download_gray(out);
            // Every reference has edges (about a thousand or more): the F-score means something.
            assert!(
                cv.data.iter().filter(|&&v| v > 127.0).count() >= 100,
                "{name} ({lo},{hi}) k{ap}: OpenCV found (almost) no edges"
            );
            let (wrong, f) = agreement(&ours.data, &cv.data);
            let share = wrong as f64 / ours.data.len() as f64;
            report.push(format!(
                "{name} ({lo},{hi}) k{ap} {}: {wrong} pixels differ, F {f:.5}",
                if l2 { "L2" } else { "L1" }
            ));
            // The issue asks for >= 99.5 % of pixels and F >= 0.99; the integer pipeline
            // reproduces OpenCV's arithmetic, so it is held to exact equality.
            assert!(share <= 0.005 && f >= 0.99, "{}", report.join("\n"));
            assert_eq!(wrong, 0, "{}", report.join("\n"));
        }
    }
    println!("{}", report.join("\n"));
}

/// Weak pixels join an edge only through 8-connected candidates: a CPU flood fill from the
/// strong pixels over a synthetic map decides the expected output.
#[test]
fn hysteresis_follows_long_weak_chains_and_drops_isolated_ones() {
    let g = gpu();
    // A dark image with a long faint spiral ridge (weak) touching one bright spot (strong),
    // and a second faint ridge that never touches a strong pixel.
    let (w, h) = (96usize, 80usize);
    let mut img = vec![20.0f32; w * h];
    let mut x = 10i32;
    let mut y = 10i32;
    let mut dir = 0;
    let mut len = 56;
    while len > 4 {
        for _ in 0..len {
            img[y as usize * w + x as usize] = 60.0;
            match dir {
                0 => x += 1,
                1 => y += 1,
                2 => x -= 1,
                _ => y -= 1,
            }
        }
        dir = (dir + 1) % 4;
        if dir % 2 == 0 {
            len -= 8;
        }
    }
    for (px, py) in [(10usize, 10usize), (11, 10)] {
        img[py * w + px] = 250.0;
    }
    for xx in 20..80 {
        img[75 * w + xx] = 60.0;
    }
    let gimg = gpucv::GpuImage::from_slice(g, w as u32, h as u32, &img).unwrap();
    let mut rec = g.recorder();
    let out = rec.canny(&gimg, &Canny::new(50.0, 300.0)).unwrap();
    rec.submit().unwrap();
    let out = out.download(g).unwrap();
    let expected = gpucv::cpu::canny(&img, w, h, 50.0, 300.0, false);
    let (wrong, _) = agreement(&out, &expected);
    assert_eq!(wrong, 0, "GPU hysteresis differs from the CPU flood fill");
    // The isolated ridge is gone, the spiral is kept for its whole length.
    assert!(out[75 * w + 50] == 0.0 && out[74 * w + 50] == 0.0);
    let kept = out.iter().filter(|&&v| v > 0.0).count();
    assert!(kept > 300, "only {kept} edge pixels");
}

/// Every width modulo 4 (state words that end inside a row), heights that end inside a block,
/// low thresholds that make long chains across the blocks of the first pass, and both block
/// heights (the CPU shape's 16 rows and the GPU shapes' 2): the same output as the CPU twin.
#[test]
fn canny_matches_the_cpu_twin_at_every_width_and_block_shape() {
    let img = load("camera_256.png");
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = &crate::common::gpu_of_shape(shape);
        for (w, h) in [
            (253usize, 61usize),
            (254, 97),
            (255, 130),
            (256, 33),
            (7, 5),
            (1, 9),
        ] {
            let crop: Vec<f32> = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| img.data[(y + 3) * img.width + x])
                .collect();
            let gimg = GpuImage::<Gray>::from_slice(g, w as u32, h as u32, &crop).unwrap();
            for (lo, hi, l2) in [
                (20.0, 20.0, false),
                (20.0, 60.0, false),
                (50.0, 150.0, true),
                (10.0, 400.0, false),
            ] {
                let mut rec = g.recorder();
                let out = rec.canny(&gimg, &Canny::new(lo, hi).l2(l2)).unwrap();
                rec.submit().unwrap();
                let out = out.download(g).unwrap();
                let expected = gpucv::cpu::canny(&crop, w, h, lo, hi, l2);
                let (wrong, _) = agreement(&out, &expected);
                assert_eq!(
                    wrong, 0,
                    "{shape:?} {w}x{h} ({lo},{hi}) l2={l2}: pixels differ from the CPU twin"
                );
            }
        }
    }
}

#[test]
fn canny_bad_input_is_a_typed_error() {
    let g = gpu();
    let img = upload_gray(&load("coins_128x96.png"));
    let mut rec = g.recorder();
    let e = rec.canny(&img, &Canny::new(200.0, 100.0)).unwrap_err();
    assert!(e.to_string().contains("low threshold"), "{e}");
    let e = rec
        .canny(&img, &Canny::new(10.0, 20.0).aperture(4))
        .unwrap_err();
    assert!(e.to_string().contains("3, 5 or 7"), "{e}");
    assert!(rec.canny(&img, &Canny::new(10.0, 20.0).blur(-1.0)).is_err());
    assert!(rec.canny(&img, &Canny::new(f64::NAN, 20.0)).is_err());
}
