//! The viewer driven headless on lavapipe with egui_kittest: a sample opens, every pipeline
//! runs and shows an output, a slider changes it, and the window matches its snapshot.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use gpucv_viewer::{Options, Pipeline, ViewerApp};

fn harness(options: Options) -> Harness<'static, ViewerApp> {
    Harness::builder()
        .with_size(egui::Vec2::new(1100.0, 720.0))
        .wgpu_setup(gpucv_viewer::with_viewer_device(
            egui_kittest::wgpu::default_wgpu_setup(),
        ))
        .build_eframe(move |cc| ViewerApp::new(cc, options))
}

#[test]
fn every_pipeline_runs_and_its_slider_changes_the_output() {
    let mut h = harness(Options::default());
    h.run_steps(2);
    assert!(h.state().errors.is_empty(), "{:?}", h.state().errors);
    assert_eq!(h.state().frames.len(), 1, "the camera sample opens");
    // The two-view pipelines are disabled on one image; open the samples they need.
    for p in Pipeline::ALL {
        let sample = match p {
            Pipeline::Stereo => Some(1),
            Pipeline::Tracks | Pipeline::DenseFlow | Pipeline::Hybrid | Pipeline::Stitch => Some(2),
            _ => None,
        };
        if let Some(k) = sample {
            h.get_by_label(["camera", "motorcycle (stereo)", "RubberWhale (frames)"][k])
                .click();
            h.run_steps(2);
        } else if h.state().frames.len() != 1 {
            h.get_by_label("camera").click();
            h.run_steps(2);
        }
        h.get_by_label(p.name()).click();
        h.run_steps(2);
        let app = h.state();
        assert_eq!(app.pipeline, p);
        assert!(app.errors.is_empty(), "{}: {:?}", p.name(), app.errors);
        let before = app
            .output_sum()
            .unwrap_or_else(|| panic!("{}: no output", p.name()));
        assert!(
            before.is_finite() && before != 0.0,
            "{}: empty output",
            p.name()
        );
        // Move the pipeline's first slider (as a drag of the value would) and check the output.
        let changed = {
            let params = &mut h.state_mut().params;
            match p {
                Pipeline::Blur => params.blur_sigma = 3.5,
                Pipeline::Median => params.median_ksize = 3,
                Pipeline::Bilateral => params.bilateral_sigma_color = 80.0,
                Pipeline::Spectrum => params.spectrum_gain = 40.0,
                Pipeline::Hybrid => params.hybrid_low = 12.0,
                Pipeline::Pyramid => params.pyramid_level = 3,
                Pipeline::Sobel => params.sobel_gain = 3.0,
                Pipeline::Canny => params.canny_high = 300.0,
                Pipeline::Match => params.match_size = 48,
                Pipeline::Stereo => params.stereo_p2 = 300,
                Pipeline::Tracks => params.tracks_max = 50,
                Pipeline::DenseFlow => params.flow_max_radius = 1.0,
                Pipeline::Stitch => params.stitch_multiband = false,
            }
            p != Pipeline::Tracks
        };
        h.run_steps(2);
        let after = h
            .state()
            .output_sum()
            .unwrap_or_else(|| panic!("{}: no output: {:?}", p.name(), h.state().errors));
        if changed {
            assert!(
                (after - before).abs() > 1e-6 * before.abs(),
                "{}: the output did not change ({before} then {after}; {:?})",
                p.name(),
                h.state().errors
            );
        } else {
            assert!(h.state().tracks() > 0, "no tracks");
        }
    }
}

#[test]
fn a_slider_drag_through_the_ui_reruns_the_pipeline() {
    let mut h = harness(Options {
        pipeline: Some(Pipeline::Blur),
        ..Options::default()
    });
    h.run_steps(2);
    let before = h.state().output_sum().unwrap();
    let sigma = h.state().params.blur_sigma;
    // Keyboard on the focused slider: arrow keys step its value.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "sigma")
        .focus();
    h.run_steps(1);
    for _ in 0..10 {
        h.key_press(egui::Key::ArrowRight);
        h.run_steps(1);
    }
    h.run_steps(2);
    assert!(
        h.state().params.blur_sigma > sigma,
        "the slider did not move"
    );
    assert!(h.state().output_sum().unwrap() != before);
}

