//! GPU kernels against OpenCV 5.1's output on real images (tests/data/opencv, made once by
//! tests/data/make_opencv_refs.py; no Python at test time). Values are on the 0..255 scale.

use crate::common::*;
use gpucv::cpu::CpuImage;
use gpucv::{Border, Kernel2d, Luma};
use serde_json::Value;

fn border(name: &str) -> Border {
    Border::parse(name).unwrap()
}

fn kernel1d(manifest: &Value, name: &str) -> Vec<f32> {
    manifest["kernels"][name]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect()
}

fn kernel2d(manifest: &Value, name: &str) -> Kernel2d {
    let rows = manifest["kernels"][name].as_array().unwrap();
    let h = rows.len() as u32;
    let w = rows[0].as_array().unwrap().len() as u32;
    let data = rows
        .iter()
        .flat_map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap() as f32)
        })
        .collect();
    Kernel2d::new(w, h, data).unwrap()
}

/// Runs the manifest's operation on the GPU; colour images run as RGBA, and the comparison
/// uses their three colour channels.
fn run(manifest: &Value, entry: &Value, input: &CpuImage) -> CpuImage {
    let g = gpu();
    let op = entry["op"].as_str().unwrap();
    let b = entry
        .get("border")
        .and_then(Value::as_str)
        .map(border)
        .unwrap_or_default();
    let mut rec = g.recorder();
    macro_rules! apply {
        ($img:expr) => {{
            let img = $img;
            match op {
                "gaussian" => rec.gaussian_blur(
                    &img,
                    entry["ksize"].as_u64().unwrap() as u32,
                    entry["sigma"].as_f64().unwrap() as f32,
                    b,
                ),
                "filter2d" => rec.filter2d(
                    &img,
                    &kernel2d(manifest, entry["kernel"].as_str().unwrap()),
                    b,
                ),
                "separable" => rec.sep_filter2d(
                    &img,
                    &kernel1d(manifest, entry["kx"].as_str().unwrap()),
                    &kernel1d(manifest, entry["ky"].as_str().unwrap()),
                    b,
                ),
                "box" => {
                    let (kw, kh) = match entry.get("ksize") {
                        Some(k) => (k.as_u64().unwrap() as u32, k.as_u64().unwrap() as u32),
                        None => (
                            entry["kw"].as_u64().unwrap() as u32,
                            entry["kh"].as_u64().unwrap() as u32,
                        ),
                    };
                    rec.box_filter(&img, kw, kh, entry["normalize"].as_bool().unwrap(), b)
                }
                "median" => rec.median_blur(&img, entry["ksize"].as_u64().unwrap() as u32),
                "bilateral" => rec.bilateral_filter(
                    &img,
                    entry["d"].as_i64().unwrap() as i32,
                    entry["sigma_color"].as_f64().unwrap() as f32,
                    entry["sigma_space"].as_f64().unwrap() as f32,
                    b,
                ),
                "sobel" => rec.sobel(
                    &img,
                    entry["dx"].as_u64().unwrap() as u32,
                    entry["dy"].as_u64().unwrap() as u32,
                    entry["ksize"].as_i64().unwrap() as i32,
                    entry["scale"].as_f64().unwrap() as f32,
                    b,
                ),
                "laplacian" => rec.laplacian(
                    &img,
                    entry["ksize"].as_u64().unwrap() as u32,
                    entry["scale"].as_f64().unwrap() as f32,
                    b,
                ),
                "pyr_down" => rec.pyr_down(&img, b),
                "resize" => {
                    let size = entry["size"].as_array().unwrap();
                    rec.resize(
                        &img,
                        size[0].as_u64().unwrap() as u32,
                        size[1].as_u64().unwrap() as u32,
                        gpucv::geometry::Interp::parse(entry["interp"].as_str().unwrap()).unwrap(),
                    )
                }
                "pyr_up" => {
                    let size = entry["size"].as_array().unwrap();
                    rec.pyr_up_to(
                        &img,
                        size[0].as_u64().unwrap() as u32,
                        size[1].as_u64().unwrap() as u32,
                    )
                }
                "laplacian_level" => rec
                    .laplacian_pyramid(&img, 2, b)
                    .map(|levels| levels[0].clone()),
                other => panic!("unknown op {other}"),
            }
            .unwrap()
        }};
    }
    if op == "gray" {
        let out = rec.to_gray(&upload_rgba(input), Luma::Rec601).unwrap();
        rec.submit().unwrap();
        return download_gray(&out);
    }
    // Pyramid references may use a crop (odd sizes) from the top-left corner.
    let cropped;
    let input = match entry.get("crop").and_then(Value::as_array) {
        Some(c) => {
            let (w, h) = (
                c[0].as_u64().unwrap() as usize,
                c[1].as_u64().unwrap() as usize,
            );
            let ch = input.channels;
            let data = (0..h)
                .flat_map(|y| input.data[y * input.width * ch..(y * input.width + w) * ch].to_vec())
                .collect();
            cropped = CpuImage::new(w, h, ch, data);
            &cropped
        }
        None => input,
    };
    if input.channels == 1 {
        let out = apply!(upload_gray(input));
        rec.submit().unwrap();
        download_gray(&out)
    } else {
        let out = apply!(upload_rgba(input));
        rec.submit().unwrap();
        download_rgba(&out)
    }
}

