//! `gpucv-viewer [FILES... | FOLDER] [--stereo] [--pipeline NAME] [--fps N] [--frames N] [--bench N] [--window WxH] [--calib FILE]`

use std::path::PathBuf;
use std::process::ExitCode;

use gpucv_viewer::{Options, Pipeline, ViewerApp};

fn usage() -> &'static str {
    "usage: gpucv-viewer [FILES... | FOLDER] [--stereo] [--pipeline NAME] [--fps N] [--frames N] [--bench N] [--window WxH] [--calib FILE]\n\
     \x20 FILES      one image, a stereo pair (--stereo) or frames of a sequence; none: the built-in samples\n\
     \x20 --pipeline blur, median, bilateral, fft, hybrid, pyramid, sobel, canny, template, stereo, sparse, dense\n\
     \x20 --fps      playback rate of sequences (default 10)\n\
     \x20 --frames   close after this many frames (smoke tests)\n\
     \x20 --window   window size (default 1280x800)\n\
     \x20 --calib    stereo calibration (JSON or OpenCV YAML): rectify pairs, depth from f and B\n\
     \x20 --bench    frame rate of every pipeline over N frames each (re-run every frame), then close"
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Err(String::new()),
            "--stereo" => o.stereo = true,
            "--pipeline" => {
                let v = it.next().ok_or("--pipeline needs a name")?;
                o.pipeline =
                    Some(Pipeline::parse(v).ok_or_else(|| format!("unknown pipeline {v:?}"))?);
            }
            "--fps" => {
                let v = it.next().ok_or("--fps needs a number")?;
                let f: f32 = v.parse().map_err(|_| format!("bad --fps {v:?}"))?;
                if !(f > 0.0 && f <= 240.0) {
                    return Err(format!("--fps must be in (0, 240], got {v}"));
                }
                o.fps = Some(f);
            }
            "--bench" => {
                let v = it.next().ok_or("--bench needs a frame count")?;
                o.bench = Some(v.parse().map_err(|_| format!("bad --bench {v:?}"))?);
            }
            "--calib" => {
                let v = it.next().ok_or("--calib needs a stereo calibration file")?;
                let p = PathBuf::from(v);
                if !p.is_file() {
                    return Err(format!("{v}: no such file"));
                }
                o.calib = Some(p);
            }
            "--window" => {
                let v = it.next().ok_or("--window needs WxH")?;
                let (w, h) = v
                    .split_once(['x', 'X'])
                    .and_then(|(w, h)| Some((w.parse::<f32>().ok()?, h.parse::<f32>().ok()?)))
                    .filter(|(w, h)| *w >= 320.0 && *h >= 240.0 && *w <= 8192.0 && *h <= 8192.0)
                    .ok_or_else(|| format!("bad --window {v:?}: WxH, at least 320x240"))?;
                o.window = Some((w, h));
            }
            "--frames" => {
                let v = it.next().ok_or("--frames needs a count")?;
                o.quit_after = Some(v.parse().map_err(|_| format!("bad --frames {v:?}"))?);
            }
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            f => {
                let p = PathBuf::from(f);
                if !p.exists() {
                    return Err(format!("{f}: no such file or folder"));
                }
                o.files.push(p);
            }
        }
    }
    Ok(o)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match parse(&args) {
        Ok(o) => o,
        Err(e) if e.is_empty() => {
            println!("{}", usage());
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("gpucv-viewer: {e} (see gpucv-viewer --help)");
            return ExitCode::from(2);
        }
    };
    let native = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_inner_size({
                let (w, h) = options.window.unwrap_or((1280.0, 800.0));
                [w, h]
            })
            .with_title("gpucv viewer")
            .with_drag_and_drop(true),
        wgpu_options: egui_wgpu::WgpuConfiguration {
            // Present without waiting for vertical sync where the surface allows it: the
            // frame rate is the pipelines' (and lavapipe's FIFO presentation stalls frames).
            surface: egui_wgpu::SurfaceConfig {
                present_mode: wgpu::PresentMode::AutoNoVsync,
                desired_maximum_frame_latency: Some(2),
            },
            wgpu_setup: gpucv_viewer::with_viewer_device(egui_wgpu::WgpuSetup::CreateNew(
                egui_wgpu::WgpuSetupCreateNew::without_display_handle(),
            )),
            ..Default::default()
        },
        ..Default::default()
    };
    match eframe::run_native(
        "gpucv viewer",
        native,
        Box::new(move |cc| Ok(Box::new(ViewerApp::new(cc, options)))),
    ) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gpucv-viewer: {e}");
            ExitCode::FAILURE
        }
    }
}
