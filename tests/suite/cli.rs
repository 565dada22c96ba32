//! The `gpucv` binary as a user runs it: outputs in every format, and one clear line on
//! stderr with a non-zero exit for bad input, with nothing half-written or overwritten.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::*;
use gpucv::io::{read_image, HostImage};
use gpucv::{Border, GpuImage, Gray};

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
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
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
    // Each command's output (PFM: no rounding) against the CPU twin of what its options ask
    // for, so that an option the front end drops or misreads fails. The file formats are
    // tested on their own (tests/suite/formats.rs) and by filters_write_every_format below.
    let coins = data("coins_128x96.png");
    let astro = data("astronaut_128x96.png");
    let (i, a) = (coins.to_str().unwrap(), astro.to_str().unwrap());
    let src = load("coins_128x96.png");
    let third = [1.0f32 / 3.0; 3];
    let fifth = [1.0f32 / 5.0; 5];
    let taps = gpucv::filter::gaussian_kernel(17, 2.0); // sigma 2: ksize round(8 sigma + 1) | 1
    let sharpen = gpucv::Kernel2d::new(3, 3, vec![0., -1., 0., -1., 5., -1., 0., -1., 0.]).unwrap();
    let HostImage::Rgba { data: rgba, .. } = read_image(&astro).unwrap() else {
        panic!("a colour photograph")
    };
    let rec709: Vec<f32> = rgba
        .iter()
        .map(|p| f32::from(gpucv::Luma::Rec709.gray8(p[0] as u8, p[1] as u8, p[2] as u8)))
        .collect();
    // Tolerances: integer taps on integer data are exact in f32; a normalised box or Gaussian
    // of n taps sums n products below 255 in each pass, within n * 255 * 2^-24 per pass, well
    // under 1e-3; the bilateral filter's exp() and f32 weighted mean, a relative 1e-5 of 255
    // (3e-3, as tests/suite/filters.rs holds it).
    let cases: Vec<(&str, Vec<&str>, gpucv::cpu::CpuImage, f32)> = vec![
        (
            "conv",
            vec!["conv", i, "--weights", "0,-1,0;-1,5,-1;0,-1,0"],
            gpucv::cpu::filter2d(&src, &sharpen, Border::Reflect101),
            0.0,
        ),
        (
            "box_5x3",
            vec!["box", i, "--ksize", "5", "--height", "3"],
            gpucv::cpu::sep_filter2d(&src, &fifth, &third, Border::Reflect101),
            1e-3,
        ),
        (
            "box_sum",
            vec!["box", i, "--ksize", "3", "--sum"],
            gpucv::cpu::sep_filter2d(&src, &[1.0; 3], &[1.0; 3], Border::Reflect101),
            0.0,
        ),
        (
            "bilateral",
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
            gpucv::cpu::bilateral_filter(&src, 2, 20.0, 2.0, Border::Reflect101),
            3e-3,
        ),
        (
            "gray709",
            vec!["gray", a, "--rec709"],
            gpucv::cpu::CpuImage::new(128, 96, 1, rec709),
            0.0,
        ),
        (
            "blur_wrap",
            vec!["blur", i, "--sigma", "2", "--border", "wrap"],
            gpucv::cpu::sep_filter2d(&src, &taps, &taps, Border::Wrap),
            1e-3,
        ),
    ];
    for (name, mut args, expected, tol) in cases {
        let out_path = tmp(&format!("{name}.pfm"));
        let o = out_path.to_str().unwrap().to_owned();
        args.push("-o");
        args.push(o.leak());
        ok(&gpucv(&args));
        let got = load_path(&out_path);
        assert_close(name, &got, &expected, tol, None);
    }
}

#[test]
fn filters_write_every_format() {
    // The same box filter as PFM and as 8-bit TIFF and JPEG: the TIFF is the PFM rounded half
    // to even (as saturate_cast), the JPEG within its compression error of it.
    let coins = data("coins_128x96.png");
    let i = coins.to_str().unwrap();
    let mut outs = Vec::new();
    for ext in ["pfm", "tif", "jpg"] {
        let p = tmp(&format!("box_formats.{ext}"));
        ok(&gpucv(&[
            "box",
            i,
            "--ksize",
            "5",
            "-o",
            p.to_str().unwrap(),
        ]));
        outs.push(load_path(&p));
    }
    let rounded: Vec<f32> = outs[0]
        .data
        .iter()
        .map(|v| v.round_ties_even().clamp(0.0, 255.0))
        .collect();
    // A value within f32 rounding of a half level may round either way: 1 level there.
    for (k, (t, r)) in outs[1].data.iter().zip(&rounded).enumerate() {
        let near_half = (outs[0].data[k].fract() - 0.5).abs() < 1e-3;
        assert!(
            t == r || (near_half && (t - r).abs() <= 1.0),
            "tif pixel {k}: {t} vs {r}"
        );
    }
    let mean_err = outs[2]
        .data
        .iter()
        .zip(&rounded)
        .map(|(j, r)| (j - r).abs())
        .sum::<f32>()
        / rounded.len() as f32;
    assert!(mean_err < 3.0, "jpeg mean error {mean_err} levels");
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
    // Quiet where no session set XDG_RUNTIME_DIR: nothing on stderr from the drivers.
    let out = Command::new(env!("CARGO_BIN_EXE_gpucv"))
        .arg("info")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "gpucv info is quiet"
    );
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
        "camera_sift.png",
    ] {
        let img = read_image(&dir.join(f)).unwrap();
        assert_eq!(img.size(), (256, 256), "{f}");
    }
    // The panorama of two overlapping crops is the astronaut again, give or take a pixel.
    let (w, h) = read_image(&dir.join("astronaut_panorama.png"))
        .unwrap()
        .size();
    assert!(
        (255..=258).contains(&w) && (255..=258).contains(&h),
        "{w}x{h}"
    );
    assert!(text.contains("SIFT") && text.contains("panorama"), "{text}");
}

