//! The `gpucv` binary as a user runs it: outputs in every format, and one clear line on
//! stderr with a non-zero exit for bad input, with nothing half-written or overwritten.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::*;
use gpucv::io::{read_image, HostImage};

fn gpucv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gpucv"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/output/cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Asserts failure with exactly one non-empty stderr line mentioning `needle`.
fn fails_with(out: &Output, needle: &str) {
    assert!(!out.status.success(), "expected failure");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.contains("XDG_RUNTIME_DIR"))
        .collect();
    assert_eq!(lines.len(), 1, "one line on stderr, got: {stderr}");
    assert!(
        lines[0].contains(needle),
        "{:?} does not mention {needle:?}",
        lines[0]
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn blur_writes_pfm_matching_opencv_and_png() {
    let input = data("camera_128x96.png");
    let pfm = tmp("camera_blur.pfm");
    let out = gpucv(&[
        "blur",
        input.to_str().unwrap(),
        "-o",
        pfm.to_str().unwrap(),
        "--sigma",
        "1",
        "--ksize",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let HostImage::Gray {
        width,
        height,
        data: px,
    } = read_image(&pfm).unwrap()
    else {
        panic!("grey PFM expected")
    };
    let got = gpucv::cpu::CpuImage::new(width as usize, height as usize, 1, px);
    assert_close("cli_blur", &got, &opencv("camera_gauss5_s1"), 1e-4, None);

    let png = tmp("astronaut_median.png");
    let out = gpucv(&[
        "median",
        data("astronaut_128x96.png").to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--ksize",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let HostImage::Rgba { width, height, .. } = read_image(&png).unwrap() else {
        panic!("colour PNG expected")
    };
    assert_eq!((width, height), (128, 96));
}

#[test]
fn every_filter_command_runs() {
    let input = data("coins_128x96.png");
    let i = input.to_str().unwrap();
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "conv.png",
            vec!["conv", i, "--weights", "0,-1,0;-1,5,-1;0,-1,0"],
        ),
        ("box.tif", vec!["box", i, "--ksize", "5", "--height", "3"]),
        (
            "bilateral.jpg",
            vec![
                "bilateral",
                i,
                "--d",
                "5",
                "--sigma-color",
                "20",
                "--sigma-space",
                "2",
            ],
        ),
        (
            "gray.png",
            vec![
                "gray",
                data("astronaut_128x96.png")
                    .to_str()
                    .unwrap()
                    .to_owned()
                    .leak(),
                "--rec709",
            ],
        ),
        (
            "blur_wrap.png",
            vec!["blur", i, "--sigma", "2", "--border", "wrap"],
        ),
    ];
    for (name, mut args) in cases {
        let out_path = tmp(name);
        let o = out_path.to_str().unwrap().to_owned();
        args.push("-o");
        args.push(o.leak());
        let out = gpucv(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let img = read_image(&out_path).unwrap();
        assert_eq!(img.size(), (128, 96), "{name}");
    }
}

#[test]
fn bad_input_gives_one_clear_line() {
    let input = data("camera_128x96.png");
    let i = input.to_str().unwrap();
    let out_path = tmp("never.png");
    let _ = std::fs::remove_file(&out_path);
    let o = out_path.to_str().unwrap();
    fails_with(
        &gpucv(&["blur", "/no/such/file.png", "-o", o]),
        "cannot read",
    );
    let garbage = tmp("garbage.png");
    std::fs::write(&garbage, b"not an image at all").unwrap();
    fails_with(
        &gpucv(&["blur", garbage.to_str().unwrap(), "-o", o]),
        "cannot decode",
    );
    fails_with(&gpucv(&["blur", i, "-o", o, "--ksize", "4"]), "odd");
    fails_with(&gpucv(&["blur", i, "-o", o, "--ksize", "33"]), "31");
    fails_with(&gpucv(&["blur", i, "-o", o, "--sigma", "0"]), "sigma");
    fails_with(&gpucv(&["blur", i, "-o", o, "--sigma", "-1"]), "sigma");
    fails_with(&gpucv(&["median", i, "-o", o, "--ksize", "7"]), "3 and 5");
    fails_with(&gpucv(&["conv", i, "-o", o, "--weights", "1,2;3,4"]), "odd");
    fails_with(
        &gpucv(&["blur", i, "-o", o, "--frobnicate"]),
        "--frobnicate",
    );
    fails_with(&gpucv(&["blur", i, "-o", "out.bmpx"]), "output format");
    fails_with(
        &gpucv(&["blur", i, "-o", "/no/such/dir/out.png"]),
        "folder does not exist",
    );
    let empty_pfm = tmp("empty.pfm");
    std::fs::write(&empty_pfm, b"Pf\n0 0\n-1.0\n").unwrap();
    fails_with(
        &gpucv(&["blur", empty_pfm.to_str().unwrap(), "-o", o]),
        "PFM",
    );
    assert!(
        !out_path.exists(),
        "no output may be left behind by a failed run"
    );
    let leftovers: Vec<_> = std::fs::read_dir(out_path.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn an_input_is_never_overwritten() {
    let copy = tmp("keep_me.png");
    std::fs::copy(data("camera_128x96.png"), &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let c = copy.to_str().unwrap();
    fails_with(&gpucv(&["blur", c, "-o", c]), "overwrite the input");
    // The same file by another spelling of its path.
    let other = format!("{}/../cli/keep_me.png", copy.parent().unwrap().display());
    fails_with(&gpucv(&["median", c, "-o", &other]), "overwrite the input");
    assert_eq!(std::fs::read(&copy).unwrap(), before);
}

#[test]
fn adapter_choice_follows_the_environment() {
    let with_env = |vars: &[(&str, &str)]| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_gpucv"));
        cmd.arg("info");
        for (k, v) in vars {
            cmd.env(k, v);
        }
        cmd.output().unwrap()
    };
    fails_with(
        &with_env(&[("WGPU_ADAPTER_NAME", "no-such-adapter")]),
        "matches no adapter",
    );
    // No Vulkan driver at all: the error names the package that provides one.
    fails_with(
        &with_env(&[
            ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
            ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
            ("WGPU_BACKEND", "vulkan"),
        ]),
        "mesa-vulkan-drivers",
    );
    let name = gpu().adapter_name();
    let out = with_env(&[("WGPU_ADAPTER_NAME", &name[..4])]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains(&name));
}

#[test]
fn info_and_demo_run() {
    let out = gpucv(&["info"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("max_storage_buffer_binding_size"), "{text}");
    let dir = tmp("demo");
    let out = gpucv(&["demo", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("ms GPU"), "{text}");
    for f in [
        "astronaut_gaussian.png",
        "astronaut_bilateral.png",
        "camera_sharpen.png",
    ] {
        let img = read_image(&dir.join(f)).unwrap();
        assert_eq!(img.size(), (256, 256), "{f}");
    }
}

#[test]
fn bench_prints_the_roofline_table() {
    let json = tmp("bench.json");
    let out = gpucv(&[
        "bench",
        "--size",
        "64x48",
        "--iters",
        "2",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("copy roofline") && text.contains("gaussian_5x5_gray") && text.contains('%'),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.len() >= 15);
    assert!(rows.iter().all(|r| r["gpu_ms"].as_f64().unwrap() > 0.0));
    fails_with(&gpucv(&["bench", "--size", "0x10"]), "no pixels");
}