#[test]
fn bad_files_show_an_error_and_the_viewer_keeps_running() {
    let dir = std::env::temp_dir().join("gpucv_viewer_test");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("not_an_image.png");
    std::fs::write(&bad, b"definitely not a png").unwrap();
    let mut h = harness(Options::default());
    h.run_steps(2);
    h.state_mut().open_paths(&[bad], false);
    h.run_steps(2);
    assert_eq!(h.state().errors.len(), 1, "{:?}", h.state().errors);
    assert!(h.state().errors[0].contains("not_an_image.png"));
    // The camera stays open and the pipeline still runs.
    assert_eq!(h.state().frames.len(), 1);
    assert!(h.state().output_sum().is_some());
    // Two images of different sizes.
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    h.state_mut().open_paths(
        &[data.join("camera_256.png"), data.join("coins_128x96.png")],
        true,
    );
    h.run_steps(2);
    assert!(
        h.state().errors.iter().any(|e| e.contains("one size")),
        "{:?}",
        h.state().errors
    );
}

#[test]
fn the_window_matches_its_snapshot() {
    let mut h = harness(Options {
        pipeline: Some(Pipeline::Canny),
        ..Options::default()
    });
    // Timings differ from run to run: hidden for the picture.
    h.state_mut().show_timings = false;
    h.run_steps(3);
    // Lavapipe renders the same on every run, but Mesa 22 and Mesa 25 sample the scaled output
    // a texel apart along some columns (about 450 pixels): one snapshot each, chosen by the
    // driver. The tolerance allows anti-aliasing noise on other adapters (egui_kittest's
    // default per-pixel threshold, 200 pixels).
    let mesa = h
        .state()
        .gpu()
        .and_then(|g| g.adapter_info())
        .and_then(|i| gpucv::mesa_version(&i.driver_info));
    let name = match mesa {
        Some((major, _)) if major < 25 => "canny_camera_mesa22",
        _ => "canny_camera",
    };
    h.snapshot_options(
        name,
        &egui_kittest::SnapshotOptions::new().max_failed_pixels(200),
    );
}

#[test]
fn the_output_saves_with_its_parameters() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    let mut h = harness(Options {
        files: vec![data.join("rubberwhale1.png"), data.join("rubberwhale2.png")],
        pipeline: Some(Pipeline::DenseFlow),
        ..Options::default()
    });
    h.run_steps(2);
    assert!(h.state().errors.is_empty(), "{:?}", h.state().errors);
    let dir = std::env::temp_dir().join("gpucv_viewer_save");
    std::fs::create_dir_all(&dir).unwrap();
    let flo = dir.join("flow.flo");
    h.state_mut().save(&flo).unwrap();
    let (w, hh, field) = gpucv::flow::read_flo(&flo).unwrap();
    assert_eq!(
        (w, hh),
        (h.state().frames[0].size().0, h.state().frames[0].size().1)
    );
    // RubberWhale moves by at most a few pixels: a plausible, finite field.
    let finite = field
        .iter()
        .filter(|f| f[0].is_finite() && f[1].is_finite())
        .count();
    assert_eq!(finite, field.len());
    let max = field
        .iter()
        .map(|f| f[0].hypot(f[1]))
        .fold(0.0f32, f32::max);
    assert!(max > 0.1 && max < 20.0, "largest flow {max}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(flo.with_extension("json")).unwrap())
            .unwrap();
    assert_eq!(json["pipeline"], "Dense flow");
    assert_eq!(json["params"]["flow_method"], "dis");
    assert_eq!(json["params"]["flow_preset"], "medium");
    // The colour picture as PNG.
    let png = dir.join("flow.png");
    h.state_mut().save(&png).unwrap();
    let img = gpucv::io::read_image(&png).unwrap();
    assert_eq!(img.size(), (w, hh));
}