#[test]
fn bench_prints_the_roofline_table() {
    let json = tmp("bench.json");
    let out = gpucv(&[
        "bench",
        "--suite",
        "all",
        "--size",
        "64x48",
        "--iters",
        "2",
        "--fft-sizes",
        "64x64,97x50",
        "--stereo",
        "96x64:16:4",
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
    assert!(rows.len() >= 19);
    assert!(
        text.contains("fft_r2c_97x50") && text.contains("rustfft"),
        "{text}"
    );
    assert!(
        text.contains("stereo_96x64_d16_p4") && text.contains("aggregate"),
        "{text}"
    );
    assert!(rows.iter().all(|r| r["gpu_ms"].as_f64().unwrap() > 0.0));
    // Every dispatch of every workload: its kernel, invocations, workgroup and bound bytes.
    assert!(
        text.contains("dispatches:") && text.contains("stereo/census"),
        "{text}"
    );
    let stereo = rows
        .iter()
        .find(|r| r["name"] == "stereo_96x64_d16_p4")
        .unwrap();
    let kernels: Vec<&str> = stereo["dispatches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["kernel"].as_str().unwrap())
        .collect();
    assert!(
        kernels.iter().any(|k| k.starts_with("stereo/census"))
            && kernels.iter().any(|k| k.starts_with("stereo/aggregate")),
        "{kernels:?}"
    );
    for r in rows
        .iter()
        .filter(|r| !r["name"].as_str().unwrap().starts_with(' '))
    {
        for d in r["dispatches"].as_array().unwrap() {
            let wg: u64 = d["workgroup_size"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .product();
            assert!(
                d["fewest_invocations"].as_u64().unwrap() >= wg && wg > 0,
                "{d}"
            );
            assert!(d["bound_written"].as_u64().unwrap() > 0, "{d}");
        }
    }
    // In the CPU shape (lavapipe) the aggregation's one invocation per path line is flagged,
    // and so is the streamed census (one invocation per 4 x 16 pixels); the GPU shapes' census
    // (one invocation per pixel) never is.
    let line_of = |kernel: &str| {
        text.lines()
            .find(|l| l.contains(kernel))
            .unwrap_or_default()
            .to_string()
    };
    if !text.contains("stereo/aggregate_lanes") {
        assert!(line_of("stereo/aggregate ").starts_with("  ! "), "{text}");
    }
    if text.contains("stereo/census_stream") {
        assert!(
            line_of("stereo/census_stream").starts_with("  ! "),
            "{text}"
        );
    } else {
        assert!(line_of("stereo/census ").starts_with("    "), "{text}");
    }
    fails_with(&gpucv(&["bench", "--size", "0x10"]), "no pixels");
}

/// The default bench is the quick suite: one workload per family.
#[test]
fn bench_by_default_runs_one_workload_per_family() {
    let out = gpucv(&[
        "bench",
        "--size",
        "64x48",
        "--iters",
        "1",
        "--stereo",
        "96x64:16:4",
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    for row in [
        "gaussian_5x5_gray",
        "median_5x5_gray",
        "canny_50_150_l2_gray",
        "fft_r2c_1024x1024",
        "stereo_96x64_d16_p4",
        "lk_sparse_2000pts",
        "warp_affine_linear_gray",
    ] {
        assert!(text.contains(row), "{row} missing:\n{text}");
    }
    assert!(
        !text.contains("gaussian_17x17_gray") && !text.contains("fft_r2c_4096x4096"),
        "{text}"
    );
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn gray_of(path: &Path) -> (u32, u32, Vec<f32>) {
    match read_image(path).unwrap() {
        HostImage::Gray {
            width,
            height,
            data,
        } => (width, height, data),
        HostImage::Rgba { .. } => panic!("{} is not grey", path.display()),
    }
}

#[test]
fn fft_commands_write_spectra_and_filtered_images() {
    let cam = data("camera_128x96.png");
    let ast = data("astronaut_128x96.png");
    let (c, a) = (cam.to_str().unwrap(), ast.to_str().unwrap());
    // The spectrum's centre is frequency zero: log(1 + sum of the grey levels).
    let (spec, phase) = (tmp("spectrum.pfm"), tmp("phase.png"));
    ok(&gpucv(&[
        "fft",
        c,
        "-o",
        spec.to_str().unwrap(),
        "--phase",
        phase.to_str().unwrap(),
    ]));
    let (w, h, s) = gray_of(&spec);
    let (_, _, img) = gray_of(&cam);
    assert_eq!((w, h), (128, 96));
    let dc = (1.0 + img.iter().map(|&v| f64::from(v)).sum::<f64>()).ln();
    let centre = f64::from(s[48 * 128 + 64]);
    assert!((centre - dc).abs() <= 1e-5 * dc, "{centre} vs {dc}");
    assert_eq!(read_image(&phase).unwrap().size(), (128, 96));
    let png = tmp("spectrum.png");
    ok(&gpucv(&["fft", c, "-o", png.to_str().unwrap()]));
    let (_, _, p) = gray_of(&png);
    assert_eq!(
        p.iter().copied().fold(0.0, f32::max),
        255.0,
        "PNG is stretched to 0..255"
    );

    // fftconv --sigma equals the spatial Gaussian blur (same kernel, same border).
    let (f, b) = (tmp("fftconv.pfm"), tmp("spatial.pfm"));
    ok(&gpucv(&[
        "fftconv",
        c,
        "--sigma",
        "1.5",
        "-o",
        f.to_str().unwrap(),
    ]));
    ok(&gpucv(&[
        "blur",
        c,
        "--sigma",
        "1.5",
        "-o",
        b.to_str().unwrap(),
    ]));
    let (_, _, fv) = gray_of(&f);
    let (_, _, bv) = gray_of(&b);
    let err = fv
        .iter()
        .zip(&bv)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    assert!(err <= 1e-3, "fftconv vs blur: {err}");

    // conv with a kernel wider than 31 taps runs through the FFT.
    let kfile = tmp("wide.txt");
    let row = vec!["1"; 35].join(" ");
    std::fs::write(&kfile, vec![row; 3].join("\n")).unwrap();
    let wide = tmp("wide.pfm");
    ok(&gpucv(&[
        "conv",
        c,
        "--kernel",
        kfile.to_str().unwrap(),
        "-o",
        wide.to_str().unwrap(),
        "--border",
        "replicate",
    ]));
    let k = gpucv::Kernel2d::new(35, 3, vec![1.0; 105]).unwrap();
    let (_, _, wv) = gray_of(&wide);
    let expected = gpucv::cpu::filter2d(&load("camera_128x96.png"), &k, gpucv::Border::Replicate);
    let err = wv
        .iter()
        .zip(&expected.data)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f32::max);
    assert!(err <= 1e-5, "35x3 conv vs CPU: relative {err}");

    // hybrid and swap-phase forward to the library's hybrid_image and swap_phase (tested
    // against rustfft in tests/suite/frequency.rs): a grey A with a colour B gives each of B's
    // channels with A, and the command's PFM equals the library's result on the same planes,
    // bit for bit, with the sigmas given.
    let gpu = crate::common::gpu();
    let grey = upload_gray(&load("camera_128x96.png"));
    let colour = load("astronaut_128x96.png");
    for (cmd, extra) in [
        ("hybrid", vec!["--low-sigma", "5", "--high-sigma", "2.5"]),
        ("swap-phase", vec![]),
    ] {
        let out = tmp(&format!("{cmd}.pfm"));
        let mut args = vec![cmd, c, a, "-o", out.to_str().unwrap()];
        args.extend(extra);
        ok(&gpucv(&args));
        let got = load_path(&out);
        assert_eq!(got.channels, 4, "{cmd}: a colour result");
        for ch in 0..3 {
            let plane: Vec<f32> = colour.data.iter().skip(ch).step_by(4).copied().collect();
            let b = GpuImage::<Gray>::from_slice(gpu, 128, 96, &plane).unwrap();
            let mut rec = gpu.recorder();
            let lib = match cmd {
                "hybrid" => rec.hybrid_image(&grey, &b, 5.0, 2.5).unwrap(),
                _ => rec.swap_phase(&grey, &b).unwrap(),
            };
            rec.submit().unwrap();
            let want = lib.download(gpu).unwrap();
            let have: Vec<f32> = got.data.iter().skip(ch).step_by(4).copied().collect();
            assert!(
                have.iter()
                    .zip(&want)
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
                "{cmd} channel {ch}: the command differs from the library"
            );
        }
    }
}

#[test]
fn fft_commands_refuse_bad_input() {
    let cam = data("camera_128x96.png");
    let big = data("camera_256.png");
    let (c, b) = (cam.to_str().unwrap(), big.to_str().unwrap());
    let out = tmp("never.png");
    let o = out.to_str().unwrap();
    let _ = std::fs::remove_file(&out);
    fails_with(&gpucv(&["hybrid", c, b, "-o", o]), "same size");
    fails_with(&gpucv(&["swap-phase", c, b, "-o", o]), "same size");
    fails_with(
        &gpucv(&["hybrid", c, c, "-o", o, "--low-sigma", "0"]),
        "--low-sigma",
    );
    fails_with(
        &gpucv(&["hybrid", c, c, "-o", o, "--high-sigma", "-1"]),
        "--high-sigma",
    );
    fails_with(&gpucv(&["fftconv", c, "--sigma", "0", "-o", o]), "--sigma");
    fails_with(&gpucv(&["fftconv", c, "--sigma", "500", "-o", o]), "1025");
    fails_with(&gpucv(&["fftconv", c, "-o", o]), "--kernel FILE or --sigma");
    fails_with(&gpucv(&["fft", c, "-o", c]), "overwrite the input");
    assert!(!out.exists(), "nothing written on failure");
}

#[test]
fn sobel_command_matches_opencv() {
    let cam = data("camera_128x96.png");
    let c = cam.to_str().unwrap();
    let out = tmp("sobel_21_k5.pfm");
    ok(&gpucv(&[
        "sobel",
        c,
        "--dx",
        "2",
        "--dy",
        "1",
        "--ksize",
        "5",
        "-o",
        out.to_str().unwrap(),
    ]));
    let (_, _, v) = gray_of(&out);
    let want = opencv("camera_sobel_21_k5");
    let err = v
        .iter()
        .zip(&want.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(
        err <= 1e-5,
        "sobel --dx 2 --dy 1 --ksize 5 vs cv2.Sobel: {err}"
    );
    let mag = tmp("sobel_mag.pfm");
    ok(&gpucv(&[
        "sobel",
        c,
        "--magnitude",
        "-o",
        mag.to_str().unwrap(),
    ]));
    let (_, _, m) = gray_of(&mag);
    let (gx, gy) = (opencv("camera_sobel_10_k3"), opencv("camera_sobel_01_k3"));
    for (i, v) in m.iter().enumerate() {
        let want = gx.data[i].hypot(gy.data[i]);
        assert!((v - want).abs() <= 1e-4 * want.max(1.0), "magnitude at {i}");
    }
    fails_with(
        &gpucv(&[
            "sobel",
            c,
            "--dx",
            "0",
            "--dy",
            "0",
            "-o",
            out.to_str().unwrap(),
        ]),
        "dx and dy",
    );
    fails_with(
        &gpucv(&["sobel", c, "--ksize", "4", "-o", out.to_str().unwrap()]),
        "1, 3, 5 or 7",
    );
}

#[test]
fn pyramid_and_blend_commands() {
    let cam = data("camera_128x96.png");
    let c = cam.to_str().unwrap();
    let dir = tmp("pyr_lap");
    let _ = std::fs::remove_dir_all(&dir);
    ok(&gpucv(&[
        "pyramid",
        c,
        "--levels",
        "3",
        "--laplacian",
        "--format",
        "pfm",
        "-o",
        dir.to_str().unwrap(),
    ]));
    let (w, h, l0) = gray_of(&dir.join("level0.pfm"));
    assert_eq!((w, h), (128, 96));
    let want = opencv("camera_laplevel0");
    let err = l0
        .iter()
        .zip(&want.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(err <= 1e-4, "pyramid --laplacian level 0 vs OpenCV: {err}");
    assert_eq!(gray_of(&dir.join("level2.pfm")).0, 32);
    let png = tmp("pyr_png");
    ok(&gpucv(&[
        "pyramid",
        c,
        "--levels",
        "2",
        "-o",
        png.to_str().unwrap(),
    ]));
    assert_eq!(gray_of(&png.join("level1.png")).0, 64);
    fails_with(
        &gpucv(&["pyramid", c, "--levels", "9", "-o", png.to_str().unwrap()]),
        "1 to 8",
    );
    // Blend: camera on the left, coins on the right of a hard mask.
    let mask = tmp("half_mask.png");
    let m: Vec<f32> = (0..128 * 96)
        .map(|i| if i % 128 < 64 { 255.0 } else { 0.0 })
        .collect();
    gpucv::io::write_image(
        &mask,
        &HostImage::Gray {
            width: 128,
            height: 96,
            data: m,
        },
    )
    .unwrap();
    let coins = data("coins_128x96.png");
    let out = tmp("blend.pfm");
    ok(&gpucv(&[
        "blend",
        c,
        coins.to_str().unwrap(),
        mask.to_str().unwrap(),
        "--levels",
        "4",
        "-o",
        out.to_str().unwrap(),
    ]));
    let (_, _, b) = gray_of(&out);
    let want = opencv("camera_coins_blend4");
    let err = b
        .iter()
        .zip(&want.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(err <= 1e-3, "blend vs the OpenCV construction: {err}");
    let ast = data("astronaut_256.png");
    fails_with(
        &gpucv(&[
            "blend",
            c,
            ast.to_str().unwrap(),
            mask.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]),
        "same size",
    );
}

#[test]
fn canny_command_equals_opencv_and_refuses_bad_thresholds() {
    let cam = data("camera_256.png");
    let c = cam.to_str().unwrap();
    let out = tmp("canny.png");
    ok(&gpucv(&[
        "canny",
        c,
        "--low",
        "50",
        "--high",
        "150",
        "--l2",
        "-o",
        out.to_str().unwrap(),
    ]));
    let (_, _, e) = gray_of(&out);
    let want = load("opencv/canny_camera256_50_150_k3_l2.png");
    let wrong = e.iter().zip(&want.data).filter(|(a, b)| a != b).count();
    assert_eq!(wrong, 0, "gpucv canny vs cv2.Canny: {wrong} pixels differ");
    ok(&gpucv(&[
        "canny",
        c,
        "--low",
        "20",
        "--high",
        "60",
        "--blur",
        "1.4",
        "-o",
        out.to_str().unwrap(),
    ]));
    fails_with(
        &gpucv(&[
            "canny",
            c,
            "--low",
            "150",
            "--high",
            "50",
            "-o",
            out.to_str().unwrap(),
        ]),
        "low threshold",
    );
    fails_with(
        &gpucv(&[
            "canny",
            c,
            "--low",
            "1",
            "--high",
            "5",
            "--ksize",
            "9",
            "-o",
            out.to_str().unwrap(),
        ]),
        "3, 5 or 7",
    );
}

#[test]
fn match_command_prints_the_best_positions() {
    let cam = data("camera_128x96.png");
    let c = cam.to_str().unwrap();
    let (w, _, px) = gray_of(&cam);
    let t: Vec<f32> = (0..16)
        .flat_map(|j| px[(30 + j) * w as usize + 40..(30 + j) * w as usize + 56].to_vec())
        .collect();
    let templ = tmp("templ16.png");
    gpucv::io::write_image(
        &templ,
        &HostImage::Gray {
            width: 16,
            height: 16,
            data: t,
        },
    )
    .unwrap();
    let heat = tmp("heat.pfm");
    let out = gpucv(&[
        "match",
        c,
        templ.to_str().unwrap(),
        "--top",
        "3",
        "-o",
        heat.to_str().unwrap(),
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<Vec<f32>> = text
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert_eq!((lines[0][0], lines[0][1]), (40.0, 30.0));
    assert!(lines[0][2] > 0.9999 && lines[1][2] < lines[0][2]);
    let (hw, hh, scores) = gray_of(&heat);
    assert_eq!((hw, hh), (113, 81));
    let want = opencv("camera_match_16x16_ccoeff_normed");
    let err = scores
        .iter()
        .zip(&want.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(err <= 1e-4, "match heat map vs cv2.matchTemplate: {err}");
    fails_with(
        &gpucv(&[
            "match",
            templ.to_str().unwrap(),
            c,
            "-o",
            heat.to_str().unwrap(),
        ]),
        "larger than",
    );
    fails_with(
        &gpucv(&[
            "match",
            c,
            templ.to_str().unwrap(),
            "--method",
            "sad",
            "-o",
            heat.to_str().unwrap(),
        ]),
        "unknown method",
    );
}

#[test]
fn stereo_command_writes_disparity_colour_and_depth() {
    let (l, r) = (
        data("motorcycle_left_370.png"),
        data("motorcycle_right_370.png"),
    );
    let (l, r) = (l.to_str().unwrap(), r.to_str().unwrap());
    let (out, colour, depth, calib) = (
        tmp("moto_disp.pfm"),
        tmp("moto_disp.png"),
        tmp("moto_depth.pfm"),
        tmp("calib.txt"),
    );
    // Middlebury's calib.txt of the pair at this size (half of the skimage copy's numbers).
    std::fs::write(
        &calib,
        "cam0=[497.489 0 155.597; 0 497.489 127.439; 0 0 1]\ndoffs=15.543\nbaseline=193.001\n",
    )
    .unwrap();
    ok(&gpucv(&[
        "stereo",
        l,
        r,
        "-o",
        out.to_str().unwrap(),
        "--max-disp",
        "48",
        "--paths",
        "4",
        "--color",
        colour.to_str().unwrap(),
        "--calib",
        calib.to_str().unwrap(),
        "--depth",
        depth.to_str().unwrap(),
    ]));
    let (w, h, d) = gray_of(&out);
    assert_eq!((w, h), (370, 250));
    // The default is the dense map: every row has valid pixels, so every hole is filled.
    assert!(d.iter().all(|&v| (0.0..48.0).contains(&v)), "a dense map");
    // --sparse leaves the holes +inf; most of the image stays valid.
    let sparse = tmp("moto_sparse.pfm");
    ok(&gpucv(&[
        "stereo",
        l,
        r,
        "-o",
        sparse.to_str().unwrap(),
        "--max-disp",
        "48",
        "--paths",
        "4",
        "--sparse",
    ]));
    let (_, _, s) = gray_of(&sparse);
    let valid: Vec<f32> = s.iter().copied().filter(|v| v.is_finite()).collect();
    assert!(
        valid.len() * 10 > s.len() * 7,
        "{} of {} valid",
        valid.len(),
        s.len()
    );
    assert!(valid.iter().all(|&v| (0.0..48.0).contains(&v)));
    assert!(s.contains(&f32::INFINITY), "invalid pixels are +inf");
    let (_, _, z) = gray_of(&depth);
    for (dv, zv) in d.iter().zip(&z) {
        if dv.is_finite() {
            let want = 497.489 * 193.001 / (f64::from(*dv) + 15.543);
            assert!((f64::from(*zv) - want).abs() <= 1e-4 * want);
        } else {
            assert_eq!(*zv, f32::INFINITY);
        }
    }
    assert!(colour.exists());
    let small = data("camera_128x96.png");
    fails_with(
        &gpucv(&[
            "stereo",
            l,
            small.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]),
        "same size",
    );
    fails_with(
        &gpucv(&[
            "stereo",
            l,
            r,
            "--max-disp",
            "400",
            "-o",
            out.to_str().unwrap(),
        ]),
        "wider than",
    );
    fails_with(
        &gpucv(&[
            "stereo",
            l,
            r,
            "--census-threshold",
            "300",
            "-o",
            out.to_str().unwrap(),
        ]),
        "0 to 255",
    );
    fails_with(
        &gpucv(&[
            "stereo",
            l,
            r,
            "--census",
            "11x11",
            "-o",
            out.to_str().unwrap(),
        ]),
        "more than 64",
    );
    fails_with(
        &gpucv(&[
            "stereo",
            l,
            r,
            "--depth",
            depth.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]),
        "--calib",
    );
}

#[test]
fn corners_command_writes_opencvs_corners() {
    let cam = data("camera_256.png");
    let c = cam.to_str().unwrap();
    let csv = tmp("corners.csv");
    ok(&gpucv(&[
        "corners",
        c,
        "--max",
        "200",
        "--quality",
        "0.01",
        "--min-dist",
        "10",
        "-o",
        csv.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let pts: Vec<(f32, f32)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f32> = l.split(',').map(|t| t.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let cv = manifest["good_features_camera256"]["corners"]["shi_tomasi"]
        .as_array()
        .unwrap();
    let same = cv
        .iter()
        .filter(|p| {
            let (x, y) = (p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32);
            pts.contains(&(x, y))
        })
        .count();
    assert!(
        same * 100 >= cv.len() * 97,
        "{same} of {} corners",
        cv.len()
    );
    let out = gpucv(&["corners", c, "--max", "3"]);
    ok(&out);
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 4);
    fails_with(&gpucv(&["corners", c, "--block", "4"]), "odd, 3 to 7");
    fails_with(&gpucv(&["corners", c, "--quality", "0"]), "quality level");
}

#[test]
fn flow_command_writes_a_flo_file_and_its_colours() {
    // B is A moved by (2, 1): A(x, y) = camera(x + 2, y + 1), B = camera.
    let (w, h, cam) = gray_of(&data("camera_256.png"));
    let (cw, ch) = (160usize, 120usize);
    let crop = |ox: usize, oy: usize| -> Vec<f32> {
        (0..ch)
            .flat_map(|y| {
                let row = (y + oy + 60) * w as usize + ox + 40;
                cam[row..row + cw].to_vec()
            })
            .collect()
    };
    assert!(h >= 200);
    let (a, b) = (tmp("flow_a.png"), tmp("flow_b.png"));
    for (path, data) in [(&a, crop(2, 1)), (&b, crop(0, 0))] {
        gpucv::io::write_image(
            path,
            &HostImage::Gray {
                width: cw as u32,
                height: ch as u32,
                data,
            },
        )
        .unwrap();
    }
    let (flo, colour) = (tmp("flow.flo"), tmp("flow.png"));
    // DIS (the default, medium), DIS fast and LK, with the share of pixels within 0.25 px
    // each must reach (measured: 0.99, 0.76 and 1.0; fast was 0.78 before gpucv's damping).
    for (method, share) in [
        (&[][..], 0.8),
        (&["--method", "dis", "--preset", "fast"], 0.72),
        (&["--method", "lk"], 0.9),
    ] {
        let mut args = vec![
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            flo.to_str().unwrap(),
            "--color",
            colour.to_str().unwrap(),
        ];
        args.extend_from_slice(method);
        ok(&gpucv(&args));
        let (fw, fh, field) = gpucv::flow::read_flo(&flo).unwrap();
        assert_eq!((fw, fh), (cw as u32, ch as u32));
        let mut near = 0;
        let mut n = 0;
        for y in 16..ch - 16 {
            for x in 16..cw - 16 {
                let f = field[y * cw + x];
                n += 1;
                if (f[0] - 2.0).hypot(f[1] - 1.0) <= 0.25 {
                    near += 1;
                }
            }
        }
        println!("{method:?}: {near} of {n} within 0.25 px");
        assert!(
            near as f64 >= share * n as f64,
            "{method:?}: {near} of {n} within 0.25 px of (2, 1)"
        );
        assert!(colour.exists());
    }
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--preset",
            "slow",
            "-o",
            flo.to_str().unwrap(),
        ]),
        "unknown preset",
    );
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--method",
            "farneback",
            "-o",
            flo.to_str().unwrap(),
        ]),
        "unknown method",
    );
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--damping=-1",
            "-o",
            flo.to_str().unwrap(),
        ]),
        "damping",
    );
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--win",
            "21",
            "-o",
            flo.to_str().unwrap(),
        ]),
        "for --method lk",
    );
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--method",
            "lk",
            "--win",
            "4",
            "-o",
            flo.to_str().unwrap(),
        ]),
        "odd",
    );
    let big = data("camera_256.png");
    fails_with(
        &gpucv(&[
            "flow",
            a.to_str().unwrap(),
            big.to_str().unwrap(),
            "-o",
            flo.to_str().unwrap(),
        ]),
        "same size",
    );
}

