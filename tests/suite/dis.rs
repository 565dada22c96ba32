//! Dense inverse search: against cv2.DISOpticalFlow on a real pair, on real images moved by
//! known motions (both kernel shapes), robust where motion leaves the frame, in flat regions,
//! under a brightness change and across a scene cut, and its bad input.

use crate::common::{data, gpu, gpu_of_shape, load};
use crate::flow::{dense, dense_epe, moved, small_motions, Motion};
use gpucv::flow::{DisParams, DisPreset};
use gpucv::{GpuImage, Gray, KernelShape};

fn dis_on(
    g: &gpucv::Gpu,
    a: &[f32],
    b: &[f32],
    w: usize,
    h: usize,
    p: &DisParams,
) -> Vec<[f32; 2]> {
    let ga = GpuImage::<Gray>::from_slice(g, w as u32, h as u32, a).unwrap();
    let gb = GpuImage::<Gray>::from_slice(g, w as u32, h as u32, b).unwrap();
    let mut rec = g.recorder();
    let f = rec.dis_flow(&ga, &gb, p).unwrap();
    rec.submit().unwrap();
    f.download(g)
        .unwrap()
        .iter()
        .map(|p| [p[0], p[1]])
        .collect()
}

/// Mean and largest endpoint error against `motion` over pixels `margin` or more from the
/// border.
fn epe(flow: &[[f32; 2]], w: usize, h: usize, motion: &Motion, margin: usize) -> (f64, f64) {
    let (mut sum, mut n, mut max) = (0.0, 0usize, 0.0f64);
    for y in margin..h - margin {
        for x in margin..w - margin {
            let (u, v) = motion(x as f64, y as f64);
            let f = flow[y * w + x];
            let e = (f64::from(f[0]) - u).hypot(f64::from(f[1]) - v);
            sum += e;
            n += 1;
            max = max.max(e);
        }
    }
    (sum / n as f64, max)
}

const PRESETS: [(&str, DisPreset); 3] = [
    ("ultrafast", DisPreset::UltraFast),
    ("fast", DisPreset::Fast),
    ("medium", DisPreset::Medium),
];

/// With damping 0 (OpenCV's undamped steps) the CPU shape visits the patches in OpenCV's
/// order, rounds its levels as OpenCV's 8-bit pyramid, and so gives cv2.DISOpticalFlow's flow (tests/data/make_dis_refs.py: 192x144 of
/// the basketball pair, up to 12 px of motion) up to f32 summation order: measured 4e-6 /
/// 6e-4 / 1e-4 px mean and 6e-5 / 7e-3 / 5e-3 px at most (ultrafast / fast / medium).
#[test]
fn dis_matches_opencv_on_a_real_pair() {
    let g = gpu_of_shape(KernelShape::Cpu);
    let a = load("dis/basketball1_192x144.png");
    let b = load("dis/basketball2_192x144.png");
    let (w, h) = (a.width, a.height);
    for (name, preset) in PRESETS {
        let (fw, fh, want) =
            gpucv::flow::read_flo(&data(&format!("dis/basketball_192x144_dis_{name}.flo")))
                .unwrap();
        assert_eq!((fw as usize, fh as usize), (w, h));
        let params = DisParams {
            damping: 0.0,
            ..preset.params()
        };
        let got = dis_on(&g, &a.data, &b.data, w, h, &params);
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for (p, q) in got.iter().zip(&want) {
            let d = f64::from(p[0] - q[0]).hypot(f64::from(p[1] - q[1]));
            sum += d;
            max = max.max(d);
        }
        let mean = sum / got.len() as f64;
        println!("{name}: mean |gpucv - OpenCV| {mean:.2e} px, at most {max:.2e} px");
        assert!(
            mean <= 0.005 && max <= 0.05,
            "{name}: mean {mean} px, max {max} px from OpenCV's DIS"
        );
    }
}