/// Tolerance per operation, absolute on the 0..255 scale. Both sides compute in f32, in
/// different orders, so sums of many taps differ by a few ulp of their magnitude; OpenCV's
/// 32F bilateral filter interpolates exp() from a 4096-bin table.
fn tolerance(op: &str, entry: &Value) -> f32 {
    match op {
        "gaussian" | "box" => 1e-4,
        "separable" => 2e-4,
        "filter2d" => 1e-3,
        "median" => 0.0,
        "bilateral" => 2e-3,
        "gray" => 1e-4,
        // Integer taps on integer inputs: every partial sum is an exact float, so any order of
        // summation gives OpenCV's value exactly; 1e-5 is the bound.
        "sobel" | "laplacian" => 1e-5,
        // Binomial taps on integers: exact sums, then a power-of-two division.
        "pyr_down" | "pyr_up" => 1e-5,
        // cv2.resize's float path: the same positions and weights (f32 against OpenCV's f32
        // tables), sums in another order: 1e-4 absolute on this 0..255 scale (the issue's
        // 1e-4, 255 times tighter than on a 0..1 scale), except bicubic, whose 16 taps with
        // negative lobes reach partial sums near 300 and differ by up to ~16 f32 ulp of them:
        // 5e-4 (2e-6 of full scale).
        "resize" if entry["interp"] == "cubic" => 5e-4,
        "resize" => 1e-4,
        // Two exact pyramid sums, then a subtraction that rounds once.
        "laplacian_level" => 1e-4,
        _ => panic!("no tolerance for {entry}"),
    }
}

#[test]
fn every_opencv_reference_matches() {
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let inputs = [
        ("camera", load("camera_128x96.png")),
        ("coins", load("coins_128x96.png")),
        ("astronaut", load("astronaut_128x96.png")),
    ];
    let outputs = manifest["outputs"].as_array().unwrap();
    let (mut checked, mut elsewhere) = (0usize, 0usize);
    for entry in outputs {
        let file = entry["file"].as_str().unwrap();
        // These take two inputs or a template, or need relative tolerances, and have tests of
        // their own: pyramid blending in tests/suite/pyramid.rs, Canny in tests/suite/edges.rs,
        // matchTemplate in tests/suite/matching.rs, corner responses in tests/suite/features.rs.
        if matches!(
            entry["op"].as_str().unwrap(),
            "pyramid_blend" | "canny" | "match_template" | "corner_min_eigen" | "corner_harris"
        ) {
            elsewhere += 1;
            continue;
        }
        // References made for one test file (with tolerances derived there): that file must
        // exist and pick its references from the manifest by its own name.
        if let Some(test) = entry.get("checked_in").and_then(Value::as_str) {
            let source = std::fs::read_to_string(
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(test),
            )
            .unwrap_or_else(|e| panic!("{file}: {test}: {e}"));
            assert!(
                source.contains(&format!("\"{test}\"")),
                "{file}: {test} does not select its references"
            );
            elsewhere += 1;
            continue;
        }
        let name = file.trim_end_matches(".pfm");
        let input = &inputs
            .iter()
            .find(|(n, _)| *n == entry["input"].as_str().unwrap())
            .unwrap()
            .1;
        let expected = opencv(name);
        let actual = run(&manifest, entry, input);
        let op = entry["op"].as_str().unwrap();
        // Colour references hold R, G, B; the GPU result's alpha is not compared.
        assert_close(name, &actual, &expected, tolerance(op, entry), Some(3));
        checked += 1;
    }
    // Every reference in the manifest is checked here or by its own test, and every file in
    // tests/data/opencv is one the manifest lists (no stale or unlisted reference).
    assert_eq!(checked + elsewhere, outputs.len());
    assert!(checked > 0 && elsewhere > 0);
    let geo = &manifest["geometry"];
    let mut listed: std::collections::BTreeSet<String> = outputs
        .iter()
        .chain(geo["warps"].as_array().unwrap())
        .map(|e| e["file"].as_str().unwrap().to_string())
        .collect();
    listed.extend(
        geo["rigs"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|r| r.get("left_image").and_then(Value::as_str))
            .map(str::to_string),
    );
    listed.insert(manifest["flo_7x5"]["file"].as_str().unwrap().to_string());
    listed.insert("manifest.json".to_string());
    let on_disk: std::collections::BTreeSet<String> = std::fs::read_dir(data("opencv"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(
        on_disk.symmetric_difference(&listed).collect::<Vec<_>>(),
        Vec::<&String>::new(),
        "files in tests/data/opencv and the manifest differ"
    );
    println!("{checked} references checked here, {elsewhere} in their own tests");
}

/// The acceptance check, spelled out: Gaussian 5x5 sigma 1 on a real photograph
/// matches cv2.GaussianBlur within 1e-4.
#[test]
fn gaussian_5x5_sigma1_matches_opencv_within_1e4() {
    let g = gpu();
    let img = upload_gray(&load("camera_128x96.png"));
    let mut rec = g.recorder();
    let out = rec.gaussian_blur(&img, 5, 1.0, Border::Reflect101).unwrap();
    rec.submit().unwrap();
    assert_close(
        "gauss5_s1",
        &download_gray(&out),
        &opencv("camera_gauss5_s1"),
        1e-4,
        None,
    );
}