#[test]
fn track_command_writes_tracks_and_overlays() {
    // Three crops of camera moving by (-2, -1) pixels a frame: the content moves by (2, 1).
    let (w, _, cam) = gray_of(&data("camera_256.png"));
    let (cw, ch) = (160usize, 120usize);
    let mut paths = Vec::new();
    for k in 0..3usize {
        let (ox, oy) = (44 - 2 * k, 62 - k);
        let px: Vec<f32> = (0..ch)
            .flat_map(|y| {
                let row = (y + oy) * w as usize + ox;
                cam[row..row + cw].to_vec()
            })
            .collect();
        let p = tmp(&format!("track_{k}.png"));
        gpucv::io::write_image(
            &p,
            &HostImage::Gray {
                width: cw as u32,
                height: ch as u32,
                data: px,
            },
        )
        .unwrap();
        paths.push(p);
    }
    let (csv, dir) = (tmp("tracks.csv"), tmp("track_overlay"));
    let mut args = vec!["track"];
    args.extend(paths.iter().map(|p| p.to_str().unwrap()));
    args.extend([
        "--max",
        "50",
        "-o",
        csv.to_str().unwrap(),
        "--overlay",
        dir.to_str().unwrap(),
    ]);
    ok(&gpucv(&args));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f32>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let mut by_track: std::collections::BTreeMap<u32, Vec<(f32, f32, f32)>> = Default::default();
    for r in &rows {
        by_track
            .entry(r[0] as u32)
            .or_default()
            .push((r[1], r[2], r[3]));
    }
    // Tracks over all 3 frames that start 16 px or more inside (at the edges content enters
    // and leaves the crop).
    let full: Vec<&Vec<(f32, f32, f32)>> = by_track
        .values()
        .filter(|t| t.len() == 3)
        .filter(|t| (16.0..144.0).contains(&t[0].1) && (16.0..104.0).contains(&t[0].2))
        .collect();
    assert!(full.len() >= 10, "{} tracks over 3 frames", full.len());
    let good = full
        .iter()
        .filter(|t| (t[2].1 - t[0].1 - 4.0).hypot(t[2].2 - t[0].2 - 2.0) <= 0.2)
        .count();
    assert!(
        good * 10 >= full.len() * 9,
        "{good} of {} moved by (4, 2)",
        full.len()
    );
    assert!(dir.join("frame0002.png").exists());
    fails_with(
        &gpucv(&[
            "track",
            paths[0].to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
        ]),
        "2 values required",
    );
}

