//! Gaussian and Laplacian pyramids on the GPU, level by level against the same construction
//! with cv2.pyrDown / cv2.pyrUp (pyrDown / pyrUp themselves are checked against OpenCV in
//! tests/suite/opencv_refs.rs).

use crate::common::{assert_close, download_gray, gpu, load, opencv, upload_gray};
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
    // Level 0 is img - cv2.pyrUp(cv2.pyrDown(img)): exact on both sides for 8-bit input
    // (dyadic sums that fit 24 bits; see laplacian_levels_match_opencvs_construction).
    assert_close(
        "laplacian level 0",
        &download_gray(&lap[0]),
        &opencv("camera_laplevel0"),
        0.0,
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
    let mut cpu = crate::common::random(37, 23, 4, 11);
    cpu.data.iter_mut().for_each(|v| *v /= 255.0);
    let img = crate::common::upload_rgba(&cpu);
    let mut rec = g.recorder();
    let lap = rec.laplacian_pyramid(&img, 4, Border::Replicate).unwrap();
    let back = rec.collapse_laplacian(&lap).unwrap();
    rec.submit().unwrap();
    assert_eq!((lap[1].width(), lap[1].height()), (19, 12));
    assert_close(
        "collapse rgba",
        &crate::common::download_rgba(&back),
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
    let small = upload_gray(&crate::common::random(64, 96, 1, 3));
    let mut rec = g.recorder();
    let e = rec
        .pyramid_blend(&a, &small, &mask, 4, Border::Reflect101)
        .unwrap_err();
    assert!(e.to_string().contains("128x96"), "{e}");
}

/// The unit roundoff of f32.
const U: f32 = f32::EPSILON / 2.0;

/// Every level of Laplacian pyramids against the same construction with cv2.pyrDown and
/// cv2.pyrUp (tests/data/make_opencv_refs.py): a colour crop of odd size with the replicate
/// border, a grey one with reflect-101. A pyrUp that returned zeros, or the wrong border,
/// would still collapse to the input; it cannot match these.
///
/// Tolerances, per side (gpucv and OpenCV both work in f32 with the dyadic binomial taps,
/// 1 4 6 4 1 over 16 down and 1 6 1 or 4 4 over 8 up): level 0 holds integers; a pyrDown of
/// multiples of 2^-8k gives multiples of 2^-8(k+1), exact while they fit 24 bits at values up
/// to 255, that is Gaussian levels 1 and 2 (16 and 24 bits), and pyrUp of level 1 (22 bits):
/// so Laplacian level 0 is exact on both sides. Beyond, any summation order of positive
/// weights summing to 1 on values up to 255 errs by at most n u 255 (n the terms: 25 down, 9
/// up) on top of its input's error, and the subtraction rounds once (u 255): level 1 is
/// 10 u 255 off (pyrUp of exact level 2, then the difference), level 2 35 u 255 (level 3 is
/// 25 u 255 off, its pyrUp 9 more, the difference 1), the top level 3 25 u 255. Both sides:
/// twice that.
#[test]
fn laplacian_levels_match_opencvs_construction() {
    let g = gpu();
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(crate::common::data("opencv/manifest.json")).unwrap(),
    )
    .unwrap();
    let refs: Vec<&serde_json::Value> = manifest["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["checked_in"] == "tests/suite/pyramid.rs")
        .collect();
    let per_side = [0.0, 10.0 * U * 255.0, 35.0 * U * 255.0, 25.0 * U * 255.0];
    let mut checked = 0;
    for first in refs.iter().filter(|e| e["level"] == 0) {
        let levels = first["levels"].as_u64().unwrap() as usize;
        assert_eq!(levels, 4, "the tolerances above are for four levels");
        let (cw, ch) = (
            first["crop"][0].as_u64().unwrap() as usize,
            first["crop"][1].as_u64().unwrap() as usize,
        );
        let input = first["input"].as_str().unwrap();
        let full = load(&format!("{input}_128x96.png"));
        let c = full.channels;
        let crop = gpucv::cpu::CpuImage::new(
            cw,
            ch,
            c,
            (0..ch)
                .flat_map(|y| full.data[y * full.width * c..(y * full.width + cw) * c].to_vec())
                .collect(),
        );
        let border = Border::parse(first["border"].as_str().unwrap()).unwrap();
        let mut rec = g.recorder();
        let got: Vec<gpucv::cpu::CpuImage> = if c == 1 {
            let lap = rec
                .laplacian_pyramid(&upload_gray(&crop), levels as u32, border)
                .unwrap();
            rec.submit().unwrap();
            lap.iter().map(download_gray).collect()
        } else {
            let lap = rec
                .laplacian_pyramid(&crate::common::upload_rgba(&crop), levels as u32, border)
                .unwrap();
            rec.submit().unwrap();
            lap.iter().map(crate::common::download_rgba).collect()
        };
        for e in refs.iter().filter(|e| {
            e["input"] == first["input"]
                && e["crop"] == first["crop"]
                && e["border"] == first["border"]
        }) {
            let level = e["level"].as_u64().unwrap() as usize;
            let name = e["file"].as_str().unwrap().trim_end_matches(".pfm");
            let want = opencv(name);
            // Colour references hold R, G, B.
            assert_close(name, &got[level], &want, 2.0 * per_side[level], Some(3));
            checked += 1;
        }
    }
    assert_eq!(checked, 8, "two pyramids of four levels");
}

/// Both shapes of pyrDown (four outputs of eight rows an invocation, streamed through
/// registers, on CPU adapters; one output an invocation on GPUs) against the definition,
/// dst(x, y) = sum k(i) k(j) src(2x + i - 2, 2y + j - 2) / 256 with k = (1 4 6 4 1), summed in
/// f64: grey and colour, odd and even sizes, every border pyrDown takes.
#[test]
fn pyr_down_of_both_shapes_is_the_binomial_definition() {
    use gpucv::cpu::CpuImage;
    use gpucv::{GpuImage, Gray, KernelShape, Rgba};
    let k = [1.0f64, 4.0, 6.0, 4.0, 1.0];
    let reference = |img: &CpuImage, b: Border| -> Vec<f32> {
        let (w, h) = (img.width.div_ceil(2), img.height.div_ceil(2));
        let mut out = Vec::with_capacity(w * h * img.channels);
        for y in 0..h {
            for x in 0..w {
                for c in 0..img.channels {
                    let mut acc = 0.0f64;
                    for (j, kj) in k.iter().enumerate() {
                        for (i, ki) in k.iter().enumerate() {
                            let (sx, sy) =
                                (2 * x as i64 + i as i64 - 2, 2 * y as i64 + j as i64 - 2);
                            acc += ki * kj * f64::from(img.at(sx, sy, c, b));
                        }
                    }
                    out.push((acc / 256.0) as f32);
                }
            }
        }
        out
    };
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = crate::common::gpu_of_shape(shape);
        for (i, &(w, h)) in [(1usize, 1usize), (5, 3), (37, 29), (64, 40), (70, 41)]
            .iter()
            .enumerate()
        {
            for b in [Border::Reflect101, Border::Replicate, Border::Reflect] {
                let grey = crate::common::random(w, h, 1, 40 + i as u64);
                let gi = GpuImage::<Gray>::from_slice(&g, w as u32, h as u32, &grey.data).unwrap();
                let colour = crate::common::random(w, h, 4, 60 + i as u64);
                let ci = GpuImage::<Rgba>::from_slice(
                    &g,
                    w as u32,
                    h as u32,
                    bytemuck::cast_slice::<f32, [f32; 4]>(&colour.data),
                )
                .unwrap();
                let mut rec = g.recorder();
                let go = rec.pyr_down(&gi, b).unwrap();
                let co = rec.pyr_down(&ci, b).unwrap();
                rec.submit().unwrap();
                let (ow, oh) = (w.div_ceil(2), h.div_ceil(2));
                let name = format!("pyr_down {shape:?} {w}x{h} {b:?}");
                assert_close(
                    &format!("{name} grey"),
                    &CpuImage::new(ow, oh, 1, go.download(&g).unwrap()),
                    &CpuImage::new(ow, oh, 1, reference(&grey, b)),
                    1e-4,
                    None,
                );
                let colour_out: Vec<f32> = co.download(&g).unwrap().into_iter().flatten().collect();
                assert_close(
                    &format!("{name} colour"),
                    &CpuImage::new(ow, oh, 4, colour_out),
                    &CpuImage::new(ow, oh, 4, reference(&colour, b)),
                    1e-4,
                    None,
                );
            }
        }
    }
}