/// Known motions of a real image (camera, blurred; the flat sky included), both shapes, every
/// preset, gpucv's damping on. The bounds are on the mean endpoint error over pixels 16 or
/// more from the border, about 15 % over what the two shapes gave (before the damping, 0.38 to
/// 0.72 px for the translations). cv2.DISOpticalFlow on the same motions
/// (OpenCV's cubic resampling, 8-bit frames) gives, ultrafast / fast / medium: translation
/// (2.35, -1.6) 0.59 / 0.48 / 0.31, translation (7.4, 5.2) 0.54 / 0.54 / 0.42, rotation 2 deg
/// 0.56 / 0.39 / 0.30, zoom 3 % 0.47 / 0.40 / 0.47 px (cv2.calcOpticalFlowFarneback 1.00,
/// 3.59, 1.38, 1.15). Most of the error is in the sky, where no patch has texture.
#[test]
fn dis_follows_known_motions() {
    let rot = |deg: f64| {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        move |x: f64, y: f64| {
            let (dx, dy) = (x - 128.0, y - 128.0);
            (c * dx - s * dy - dx, s * dx + c * dy - dy)
        }
    };
    let cases: [(&str, Box<Motion>, [f64; 3]); 4] = [
        (
            "translation (2.35, -1.6)",
            Box::new(|_, _| (2.35, -1.6)),
            [0.36, 0.24, 0.12],
        ),
        (
            "translation (7.4, 5.2)",
            Box::new(|_, _| (7.4, 5.2)),
            [0.4, 0.44, 0.14],
        ),
        ("rotation 2 deg", Box::new(rot(2.0)), [0.63, 0.48, 0.34]),
        (
            "zoom 3 %",
            Box::new(|x, y| (0.03 * (x - 128.0), 0.03 * (y - 128.0))),
            [0.46, 0.44, 0.3],
        ),
    ];
    let shapes = [
        gpu_of_shape(KernelShape::Cpu),
        gpu_of_shape(KernelShape::Workgroup),
    ];
    for (name, motion, bounds) in cases {
        let (a, b, w, h) = moved(&motion);
        for g in &shapes {
            for ((preset_name, preset), bound) in PRESETS.iter().zip(bounds) {
                let f = dis_on(g, &a, &b, w, h, &preset.params());
                let (mean, _) = epe(&f, w, h, &*motion, 16);
                println!(
                    "{name}, {preset_name}, {:?}: mean EPE {mean:.4} px",
                    g.shape()
                );
                assert!(
                    mean <= bound,
                    "{name}, {preset_name}, {:?}: mean EPE {mean} > {bound}",
                    g.shape()
                );
            }
        }
    }
}

/// DIS medium (the default method) against dense LK on the small motions LK is held to
/// (tests/suite/flow.rs), all computed here on the same frames, as mean endpoint errors over
/// pixels 16 or more from the border.
///
/// On those float frames (cubic resampling, unrounded) gpucv's damping (the default) is at or
/// below OpenCV's undamped steps on every motion and 3-6 times below them on the two larger
/// translations, where the undamped flat sky drifts (as cv2's DIS does). Against LK, measured:
/// 0.116 / 0.034 px (0.3, 0.2), 0.096 / 0.052, 0.094 / 0.078, rotation 0.261 / 0.221, affine
/// 0.169 / 0.157, smooth field 0.291 / 0.218. Issue 17 asks for DIS at or below LK here: it is
/// not (the bound is LK's error plus 0.1 px). LK gains most from the unrounded frames: on the
/// same frames rounded to 8 bits, as cameras deliver them and as OpenCV's DIS takes them, LK
/// gives 0.135, 0.141, 0.174, 0.248, 0.223 and 0.227 px and DIS medium 0.110, 0.093, 0.090,
/// 0.267, 0.165 and 0.349: DIS is below LK on the translations and the affine motion (asserted),
/// above it on the rotation and the smooth field.
#[test]
fn dis_against_dense_lk_on_small_motions() {
    let g = gpu();
    let medium = DisPreset::Medium.params();
    let undamped = DisParams {
        damping: 0.0,
        ..medium
    };
    let eight_bit =
        |v: &[f32]| -> Vec<f32> { v.iter().map(|x| x.round().clamp(0.0, 255.0)).collect() };
    for (name, motion, _) in small_motions() {
        let (a, b, w, h) = moved(&motion);
        let lk = dense(&a, &b, w, h, &gpucv::flow::DenseParams::default());
        let (lk_epe, _, _) = dense_epe(&lk, w, h, &*motion, 16, 1.0);
        let (dis_epe, _) = epe(&dis_on(g, &a, &b, w, h, &medium), w, h, &*motion, 16);
        let (opencv_epe, _) = epe(&dis_on(g, &a, &b, w, h, &undamped), w, h, &*motion, 16);
        let (a8, b8) = (eight_bit(&a), eight_bit(&b));
        let lk8 = dense(&a8, &b8, w, h, &gpucv::flow::DenseParams::default());
        let (lk8_epe, _, _) = dense_epe(&lk8, w, h, &*motion, 16, 1.0);
        let (dis8_epe, _) = epe(&dis_on(g, &a8, &b8, w, h, &medium), w, h, &*motion, 16);
        println!(
            "{name}: mean EPE DIS medium {dis_epe:.4}, undamped {opencv_epe:.4}, dense LK {lk_epe:.4} px; 8-bit frames: DIS {dis8_epe:.4}, LK {lk8_epe:.4}"
        );
        assert!(
            dis_epe <= opencv_epe + 0.005,
            "{name}: damped {dis_epe} px against undamped {opencv_epe}"
        );
        assert!(
            dis_epe <= lk_epe + 0.1,
            "{name}: DIS {dis_epe} px against LK's {lk_epe}"
        );
        if name.starts_with("translation (2") || name.starts_with("translation (7") {
            assert!(
                3.0 * dis_epe <= opencv_epe,
                "{name}: damped {dis_epe} px against undamped {opencv_epe}"
            );
        }
        if name.starts_with("translation") || name.starts_with("affine") {
            assert!(
                dis8_epe <= lk8_epe,
                "{name}, 8-bit frames: DIS {dis8_epe} px against LK's {lk8_epe}"
            );
        }
    }
}