#[test]
fn track_follows_given_points_as_opencv() {
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let r = &manifest["lk_basketball"];
    let list = |v: &serde_json::Value| -> Vec<(f32, f32)> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32))
            .collect()
    };
    let (pts, cv) = (list(&r["points"]), list(&r["tracked"]));
    let points = tmp("track_points.csv");
    let mut text = String::from("x,y\n");
    for (x, y) in &pts {
        text.push_str(&format!("{x},{y}\n"));
    }
    std::fs::write(&points, text).unwrap();
    let csv = tmp("track_given.csv");
    let (a, b) = (data("basketball1.png"), data("basketball2.png"));
    ok(&gpucv(&[
        "track",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--points",
        points.to_str().unwrap(),
        "--fb",
        "0",
        "-o",
        csv.to_str().unwrap(),
    ]));
    let rows: Vec<Vec<f32>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // Track k starts at given point k; no corners are added.
    assert!(rows.iter().all(|r| (r[0] as usize) < pts.len()));
    let moved: Vec<&Vec<f32>> = rows.iter().filter(|r| r[1] == 1.0).collect();
    assert!(
        moved.len() * 100 >= pts.len() * 95,
        "{} tracked",
        moved.len()
    );
    let close = moved
        .iter()
        .filter(|r| {
            let (x, y) = cv[r[0] as usize];
            (r[2] - x).hypot(r[3] - y) <= 0.1
        })
        .count();
    assert!(close * 100 >= moved.len() * 95, "{close} within 0.1 px");
    // A points file with a bad line, and a limit that is not a positive number, are refused.
    std::fs::write(&points, "x,y\n1,2\nthree,4\n").unwrap();
    let args = [
        "track",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--points",
        points.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ];
    fails_with(&gpucv(&args), "line 3");
    let mut nan = args.to_vec();
    nan.extend(["--fb", "NaN"]);
    fails_with(&gpucv(&nan), "forward-backward");
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn resize_warp_and_undistort_commands_match_opencv() {
    let cam = data("camera_128x96.png");
    let cam = cam.to_str().unwrap();
    let out = tmp("resized.pfm");
    ok(&gpucv(&[
        "resize",
        cam,
        "-o",
        out.to_str().unwrap(),
        "--size",
        "200x150",
        "--interp",
        "area",
    ]));
    let (w, h, got) = gray_of(&out);
    assert_eq!((w, h), (200, 150));
    assert!(max_diff(&got, &opencv("camera_resize_200x150_area").data) <= 1e-4);
    ok(&gpucv(&[
        "resize",
        cam,
        "-o",
        out.to_str().unwrap(),
        "--scale",
        "0.5",
    ]));
    assert_eq!(gray_of(&out).0, 64);
    let warped = tmp("warped.pfm");
    ok(&gpucv(&[
        "warp",
        cam,
        "-o",
        warped.to_str().unwrap(),
        "--affine",
        "0.9,-0.2,12.5,0.15,1.05,-6.25",
        "--size",
        "140x100",
    ]));
    let (_, _, got) = gray_of(&warped);
    assert!(max_diff(&got, &opencv("camera_warp_affine_linear_reflect101").data) <= 0.01);
    // The camera file, JSON with nested rows.
    let camera = tmp("camera.json");
    std::fs::write(
        &camera,
        r#"{"K": [[110, 0, 63], [0, 105, 49.5], [0, 0, 1]], "dist": [-0.28, 0.09, 0.001, -0.002, -0.01]}"#,
    )
    .unwrap();
    let und = tmp("undistorted.pfm");
    ok(&gpucv(&[
        "undistort",
        cam,
        "-o",
        und.to_str().unwrap(),
        "--camera",
        camera.to_str().unwrap(),
    ]));
    let (_, _, got) = gray_of(&und);
    let want = opencv("camera_undistort").data;
    let mean = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .sum::<f32>()
        / got.len() as f32;
    // OpenCV's fixed-point maps round positions to 1/32 px (tests/suite/geometry.rs bounds it).
    assert!(mean <= 0.25 && max_diff(&got, &want) <= 8.0, "mean {mean}");
    // Bad input: a singular matrix, a camera file without K, a negative scale.
    fails_with(
        &gpucv(&[
            "warp",
            cam,
            "-o",
            warped.to_str().unwrap(),
            "--affine",
            "1,2,0,2,4,0",
        ]),
        "singular",
    );
    std::fs::write(&camera, r#"{"dist": [0, 0, 0, 0]}"#).unwrap();
    fails_with(
        &gpucv(&[
            "undistort",
            cam,
            "-o",
            und.to_str().unwrap(),
            "--camera",
            camera.to_str().unwrap(),
        ]),
        "camera matrix",
    );
    fails_with(
        &gpucv(&["resize", cam, "-o", out.to_str().unwrap(), "--scale", "-2"]),
        "scale",
    );
}

#[test]
fn rectify_command_reads_opencv_yaml() {
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let rig = &manifest["geometry"]["rigs"][1];
    let mat = |name: &str| -> String {
        let v: Vec<String> = rig[name]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| match r.as_array() {
                Some(row) => row
                    .iter()
                    .map(|x| format!("{:e}", x.as_f64().unwrap()))
                    .collect::<Vec<_>>(),
                None => vec![format!("{:e}", r.as_f64().unwrap())],
            })
            .collect();
        let (rows, cols) = match v.len() {
            9 => (3, 3),
            n => (1, n),
        };
        format!("{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {} ]\n", v.join(", "))
    };
    // OpenCV FileStorage YAML, as cv2.FileStorage writes it (data wrapped over lines).
    let mut yaml = String::from("%YAML:1.0\n---\nimage_width: 128\nimage_height: 96\n");
    for (file_name, key) in [
        ("M1", "K1"),
        ("D1", "D1"),
        ("M2", "K2"),
        ("D2", "D2"),
        ("R", "R"),
        ("T", "T"),
    ] {
        yaml.push_str(
            &mat(key)
                .replacen(key, file_name, 1)
                .replace(", ", ",\n       "),
        );
    }
    let calib = tmp("stereo.yml");
    std::fs::write(&calib, yaml).unwrap();
    let dir = tmp("rectified");
    let cam = data("camera_128x96.png");
    let cam = cam.to_str().unwrap();
    ok(&gpucv(&[
        "rectify",
        cam,
        cam,
        "--calib",
        calib.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
        "--format",
        "pfm",
    ]));
    let (_, _, left) = gray_of(&dir.join("left.pfm"));
    assert!(max_diff(&left, &opencv("camera_rectified_left").data) <= 0.05);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rectification.json")).unwrap())
            .unwrap();
    for i in 0..3 {
        for j in 0..4 {
            let (a, b) = (
                json["P2"][i][j].as_f64().unwrap(),
                rig["P2"][i][j].as_f64().unwrap(),
            );
            assert!((a - b).abs() < 1e-3, "P2[{i}][{j}] {a} vs {b}");
        }
    }
    // The wrong size for the calibration is refused.
    let big = data("camera_256.png");
    fails_with(
        &gpucv(&[
            "rectify",
            big.to_str().unwrap(),
            big.to_str().unwrap(),
            "--calib",
            calib.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
        ]),
        "calibration is for 128x96",
    );
}