#[test]
fn stereo_pairs_are_rectified_with_a_calibration() {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data");
    let dir = std::env::temp_dir().join("gpucv_viewer_calib");
    std::fs::create_dir_all(&dir).unwrap();
    let calib = dir.join("rig.json");
    // A slightly rotated rig for the 370x250 motorcycle pair (f = 300, baseline 1).
    std::fs::write(
        &calib,
        r#"{"left": {"K": [300, 0, 184, 0, 300, 124.5, 0, 0, 1], "dist": [-0.02, 0, 0, 0]},
            "right": {"K": [300, 0, 184, 0, 300, 124.5, 0, 0, 1]},
            "R": [[0.99995, -0.01, 0], [0.01, 0.99995, 0], [0, 0, 1]], "T": [-1, 0, 0]}"#,
    )
    .unwrap();
    let files = vec![
        data.join("motorcycle_left_370.png"),
        data.join("motorcycle_right_370.png"),
    ];
    let mut h = harness(Options {
        files: files.clone(),
        stereo: true,
        calib: Some(calib),
        pipeline: Some(Pipeline::Stereo),
        ..Options::default()
    });
    h.run_steps(2);
    let app = h.state();
    assert!(app.errors.is_empty(), "{:?}", app.errors);
    let names: Vec<&str> = app
        .output
        .as_ref()
        .unwrap()
        .stages
        .iter()
        .map(|s| s.name)
        .collect();
    assert!(names.contains(&"rectified left"), "{names:?}");
    // Depth uses the rectified f B (f = 300, |T| = 1).
    assert!(
        (app.params.stereo_fb - 300.0).abs() < 1.0,
        "{}",
        app.params.stereo_fb
    );
    // A calibration for another size is refused in the window; the pair is matched as it is.
    let wrong = dir.join("wrong.json");
    std::fs::write(
        &wrong,
        r#"{"K1": [300, 0, 64, 0, 300, 48, 0, 0, 1], "K2": [300, 0, 64, 0, 300, 48, 0, 0, 1],
            "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "T": [-1, 0, 0], "size": [128, 96]}"#,
    )
    .unwrap();
    let mut h = harness(Options {
        files,
        stereo: true,
        calib: Some(wrong),
        pipeline: Some(Pipeline::Stereo),
        ..Options::default()
    });
    h.run_steps(2);
    assert!(
        h.state().errors.iter().any(|e| e.contains("128x96")),
        "{:?}",
        h.state().errors
    );
    assert!(h.state().output_sum().is_some());
}

#[test]
fn the_timings_are_the_pipelines_own_work() {
    // At 640x480 on a device that also draws (the viewer's), every pipeline's time must be
    // its work: more than zero, within the run's wall-clock time (the GPU work is part of the
    // run), and, where it is GPU time, at least a fifth of a warm run's wall time. On lavapipe
    // the GPU is these CPU cores, so a warm run (pipelines compiled) is its GPU work plus a
    // recording that takes well under a millisecond; a timer that misses the work (Mesa 22's
    // rasteriser timestamps read ~0.1 ms for a 26 ms blur) or the tracker's LK (0.0) fails.
    let frame = |n: u32| {
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data"))
            .join(format!("basketball{n}.png"))
    };
    let mut h = harness(Options {
        files: vec![frame(1), frame(2)],
        ..Options::default()
    });
    h.run_steps(2);
    for p in [Pipeline::Blur, Pipeline::Canny, Pipeline::Tracks] {
        h.get_by_label(p.name()).click();
        h.run_steps(2);
        // Run it again, warm, by changing the frame.
        let next = 1 - h.state().current;
        h.state_mut().current = next;
        h.state_mut().playing = false;
        h.run_steps(2);
        let app = h.state();
        assert!(app.errors.is_empty(), "{}: {:?}", p.name(), app.errors);
        let out = app.output.as_ref().expect("an output");
        let (shown, kind) = out.shown_ms();
        assert!(shown > 0.0, "{}: {kind} time {shown} ms", p.name());
        assert!(
            shown <= out.wall_ms,
            "{}: {kind} {shown} ms is more than the run's wall time {} ms",
            p.name(),
            out.wall_ms
        );
        if kind == "GPU" {
            assert!(
                shown >= out.wall_ms / 5.0,
                "{}: GPU {shown} ms for a run of {} ms: the timestamps miss the work",
                p.name(),
                out.wall_ms
            );
        }
        if p == Pipeline::Tracks && kind == "GPU" {
            assert!(
                out.timings.iter().any(|(l, _)| l.starts_with("lk")),
                "the tracker's LK is timed: {:?}",
                out.timings
            );
        }
    }
}