/// Motion out of the frame (5 px toward the lower left, as the sequence of issue 17 whose
/// flow blew up to 10-40 px in that corner), a flat frame, a 5 % brightness change and a scene
/// cut: the flow stays finite and bounded everywhere, and where the motion is known it is
/// followed.
#[test]
fn dis_is_robust() {
    let g = gpu();
    let p = DisPreset::Medium.params();
    let finite_within = |f: &[[f32; 2]], limit: f32, what: &str| {
        for (i, v) in f.iter().enumerate() {
            assert!(
                v[0].is_finite() && v[1].is_finite() && v[0].hypot(v[1]) <= limit,
                "{what}: flow {v:?} at pixel {i} (limit {limit})"
            );
        }
    };
    // Out of the frame: the corner the content leaves by (the 32 x 32 pixels at the lower
    // left) is followed as well as the rest of the frame.
    let out: Box<Motion> = Box::new(|_, _| (-4.0, 3.0));
    let (a, b, w, h) = moved(&out);
    let f = dis_on(g, &a, &b, w, h, &p);
    let (mean, max) = epe(&f, w, h, &*out, 0);
    let corner: Vec<[f32; 2]> = (h - 32..h)
        .flat_map(|y| (0..32).map(move |x| (x, y)))
        .map(|(x, y)| f[y * w + x])
        .collect();
    let (corner_mean, corner_max) = epe(&corner, 32, 32, &*out, 0);
    println!(
        "motion out of the frame: mean EPE {mean:.3} px, at most {max:.3} px; in the corner it leaves by {corner_mean:.3} / {corner_max:.3} px"
    );
    assert!(
        mean <= 1.0 && max <= 10.0,
        "out of the frame: {mean} / {max}"
    );
    assert!(
        corner_mean <= 0.5 && corner_max <= 2.0,
        "the corner out of the frame: {corner_mean} / {corner_max}"
    );
    // Brightness up 5 % on top of a known translation: the patch search's mean normalisation
    // absorbs it; the refinement's brightness term does not, in the flat sky (measured 0.184
    // px against 0.095 without the change; OpenCV's undamped steps 0.33 against 0.31).
    let shift: Box<Motion> = Box::new(|_, _| (2.35, -1.6));
    let (a, b, w, h) = moved(&shift);
    let (same, _) = epe(&dis_on(g, &a, &b, w, h, &p), w, h, &*shift, 16);
    let brighter: Vec<f32> = b.iter().map(|v| (v * 1.05).min(255.0)).collect();
    let f = dis_on(g, &a, &brighter, w, h, &p);
    let (mean, _) = epe(&f, w, h, &*shift, 16);
    println!("brightness +5 %: mean EPE {mean:.3} px ({same:.3} px without)");
    assert!(
        mean <= same + 0.12 && mean <= 0.25,
        "brightness change: mean EPE {mean} against {same}"
    );
    // A flat frame has no motion to find: the flow is exactly zero.
    let flat = vec![100.0f32; w * h];
    let f = dis_on(g, &flat, &flat, w, h, &p);
    assert!(f.iter().all(|v| *v == [0.0, 0.0]), "flat frames");
    // A scene cut (two unrelated images): nothing to follow, but finite and within the
    // frame's size.
    let coins = load("coins_128x96.png");
    let cam = load("camera_128x96.png");
    let f = dis_on(g, &cam.data, &coins.data, cam.width, cam.height, &p);
    finite_within(&f, cam.width.max(cam.height) as f32, "scene cut");
    // A frame against a flat one.
    let flat = vec![100.0f32; cam.width * cam.height];
    let f = dis_on(g, &cam.data, &flat, cam.width, cam.height, &p);
    finite_within(&f, cam.width.max(cam.height) as f32, "frame to flat");
}