#[test]
fn stereo_rectifies_first_with_a_calibration() {
    // An ideal rig (no distortion, no rotation, fx = fy): rectification is the identity, so the
    // disparity equals the one of the plain command.
    let (l, r) = (
        data("motorcycle_left_370.png"),
        data("motorcycle_right_370.png"),
    );
    let calib = tmp("ideal_rig.json");
    std::fs::write(
        &calib,
        r#"{"left": {"K": [300, 0, 184, 0, 300, 124.5, 0, 0, 1]}, "right": {"K": [300, 0, 184, 0, 300, 124.5, 0, 0, 1]},
            "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "T": [-1, 0, 0]}"#,
    )
    .unwrap();
    let (plain, rect) = (tmp("disp_plain.pfm"), tmp("disp_rect.pfm"));
    let args = |o: &Path| {
        vec![
            l.to_str().unwrap().to_string(),
            r.to_str().unwrap().to_string(),
            "-o".into(),
            o.to_str().unwrap().to_string(),
            "--max-disp".into(),
            "64".into(),
        ]
    };
    let run = |mut a: Vec<String>, extra: &[&str]| {
        a.insert(0, "stereo".into());
        a.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        gpucv(&refs)
    };
    ok(&run(args(&plain), &[]));
    ok(&run(args(&rect), &["--rectify", calib.to_str().unwrap()]));
    let (_, _, a) = gray_of(&plain);
    let (_, _, b) = gray_of(&rect);
    // The rectified views equal the inputs up to f32 rounding of the positions, which can flip
    // the census comparisons of equal 8-bit neighbours: compare the disparities within 1 px.
    let both: Vec<(f32, f32)> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
        .collect();
    let close = both.iter().filter(|(x, y)| (x - y).abs() <= 1.0).count();
    println!("{} valid in both, {close} within 1 px", both.len());
    assert!(
        both.len() * 10 >= a.len() * 8 && close * 100 >= both.len() * 97,
        "{close} of {} within 1 px",
        both.len()
    );
}

/// `GPUCV_SHAPE` forces the kernel shape, and `gpucv info` says which runs; a bad value is one
/// line and a failure.
#[test]
fn the_kernel_shape_follows_gpucv_shape() {
    let with_shape = |shape: &str| {
        Command::new(env!("CARGO_BIN_EXE_gpucv"))
            .arg("info")
            .env("GPUCV_SHAPE", shape)
            .output()
            .unwrap()
    };
    let out = with_shape("workgroup");
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("kernel shape: workgroup"), "{text}");
    assert!(text.contains("mesa:") || !text.contains("Mesa"), "{text}");
    fails_with(&with_shape("bogus"), "GPUCV_SHAPE");
}

