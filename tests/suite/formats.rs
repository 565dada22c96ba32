//! Image files as users have them: every format gpucv reads, value for value against files
//! written by OpenCV's encoders, round trips through every format it writes, and colour to
//! grey equal to `cv2.cvtColor(COLOR_BGR2GRAY)` bit for bit on real photographs, in the host
//! conversion, on the GPU and from the command line.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::*;
use gpucv::io::{self, Depth, HostImage};
use gpucv::{GpuImage, Luma, Rgba8};

fn formats(name: &str) -> PathBuf {
    data(&format!("formats/{name}"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/output/formats");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The pattern tests/data/make_format_refs.py wrote: (1237 (x + shift) + 4099 y) mod 2^bits.
fn pattern(x: u32, y: u32, shift: u32, bits: u32) -> u32 {
    (1237 * (x + shift) + 4099 * y) % (1 << bits)
}

/// The value gpucv reads for a sample of `bits` bits: 0..255, as `v * 255 / (2^bits - 1)`.
fn scaled(v: u32, bits: u32) -> f32 {
    v as f32 * 255.0 / ((1u32 << bits) - 1) as f32
}

fn samples(img: &HostImage) -> Vec<[f32; 3]> {
    match img {
        HostImage::Gray { data, .. } => data.iter().map(|&v| [v; 3]).collect(),
        HostImage::Rgba { data, .. } => data.iter().map(|p| [p[0], p[1], p[2]]).collect(),
    }
}

/// Float tolerance of a 16-bit sample scaled to 0..255: a few f32 ulps at 255.
const SCALED_TOL: f32 = 1e-4;

#[test]
fn every_input_format_reads_opencvs_files_value_for_value() {
    let cases: &[(&str, u32, bool, Depth)] = &[
        ("gray8.pgm", 8, false, Depth::U8),
        ("gray8_ascii.pgm", 8, false, Depth::U8),
        ("gray16.pgm", 16, false, Depth::U16),
        ("rgb8.ppm", 8, true, Depth::U8),
        ("rgb8_ascii.ppm", 8, true, Depth::U8),
        ("rgb16.ppm", 16, true, Depth::U16),
        ("gray8.png", 8, false, Depth::U8),
        ("gray16.png", 16, false, Depth::U16),
        ("rgb8.png", 8, true, Depth::U8),
        ("rgb16.png", 16, true, Depth::U16),
        ("gray8.tif", 8, false, Depth::U8),
        ("gray16.tif", 16, false, Depth::U16),
        ("rgb8.tif", 8, true, Depth::U8),
        ("rgb16.tif", 16, true, Depth::U16),
        ("gray8.bmp", 8, false, Depth::U8),
        ("rgb8.bmp", 8, true, Depth::U8),
        ("rgb8.webp", 8, true, Depth::U8),
    ];
    for &(name, bits, colour, want_depth) in cases {
        let (img, depth) =
            io::read_image_with_depth(&formats(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(img.size(), (40, 30), "{name}");
        assert_eq!(depth, want_depth, "{name}");
        if colour {
            assert!(
                matches!(img, HostImage::Rgba { .. }),
                "{name} reads as colour"
            );
        }
        for (i, px) in samples(&img).iter().enumerate() {
            let (x, y) = (i as u32 % 40, i as u32 / 40);
            for (c, &v) in px.iter().enumerate() {
                let shift = if colour { 7 * c as u32 } else { 0 };
                let want = scaled(pattern(x, y, shift, bits), bits);
                assert!(
                    (v - want).abs() <= SCALED_TOL,
                    "{name} ({x},{y}) channel {c}: {v} != {want}"
                );
            }
        }
    }
}

#[test]
fn every_output_format_round_trips() {
    let (w, h) = (23u32, 17u32);
    let gray = HostImage::Gray {
        width: w,
        height: h,
        data: (0..w * h).map(|i| (i * 7 % 256) as f32).collect(),
    };
    let rgba = HostImage::Rgba {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| {
                [
                    (i % 256) as f32,
                    (i * 3 % 256) as f32,
                    (i * 11 % 256) as f32,
                    255.0,
                ]
            })
            .collect(),
    };
    // Lossless 8-bit formats give back the same integers.
    for ext in ["png", "tif", "pgm", "ppm", "pnm", "pam", "bmp", "webp"] {
        for (kind, img) in [("gray", &gray), ("rgba", &rgba)] {
            let path = tmp(&format!("round_{kind}.{ext}"));
            io::write_image(&path, img).unwrap_or_else(|e| panic!("{ext} {kind}: {e}"));
            let (back, depth) = io::read_image_with_depth(&path).unwrap();
            assert_eq!(depth, Depth::U8, "{ext} {kind}");
            let (a, b) = (samples(img), samples(&back));
            // A .pgm holds grey: colour is written as cvtColor's grey of it.
            let want: Vec<[f32; 3]> = if ext == "pgm" && kind == "rgba" {
                samples(&img.to_gray(Depth::U8, Luma::Rec601))
                    .into_iter()
                    .map(|p| p.map(|v| v.round_ties_even()))
                    .collect()
            } else {
                a
            };
            assert_eq!(want, b, "{ext} {kind} round trip");
        }
    }
    // 16-bit PNG, TIFF and PNM keep 16 bits: a value off the 8-bit grid comes back within
    // half a 16-bit step (255 / 65535 / 2 on gpucv's scale).
    let fine = HostImage::Gray {
        width: 3,
        height: 1,
        data: vec![0.1, 100.37, 254.99],
    };
    for ext in ["png", "tif", "pgm", "ppm", "pam"] {
        let path = tmp(&format!("round16.{ext}"));
        io::write_image_as(&path, &fine, Depth::U16).unwrap();
        let (back, depth) = io::read_image_with_depth(&path).unwrap();
        assert_eq!(depth, Depth::U16, "{ext}");
        for (a, b) in samples(&fine).iter().zip(samples(&back)) {
            assert!(
                (a[0] - b[0]).abs() <= 255.0 / 65535.0 / 2.0 + SCALED_TOL,
                "{ext}: {a:?} {b:?}"
            );
        }
    }
    assert!(
        io::write_image(&tmp("x.pbm"), &gray).is_err(),
        "1-bit PBM is refused"
    );
}

/// The colour photographs and boundary colours of tests/data/make_gray_refs.py, with OpenCV's
/// cvtColor grey of each.
fn gray_cases() -> Vec<(HostImage, Vec<f32>, &'static str)> {
    ["chelsea", "coffee", "astronaut", "boundary"]
        .into_iter()
        .map(|name| {
            let colour = io::read_image(&data(&format!("gray/{name}.png"))).unwrap();
            let cv = match io::read_image(&data(&format!("gray/{name}_cv_gray.png"))).unwrap() {
                HostImage::Gray { data, .. } => data,
                HostImage::Rgba { .. } => panic!("the reference is grey"),
            };
            (colour, cv, name)
        })
        .collect()
}

#[test]
fn colour_to_grey_equals_opencv_bit_for_bit() {
    let gpu = gpu();
    for (colour, cv, name) in gray_cases() {
        // On the host, for 8-bit input.
        assert_eq!(
            colour.gray_values(Depth::U8, Luma::Rec601),
            cv,
            "{name}: host"
        );
        // On the GPU, from packed RGBA8.
        let (w, h) = colour.size();
        let HostImage::Rgba { data, .. } = &colour else {
            panic!("{name} is colour")
        };
        let px: Vec<[u8; 4]> = data.iter().map(|p| p.map(|v| v as u8)).collect();
        let packed = GpuImage::<Rgba8>::from_slice(gpu, w, h, &px).unwrap();
        let mut rec = gpu.recorder();
        let g = rec.to_gray8(&packed, Luma::Rec601).unwrap();
        rec.submit().unwrap();
        assert_eq!(g.download(gpu).unwrap(), cv, "{name}: GPU");
    }
    // The weights themselves: white stays white, and they sum to 2^15.
    for luma in [Luma::Rec601, Luma::Rec709] {
        assert_eq!(luma.fixed_weights().iter().sum::<u32>(), 1 << 15);
        assert_eq!(luma.gray8(255, 255, 255), 255);
    }
}

#[test]
#[cfg(feature = "cli")]
fn the_command_line_converts_colour_files_as_opencv() {
    let bin = env!("CARGO_BIN_EXE_gpucv");
    for name in ["chelsea", "boundary"] {
        let out = tmp(&format!("{name}_gray.png"));
        let run = Command::new(bin)
            .args(["gray"])
            .arg(data(&format!("gray/{name}.png")))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert_eq!(
            io::read_image(&out).unwrap(),
            io::read_image(&data(&format!("gray/{name}_cv_gray.png"))).unwrap(),
            "gpucv gray {name}"
        );
    }
    // A grey operation given a colour file works on cvtColor's grey: Canny equals cv2.Canny of
    // cv2.cvtColor(imread(f), COLOR_BGR2GRAY) on every pixel.
    let out = tmp("astronaut_canny.png");
    let run = Command::new(bin)
        .args(["canny"])
        .arg(data("astronaut_256.png"))
        .arg("-o")
        .arg(&out)
        .args(["--low", "50", "--high", "150"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        io::read_image(&out).unwrap(),
        io::read_image(&data("opencv/canny_astro256_50_150_k3_l1.png")).unwrap(),
        "gpucv canny on a colour file"
    );
}

#[test]
#[cfg(feature = "cli")]
fn sixteen_bit_input_keeps_its_precision_through_a_filter() {
    // A 16-bit grey file through `gpucv box` (a 1x1 box is the identity) comes out 16-bit with
    // the same samples, as cv2.boxFilter on a uint16 array.
    let bin = env!("CARGO_BIN_EXE_gpucv");
    let out = tmp("gray16_box.png");
    let run = Command::new(bin)
        .args(["box"])
        .arg(formats("gray16.png"))
        .arg("-o")
        .arg(&out)
        .args(["--ksize", "1"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let (back, depth) = io::read_image_with_depth(&out).unwrap();
    assert_eq!(depth, Depth::U16);
    let (src, _) = io::read_image_with_depth(&formats("gray16.png")).unwrap();
    for (a, b) in samples(&src).iter().zip(samples(&back)) {
        assert!((a[0] - b[0]).abs() <= SCALED_TOL, "{a:?} {b:?}");
    }
}