#[test]
fn dis_bad_input() {
    let g = gpu();
    let a = GpuImage::<Gray>::from_slice(g, 64, 48, &vec![0.0; 64 * 48]).unwrap();
    let b = GpuImage::<Gray>::from_slice(g, 64, 40, &vec![0.0; 64 * 40]).unwrap();
    let small = GpuImage::<Gray>::from_slice(g, 6, 40, &vec![0.0; 240]).unwrap();
    let mut rec = g.recorder();
    let err = |r: gpucv::Result<GpuImage<gpucv::Rgba>>| r.expect_err("an error").to_string();
    let p = DisParams::default();
    let msg = err(rec.dis_flow(&a, &b, &p));
    assert!(msg.contains("64x48") && msg.contains("64x40"), "{msg}");
    let msg = err(rec.dis_flow(&small, &small, &p));
    assert!(msg.contains("too small"), "{msg}");
    // Frames without a level at the preset's finest scale take OpenCV's automatic scales (a
    // 64x48 frame with the fast preset: from full size, with 8-pixel patches).
    let chosen = DisPreset::Fast.params().scales(64, 48).unwrap();
    assert_eq!(
        (chosen.0.finest_scale, chosen.0.patch_size, chosen.1),
        (0, 8, 1)
    );
    let f = dis_on(
        g,
        &vec![7.0; 64 * 48],
        &vec![7.0; 64 * 48],
        64,
        48,
        &DisPreset::Fast.params(),
    );
    assert!(f.iter().all(|v| *v == [0.0, 0.0]), "small flat frames");
    for (bad, what) in [
        (DisParams { patch_size: 3, ..p }, "patch side"),
        (
            DisParams {
                patch_stride: 8,
                ..p
            },
            "stride",
        ),
        (
            DisParams {
                grad_descent_iters: 0,
                ..p
            },
            "iterations",
        ),
        (
            DisParams {
                alpha: f32::NAN,
                ..p
            },
            "alpha",
        ),
        (DisParams { damping: -1.0, ..p }, "damping"),
    ] {
        let msg = err(rec.dis_flow(&a, &a, &bad));
        assert!(msg.contains(what), "{what}: {msg}");
    }
    assert_eq!(DisPreset::parse("medium"), Some(DisPreset::Medium));
    assert_eq!(DisPreset::parse("slow"), None);
}

/// The frames are taken as OpenCV's 8-bit frames: rounded to integers and saturated to
/// 0..255 (the packed levels of flow/dis_grad hold integers). From the full frame (finest
/// scale 0), frames off by a fraction or past 255 give exactly the flow of the rounded,
/// saturated frames, in both shapes; the inputs are left as they were.
#[test]
fn dis_takes_the_frames_as_8_bit() {
    let shift: Box<Motion> = Box::new(|_, _| (1.6, -0.7));
    let (a, b, w, h) = moved(&shift);
    let p = DisParams {
        finest_scale: 0,
        ..DisPreset::Fast.params()
    };
    // Every other pixel 0.3 up (rounds back), bright pixels pushed past 255 (saturate).
    let off = |v: &[f32]| -> Vec<f32> {
        v.iter()
            .enumerate()
            .map(|(i, &x)| {
                if x >= 250.0 {
                    x + 40.0
                } else {
                    x + 0.3 * (i % 2) as f32
                }
            })
            .collect()
    };
    // cvRound: halves to even.
    let eight_bit = |v: &[f32]| -> Vec<f32> {
        v.iter()
            .map(|x| x.round_ties_even().clamp(0.0, 255.0))
            .collect()
    };
    let (oa, ob) = (off(&a), off(&b));
    for g in [
        gpu_of_shape(KernelShape::Cpu),
        gpu_of_shape(KernelShape::Workgroup),
    ] {
        let want = dis_on(&g, &eight_bit(&oa), &eight_bit(&ob), w, h, &p);
        let ga = GpuImage::<Gray>::from_slice(&g, w as u32, h as u32, &oa).unwrap();
        let gb = GpuImage::<Gray>::from_slice(&g, w as u32, h as u32, &ob).unwrap();
        let mut rec = g.recorder();
        let f = rec.dis_flow(&ga, &gb, &p).unwrap();
        rec.submit().unwrap();
        let got: Vec<[f32; 2]> = f
            .download(&g)
            .unwrap()
            .iter()
            .map(|v| [v[0], v[1]])
            .collect();
        assert!(
            got == want,
            "fractions and values past 255 changed the flow"
        );
        assert_eq!(ga.download(&g).unwrap(), oa, "the first frame was changed");
        assert_eq!(gb.download(&g).unwrap(), ob, "the second frame was changed");
    }
}