#[test]
fn features_command_writes_cv2s_sift_keypoints_and_descriptors() {
    let cam = data("camera_256.png");
    let (csv, desc) = (tmp("sift.csv"), tmp("sift_desc.csv"));
    ok(&gpucv(&[
        "features",
        cam.to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
        "--descriptors",
        desc.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,size,angle,response,octave"));
    let ours: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|t| t.parse().unwrap()).collect())
        .collect();
    // cv2's keypoints (tests/data/sift), at the same places in the same order.
    let cv = std::fs::read_to_string(data("sift/camera_256.csv")).unwrap();
    let cv: Vec<Vec<f64>> = cv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|t| t.parse().unwrap()).collect())
        .collect();
    assert_eq!(ours.len(), cv.len());
    let same = ours
        .iter()
        .zip(&cv)
        .filter(|(a, b)| (a[0] - b[0]).abs() < 0.01 && (a[1] - b[1]).abs() < 0.01)
        .count();
    assert!(same * 100 >= cv.len() * 99, "{same} of {}", cv.len());
    let rows: Vec<usize> = std::fs::read_to_string(&desc)
        .unwrap()
        .lines()
        .map(|l| l.split(',').count())
        .collect();
    assert_eq!(rows.len(), ours.len());
    assert!(rows.iter().all(|&n| n == 128));
    // --keypoints describes given keypoints (cv2.SIFT.compute): this run's own keypoints get
    // back their descriptors (within 2 a value, as against cv2's), written in their order.
    let (csv2, desc2) = (tmp("sift_given.csv"), tmp("sift_given_desc.csv"));
    ok(&gpucv(&[
        "features",
        cam.to_str().unwrap(),
        "--keypoints",
        csv.to_str().unwrap(),
        "-o",
        csv2.to_str().unwrap(),
        "--descriptors",
        desc2.to_str().unwrap(),
    ]));
    assert_eq!(std::fs::read_to_string(&csv2).unwrap(), text);
    let values = |p: &std::path::Path| -> Vec<f64> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .flat_map(|l| {
                l.split(',')
                    .map(|t| t.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (d1, d2) = (values(&desc), values(&desc2));
    assert_eq!(d1.len(), d2.len());
    let worst = d1
        .iter()
        .zip(&d2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 2.0, "a described value differs by {worst}");
    let broken = tmp("sift_broken.csv");
    std::fs::write(
        &broken,
        "x,y,size,angle,response,octave\n1,2,3,4,5,0\n1,2,three,4,5,0\n",
    )
    .unwrap();
    fails_with(
        &gpucv(&[
            "features",
            cam.to_str().unwrap(),
            "--keypoints",
            broken.to_str().unwrap(),
        ]),
        "line 3",
    );
    fails_with(
        &gpucv(&[
            "features",
            cam.to_str().unwrap(),
            "--keypoints",
            csv.to_str().unwrap(),
            "-o",
            csv.to_str().unwrap(),
        ]),
        "overwrite",
    );
    // Bad input: one line, and an existing output left alone.
    let before = std::fs::read(&csv).unwrap();
    fails_with(
        &gpucv(&["features", "no/such.png", "-o", csv.to_str().unwrap()]),
        "no/such.png",
    );
    fails_with(
        &gpucv(&["features", cam.to_str().unwrap(), "--layers", "9"]),
        "layers",
    );
    assert_eq!(std::fs::read(&csv).unwrap(), before);
}

#[test]
fn fundamental_command_finds_a_rectified_pairs_rows() {
    let (a, b) = (
        data("motorcycle_left_370.png"),
        data("motorcycle_right_370.png"),
    );
    let json = tmp("fundamental.json");
    let out = gpucv(&[
        "fundamental",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--threshold",
        "1",
        "-o",
        json.to_str().unwrap(),
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    let f: Vec<[f64; 3]> = lines[..3]
        .iter()
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let f = [f[0], f[1], f[2]];
    // A rectified pair: the line of the centre (185, 125) is its own row.
    let line = gpucv::geometry::correspond_epilines(&[[185.0, 125.0]], 1, &f).unwrap()[0];
    let y = -(line[0] * 150.0 + line[2]) / line[1];
    assert!(
        (y - 125.0).abs() < 1.0,
        "the centre's line meets x = 150 at y = {y}"
    );
    let inliers: usize = lines[3].strip_prefix("inliers ").unwrap().parse().unwrap();
    assert!(inliers >= 100, "{inliers} inliers");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(written["inliers"].as_u64(), Some(inliers as u64));
    for (r, row) in f.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let w = written["F"][r][c].as_f64().unwrap();
            assert!((w - v).abs() <= 1e-12 * v.abs().max(1.0), "{w} against {v}");
        }
    }
    // A view and noise: one line, exit 1, the JSON from before left alone.
    let before = std::fs::read(&json).unwrap();
    let noise = tmp("fundamental_noise.png");
    gpucv::io::write_image(
        &noise,
        &HostImage::Gray {
            width: 128,
            height: 128,
            data: random(128, 128, 1, 4)
                .data
                .iter()
                .map(|v| v.round())
                .collect(),
        },
    )
    .unwrap();
    let out = gpucv(&[
        "fundamental",
        a.to_str().unwrap(),
        noise.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    fails_with(&out, "overlap");
    assert_eq!(std::fs::read(&json).unwrap(), before);
}

#[test]
fn homography_command_relates_two_views() {
    let img = load("astronaut_256_gray.png");
    let (truth, warped) = crate::sift::warped_view(&img);
    let b = tmp("astronaut_warped.png");
    gpucv::io::write_image(
        &b,
        &HostImage::Gray {
            width: 256,
            height: 256,
            data: warped,
        },
    )
    .unwrap();
    let a = data("astronaut_256_gray.png");
    let json = tmp("homography.json");
    let out = gpucv(&[
        "homography",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    let h: Vec<[f64; 3]> = lines[..3]
        .iter()
        .map(|l| {
            let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let h = [h[0], h[1], h[2]];
    let err = crate::sift::corner_error(&h, &truth, 256.0, 256.0);
    assert!(err < 0.5, "corner error {err}");
    let inliers: usize = lines[3].strip_prefix("inliers ").unwrap().parse().unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(written["inliers"].as_u64(), Some(inliers as u64));
    assert!(written["matches"].as_u64().unwrap() >= inliers as u64);
    // The same matrix (serde_json's parser may land one ulp away).
    for (r, row) in h.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let w = written["H"][r][c].as_f64().unwrap();
            assert!((w - v).abs() <= 1e-12 * v.abs().max(1.0), "{w} against {v}");
        }
    }
    // LO-RANSAC and MAGSAC++: as near the truth; the two do not go together.
    for flag in ["--lo", "--magsac"] {
        let out = gpucv(&["homography", a.to_str().unwrap(), b.to_str().unwrap(), flag]);
        ok(&out);
        let text = String::from_utf8_lossy(&out.stdout);
        let rows: Vec<[f64; 3]> = text
            .lines()
            .take(3)
            .map(|l| {
                let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        let err = crate::sift::corner_error(&[rows[0], rows[1], rows[2]], &truth, 256.0, 256.0);
        assert!(err < 0.5, "{flag}: corner error {err}");
    }
    let both = [a.to_str().unwrap(), b.to_str().unwrap(), "--lo", "--magsac"];
    let out = gpucv(&[&["homography"][..], &both[..]].concat());
    assert_eq!(out.status.code(), Some(2), "--lo with --magsac");
    // Views that share nothing: one line, exit 1.
    let noise = tmp("noise.png");
    gpucv::io::write_image(
        &noise,
        &HostImage::Gray {
            width: 128,
            height: 128,
            data: random(128, 128, 1, 3)
                .data
                .iter()
                .map(|v| v.round())
                .collect(),
        },
    )
    .unwrap();
    let out = gpucv(&["homography", a.to_str().unwrap(), noise.to_str().unwrap()]);
    fails_with(&out, "overlap");
    assert_eq!(out.status.code(), Some(1));
}

/// Eight views all the way round (tests/suite/stitch.rs's `full_turn`): `gpucv stitch
/// --warp cylinder` says it made a full turn, and the panorama is one turn wide (2 pi times
/// the true focal of 81.49 px, within 1 %).
#[test]
fn stitch_command_says_when_the_views_make_a_full_turn() {
    let (_, views, _, f) = crate::stitch::full_turn();
    let mut paths = Vec::new();
    for (i, v) in views.iter().enumerate() {
        let path = tmp(&format!("turn_{i}.png"));
        let (width, height) = (v.width(), v.height());
        let data = v.download(gpu()).unwrap();
        gpucv::io::write_image(
            &path,
            &HostImage::Rgba {
                width,
                height,
                data,
            },
        )
        .unwrap();
        paths.push(path.to_str().unwrap().to_string());
    }
    let pano = tmp("turn_pano.png");
    let mut args: Vec<&str> = vec!["stitch"];
    args.extend(paths.iter().map(String::as_str));
    args.extend(["-o", pano.to_str().unwrap(), "--warp", "cylinder"]);
    let out = gpucv(&args);
    ok(&out);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("a full turn"), "{said}");
    let (w, _) = read_image(&pano).unwrap().size();
    let turn = std::f64::consts::TAU * f;
    assert!(
        (f64::from(w) - turn).abs() < 0.01 * turn,
        "{w} columns, a turn is {turn:.1}"
    );
}

#[test]
fn stitch_command_writes_a_panorama_and_names_what_it_cannot_place() {
    let img = load("astronaut_256.png");
    let (l, r) = (
        crate::stitch::crop(&img, 0, 170, 1.0),
        crate::stitch::crop(&img, 86, 256, 1.0),
    );
    let write = |name: &str, c: &gpucv::cpu::CpuImage| {
        let path = tmp(name);
        let data = c.data.chunks(4).map(|p| [p[0], p[1], p[2], p[3]]).collect();
        gpucv::io::write_image(
            &path,
            &HostImage::Rgba {
                width: c.width as u32,
                height: c.height as u32,
                data,
            },
        )
        .unwrap();
        path
    };
    let (a, b) = (write("stitch_left.png", &l), write("stitch_right.png", &r));
    let pano = tmp("stitch_pano.png");
    for method in ["sift", "orb"] {
        let out = gpucv(&[
            "stitch",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "-o",
            pano.to_str().unwrap(),
            "--method",
            method,
        ]);
        ok(&out);
        let (w, h) = read_image(&pano).unwrap().size();
        assert!(
            (255..=258).contains(&w) && (255..=258).contains(&h),
            "{method}: {w}x{h}"
        );
    }
    // On a cylinder: the focal length is reported, the size is about the image's (a
    // sideways shift is a small turn of a long lens).
    let out = gpucv(&[
        "stitch",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "-o",
        pano.to_str().unwrap(),
        "--warp",
        "cylinder",
    ]);
    ok(&out);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("on a cylinder (focal"), "{said}");
    let (w, h) = read_image(&pano).unwrap().size();
    assert!(
        (250..=262).contains(&w) && (250..=262).contains(&h),
        "cylinder: {w}x{h}"
    );
    // One image: one line, exit 1, and the panorama from before left alone.
    let before = std::fs::read(&pano).unwrap();
    fails_with(
        &gpucv(&["stitch", a.to_str().unwrap(), "-o", pano.to_str().unwrap()]),
        "at least two",
    );
    // A view that overlaps nothing is named.
    let noise = write("stitch_noise.png", &random(160, 256, 4, 5));
    let out = gpucv(&[
        "stitch",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        noise.to_str().unwrap(),
        "-o",
        pano.to_str().unwrap(),
    ]);
    fails_with(&out, "stitch_noise.png");
    assert_eq!(std::fs::read(&pano).unwrap(), before);
}

/// `gpucv lines` prints cv2.HoughLines's lines (`rho theta votes`, strongest first) and with
/// --segments cv2.HoughLinesP's segments, both as tests/data/make_hough_refs.py recorded them,
/// and draws them with -o; an empty edge map, an unknown flag and a missing threshold fail
/// with one line and write nothing.
#[test]
fn lines_command_prints_opencvs_lines_and_segments() {
    let edges = data("hough/sudoku_edges.png");
    let overlay = tmp("sudoku_lines.png");
    let _ = std::fs::remove_file(&overlay);
    let out = gpucv(&[
        "lines",
        edges.to_str().unwrap(),
        "--threshold",
        "150",
        "-o",
        overlay.to_str().unwrap(),
    ]);
    ok(&out);
    let want = std::fs::read_to_string(data("hough/sudoku_lines_t150.csv")).unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), want.lines().count() - 1, "{text}");
    for (got, want) in text.lines().zip(want.lines().skip(1)) {
        let g: Vec<f64> = got.split(' ').map(|v| v.parse().unwrap()).collect();
        let w: Vec<f64> = want.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(g.len(), 3, "{got}");
        assert!(
            (g[0] - w[0]).abs() <= 1.0
                && (g[1] - w[1]).abs() <= 0.0175
                && (g[2] - w[2]).abs() <= 2.0,
            "{got} against cv2's {want}"
        );
    }
    let drawn = load_path(&overlay);
    assert_eq!((drawn.width, drawn.height), (558, 563));
    // The strongest line (rho 361, theta pi/2: the row y = 361) is red across the image.
    let red = |x: usize, y: usize| {
        let p = &drawn.data[(y * drawn.width + x) * drawn.channels..];
        p[0] == 255.0 && p[1] == 0.0 && p[2] == 0.0
    };
    assert!((0..558).all(|x| red(x, 361)));
    let out = gpucv(&[
        "lines",
        edges.to_str().unwrap(),
        "--threshold",
        "80",
        "--segments",
        "--min-length",
        "30",
        "--max-gap",
        "10",
    ]);
    ok(&out);
    let want = std::fs::read_to_string(data("hough/sudoku_segments_t80_l30_g10.csv")).unwrap();
    let want: Vec<String> = want.lines().skip(1).map(|l| l.replace(',', " ")).collect();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().collect::<Vec<_>>(), want);
    // Bad input.
    let empty = tmp("empty_edges.png");
    let blank = gpucv::io::HostImage::Gray {
        width: 16,
        height: 16,
        data: vec![0.0; 256],
    };
    gpucv::io::write_image(&empty, &blank).unwrap();
    let never = tmp("never_lines.png");
    let _ = std::fs::remove_file(&never);
    let out = gpucv(&[
        "lines",
        empty.to_str().unwrap(),
        "--threshold",
        "10",
        "-o",
        never.to_str().unwrap(),
    ]);
    fails_with(&out, "no edge pixels");
    assert_eq!(out.status.code(), Some(1));
    assert!(!never.exists());
    let out = gpucv(&["lines", edges.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let out = gpucv(&[
        "lines",
        edges.to_str().unwrap(),
        "--threshold",
        "10",
        "--rho",
        "0",
    ]);
    fails_with(&out, "rho");
    let out = gpucv(&[
        "lines",
        edges.to_str().unwrap(),
        "--threshold",
        "10",
        "--max-gap",
        "3",
    ]);
    fails_with(&out, "--segments");
    assert!(out.stdout.is_empty());
}

/// `gpucv circles` prints cv2.HoughCircles's circles (`x y radius`, strongest first) as
/// tests/data/make_hough_refs.py recorded them and draws them with -o; bad parameters fail
/// with one line.
#[test]
fn circles_command_prints_opencvs_circles() {
    let img = data("hough/smarties_gray.png");
    let overlay = tmp("smarties_circles.png");
    let _ = std::fs::remove_file(&overlay);
    let out = gpucv(&[
        "circles",
        img.to_str().unwrap(),
        "-o",
        overlay.to_str().unwrap(),
    ]);
    ok(&out);
    let want = std::fs::read_to_string(data("hough/smarties_circles_default.csv")).unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), want.lines().count() - 1, "{text}");
    for (got, want) in text.lines().zip(want.lines().skip(1)) {
        let g: Vec<f64> = got.split(' ').map(|v| v.parse().unwrap()).collect();
        let w: Vec<f64> = want.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            (g[0] - w[0]).hypot(g[1] - w[1]) <= 2.0 && (g[2] - w[2]).abs() <= 2.0,
            "{got} against cv2's {want}"
        );
    }
    let drawn = load_path(&overlay);
    assert_eq!((drawn.width, drawn.height), (413, 356));
    let out = gpucv(&["circles", img.to_str().unwrap(), "--dp", "0"]);
    fails_with(&out, "dp");
    let out = gpucv(&["circles", img.to_str().unwrap(), "--param2", "-3"]);
    fails_with(&out, "param2");
    assert!(out.stdout.is_empty());
}

/// `gpucv kmeans` quantises an image as cv2.kmeans does on its pixels (B, G, R): the
/// compactness and labels of tests/data/make_cluster_refs.py's run with the same seed, and
/// every output pixel its cluster's centre, rounded; bad input fails with one line.
#[test]
fn kmeans_command_quantises_as_opencv() {
    let img = data("astronaut_128x96.png");
    let out_path = tmp("astronaut_k8.png");
    let labels_path = tmp("astronaut_k8_labels.png");
    let out = gpucv(&[
        "kmeans",
        img.to_str().unwrap(),
        "-k",
        "8",
        "--seed",
        "1",
        "--attempts",
        "3",
        "-o",
        out_path.to_str().unwrap(),
        "--labels",
        labels_path.to_str().unwrap(),
    ]);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let c: f64 = text
        .trim()
        .strip_prefix("compactness ")
        .unwrap()
        .parse()
        .unwrap();
    let want = std::fs::read_to_string(data("cluster/astronaut_k8_pp.csv")).unwrap();
    let mut lines = want.lines();
    let wc: f64 = lines.next().unwrap().parse().unwrap();
    assert!((c - wc).abs() <= 1e-5 * wc, "{c} against {wc}");
    let centres: Vec<Vec<f32>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let labels = load_path(&labels_path);
    assert_eq!(labels.data, load("cluster/astronaut_k8_pp_labels.png").data);
    let q = load_path(&out_path);
    for (i, &l) in labels.data.iter().enumerate() {
        let c = &centres[l as usize];
        let p = &q.data[i * q.channels..];
        // B, G, R centres; the file is R, G, B.
        for (ch, v) in [(0, c[2]), (1, c[1]), (2, c[0])] {
            assert!(
                (p[ch] - v.round_ties_even()).abs() <= 1.0,
                "pixel {i}: {p:?} against {c:?}"
            );
        }
    }
    let out = gpucv(&[
        "kmeans",
        img.to_str().unwrap(),
        "-k",
        "0",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    fails_with(&out, "clusters");
    let out = gpucv(&["kmeans", img.to_str().unwrap(), "-k", "4"]);
    assert_eq!(out.status.code(), Some(2));
}

/// `gpucv components` writes the label map (16-bit PNG) and the statistics, and prints the
/// components' count, cv2.connectedComponentsWithStats's for the binarised sudoku.png.
#[test]
fn components_command_labels_as_opencv() {
    let img = data("cluster/sudoku_binary.png");
    let labels = tmp("sudoku_labels.png");
    let stats = tmp("sudoku_stats.csv");
    let out = gpucv(&[
        "components",
        img.to_str().unwrap(),
        "-o",
        labels.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    ok(&out);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "components 2935"
    );
    let map = read_image(&labels).unwrap();
    let HostImage::Gray { data: values, .. } = map else {
        panic!("a grey label map");
    };
    // 16-bit: label l reads back as l * 255 / 65535.
    let max = values
        .iter()
        .map(|v| (v * 65535.0 / 255.0).round() as u32)
        .max()
        .unwrap();
    assert_eq!(max, 2935);
    let text = std::fs::read_to_string(&stats).unwrap();
    assert_eq!(text.lines().count(), 1 + 2936);
    assert!(text.starts_with("label,left,top,width,height,area,cx,cy\n"));
    let out = gpucv(&[
        "components",
        img.to_str().unwrap(),
        "-o",
        labels.to_str().unwrap(),
        "--connectivity",
        "6",
    ]);
    fails_with(&out, "4 or 8");
}

#[test]
fn meanshift_command_filters_as_opencv() {
    let img = data("astronaut_128x96.png");
    let out_path = tmp("astronaut_meanshift.png");
    let labels = tmp("astronaut_meanshift_labels.png");
    let out = gpucv(&[
        "meanshift",
        img.to_str().unwrap(),
        "--sp",
        "8",
        "--sr",
        "16",
        "-o",
        out_path.to_str().unwrap(),
        "--labels",
        labels.to_str().unwrap(),
    ]);
    ok(&out);
    // cv2.pyrMeanShiftFiltering(img, 8, 16) (tests/data/make_cluster_refs.py), every pixel.
    assert_eq!(
        load_path(&out_path).data,
        load("cluster/meanshift_l1.png").data
    );
    // The segments of tests/suite/cluster.rs's flood fill of the same image (4-connected,
    // tolerance 1).
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "segments 4146");
    assert!(labels.exists());
    let grey = data("camera_128x96.png");
    let out = gpucv(&[
        "meanshift",
        grey.to_str().unwrap(),
        "--sp",
        "8",
        "--sr",
        "16",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    fails_with(&out, "colour image");
    let out = gpucv(&[
        "meanshift",
        img.to_str().unwrap(),
        "--sp",
        "8",
        "--sr",
        "16",
        "--max-level",
        "9",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    fails_with(&out, "0 to 8 pyramid levels");
}

fn calib_views(side: &str) -> Vec<String> {
    [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14]
        .iter()
        .map(|v| {
            data(&format!("calib/{side}{v:02}.jpg"))
                .to_str()
                .unwrap()
                .to_string()
        })
        .collect()
}

#[test]
fn calibrate_command_writes_what_undistort_reads() {
    let views = calib_views("left");
    let cam = tmp("left_camera.json");
    let mut args: Vec<&str> = vec!["calibrate"];
    args.extend(views.iter().map(String::as_str));
    args.extend([
        "--board",
        "9x6",
        "--square",
        "25",
        "-o",
        cam.to_str().unwrap(),
    ]);
    let out = gpucv(&args);
    ok(&out);
    // cv2.calibrateCamera of cv2's corners: rms 0.40869 (tests/data/calib/calibration.csv).
    let text = String::from_utf8_lossy(&out.stdout);
    let rms: f64 = text.trim().strip_prefix("rms ").unwrap().parse().unwrap();
    assert!((rms - 0.40869).abs() <= 0.05, "rms {rms}");
    let camera = gpucv::geometry::Camera::read(&cam).unwrap();
    assert!(
        (camera.k[0][0] - 536.07).abs() <= 5.36,
        "fx {}",
        camera.k[0][0]
    );
    let undistorted = tmp("left01_undistorted.png");
    ok(&gpucv(&[
        "undistort",
        &views[0],
        "--camera",
        cam.to_str().unwrap(),
        "-o",
        undistorted.to_str().unwrap(),
    ]));
    // Fewer than 3 views, and a view without the board (a grey image of the same size).
    let out = gpucv(&[
        "calibrate",
        &views[0],
        &views[1],
        "--board",
        "9x6",
        "-o",
        cam.to_str().unwrap(),
    ]);
    fails_with(&out, "at least 3 views");
    let blank = tmp("blank_640x480.png");
    gpucv::io::write_image(
        &blank,
        &HostImage::Gray {
            width: 640,
            height: 480,
            data: vec![128.0; 640 * 480],
        },
    )
    .unwrap();
    let out = gpucv(&[
        "calibrate",
        &views[0],
        &views[1],
        &views[2],
        blank.to_str().unwrap(),
        "--board",
        "9x6",
        "-o",
        cam.to_str().unwrap(),
    ]);
    fails_with(&out, "blank_640x480.png");
    let out = gpucv(&[
        "calibrate",
        &views[0],
        &views[1],
        &views[2],
        blank.to_str().unwrap(),
        "--board",
        "9x6",
        "--skip-missing",
        "-o",
        cam.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("skipped"));
}

#[test]
fn stereo_calibrate_command_writes_what_rectify_reads() {
    let (left, right) = (calib_views("left"), calib_views("right"));
    let rig = tmp("rig.json");
    let mut args: Vec<&str> = vec!["stereo-calibrate", "--left"];
    args.extend(left.iter().map(String::as_str));
    args.push("--right");
    args.extend(right.iter().map(String::as_str));
    args.extend([
        "--board",
        "9x6",
        "--square",
        "25",
        "-o",
        rig.to_str().unwrap(),
    ]);
    let out = gpucv(&args);
    ok(&out);
    // cv2.stereoCalibrate: rms 0.44777, T (-83.61, 1.04, 1.32) (tests/data/calib/stereo.csv).
    let text = String::from_utf8_lossy(&out.stdout);
    let rms: f64 = text.trim().strip_prefix("rms ").unwrap().parse().unwrap();
    assert!((rms - 0.44777).abs() <= 0.05, "rms {rms}");
    let parsed = gpucv::geometry::StereoRig::read(&rig, None).unwrap();
    assert!((parsed.t[0] + 83.61).abs() <= 0.84, "T {:?}", parsed.t);
    let dir = tmp("rectified");
    ok(&gpucv(&[
        "rectify",
        &left[0],
        &right[0],
        "--calib",
        rig.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
    ]));
    assert!(dir.join("left.png").exists() && dir.join("right.png").exists());
    let out = gpucv(&[
        "stereo-calibrate",
        "--left",
        &left[0],
        &left[1],
        "--right",
        &right[0],
        "--board",
        "9x6",
        "-o",
        rig.to_str().unwrap(),
    ]);
    fails_with(&out, "in pairs");
}
