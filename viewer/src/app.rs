//! The viewer window: inputs, the pipeline menu and its parameters, input and output side by
//! side with linked zoom and pan, the value under the cursor, the stages, GPU timings and
//! saving. The engine runs on eframe's own wgpu device.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use egui::{Color32, Rect, Sense, Vec2};
use gpucv::io::{Depth, HostImage};
use gpucv::{Gpu, GpuImage, Gray, Luma, Rgba};

use crate::pipelines::{self, Frame, Meaning, Output, Params, Pipeline, StageImage, Values};
use crate::present::{Presenter, Shown, ViewTexture};

/// How the viewer starts.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Files (or one folder) to open; none opens the built-in camera sample.
    pub files: Vec<PathBuf>,
    /// Two files are a stereo pair (left, right) rather than a sequence.
    pub stereo: bool,
    /// The first pipeline.
    pub pipeline: Option<Pipeline>,
    /// Playback rate of sequences, frames per second.
    pub fps: Option<f32>,
    /// Close after this many frames (for smoke tests under Xvfb).
    pub quit_after: Option<u64>,
    /// A stereo calibration (JSON or OpenCV YAML, as `gpucv rectify --calib`): stereo pairs
    /// are rectified before matching, and depth under the cursor uses its focal length and
    /// baseline.
    pub calib: Option<PathBuf>,
    /// Window size (default 1280x800).
    pub window: Option<(f32, f32)>,
    /// Frame-rate benchmark: run every pipeline (that the inputs allow) for this many frames,
    /// re-running it on every frame, print frames per second, and close.
    pub bench: Option<u64>,
}

/// What the inputs are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceKind {
    Single,
    StereoPair,
    Sequence,
}

/// The built-in samples (from tests/data): name, kind, PNG bytes.
const SAMPLES: [(&str, SourceKind, &[&[u8]]); 4] = [
    (
        "camera",
        SourceKind::Single,
        &[include_bytes!("../../tests/data/camera_256.png")],
    ),
    (
        "motorcycle (stereo)",
        SourceKind::StereoPair,
        &[
            include_bytes!("../../tests/data/motorcycle_left_370.png"),
            include_bytes!("../../tests/data/motorcycle_right_370.png"),
        ],
    ),
    (
        "RubberWhale (frames)",
        SourceKind::Sequence,
        &[
            include_bytes!("../../tests/data/rubberwhale1.png"),
            include_bytes!("../../tests/data/rubberwhale2.png"),
        ],
    ),
    (
        "basketball (frames)",
        SourceKind::Sequence,
        &[
            include_bytes!("../../tests/data/basketball1.png"),
            include_bytes!("../../tests/data/basketball2.png"),
        ],
    ),
];

/// Zoom and pan shared by both panes: the image point at the panes' centres (0..1 across
/// the image) and the zoom over fitting the image in the pane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub center: Vec2,
    pub zoom: f32,
}

impl Default for View {
    fn default() -> Self {
        View {
            center: Vec2::splat(0.5),
            zoom: 1.0,
        }
    }
}

/// A simple in-window file browser (the viewer's file dialog).
struct Browser {
    dir: PathBuf,
    entries: Vec<(String, bool)>,
    chosen: Vec<PathBuf>,
    stereo: bool,
}

impl Browser {
    fn open(dir: PathBuf) -> Browser {
        let mut b = Browser {
            dir,
            entries: Vec::new(),
            chosen: Vec::new(),
            stereo: false,
        };
        b.refresh();
        b
    }

    fn refresh(&mut self) {
        self.entries.clear();
        if let Ok(rd) = std::fs::read_dir(&self.dir) {
            for e in rd.flatten() {
                let is_dir = e.path().is_dir();
                self.entries
                    .push((e.file_name().to_string_lossy().into_owned(), is_dir));
            }
        }
        self.entries
            .sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    }
}

/// The viewer app.
pub struct ViewerApp {
    gpu: Option<std::sync::Arc<Gpu>>,
    render: Option<egui_wgpu::RenderState>,
    presenter: Option<Presenter>,
    /// The loaded views.
    pub frames: Vec<Frame>,
    /// What they are.
    pub kind: SourceKind,
    /// The current frame of a sequence.
    pub current: usize,
    pub playing: bool,
    pub fps: f32,
    last_advance: Instant,
    /// The selected pipeline.
    pub pipeline: Pipeline,
    /// Its parameters.
    pub params: Params,
    /// Which stage of the output is shown.
    pub stage: usize,
    ran: Option<(Pipeline, Params, usize, usize)>,
    /// The last result.
    pub output: Option<Output>,
    input_tex: Option<ViewTexture>,
    output_tex: Option<ViewTexture>,
    /// Zoom and pan of both panes.
    pub view: View,
    readout: String,
    /// GPU milliseconds of the last runs (total) and frame times, for the plot.
    pub gpu_history: VecDeque<f64>,
    frame_history: VecDeque<f64>,
    last_frame: Instant,
    /// Messages shown in the window (bad files, pipelines that cannot run).
    pub errors: Vec<String>,
    tracker: Option<gpucv::flow::Tracker>,
    tracked_frame: Option<usize>,
    calib: Option<PathBuf>,
    rectify: Option<pipelines::Rectify>,
    browser: Option<Browser>,
    save_path: String,
    frames_drawn: u64,
    quit_after: Option<u64>,
    /// Whether the timings (numbers and plot) are shown.
    pub show_timings: bool,
    bench: Option<Bench>,
}

/// The frame-rate benchmark's progress.
struct Bench {
    frames: u64,
    index: usize,
    count: u64,
    start: Instant,
    gpu_ms: f64,
    rows: Vec<(Pipeline, f64, f64)>,
}

impl ViewerApp {
    /// The app on eframe's device (`cc.wgpu_render_state`), with `options`' inputs.
    pub fn new(cc: &eframe::CreationContext<'_>, options: Options) -> ViewerApp {
        let render = cc.wgpu_render_state.clone();
        let gpu = render
            .as_ref()
            .map(|r| std::sync::Arc::new(Gpu::from_wgpu(r.device.clone(), r.queue.clone())));
        let presenter = render.as_ref().map(|r| Presenter::new(&r.device));
        let mut app = ViewerApp {
            gpu,
            render,
            presenter,
            frames: Vec::new(),
            kind: SourceKind::Single,
            current: 0,
            playing: false,
            fps: options.fps.unwrap_or(10.0),
            last_advance: Instant::now(),
            pipeline: options.pipeline.unwrap_or(Pipeline::Canny),
            params: Params::default(),
            stage: 0,
            ran: None,
            output: None,
            input_tex: None,
            output_tex: None,
            view: View::default(),
            readout: String::new(),
            gpu_history: VecDeque::new(),
            frame_history: VecDeque::new(),
            last_frame: Instant::now(),
            errors: Vec::new(),
            tracker: None,
            tracked_frame: None,
            calib: options.calib.clone(),
            rectify: None,
            browser: None,
            save_path: "gpucv-viewer-output.png".into(),
            frames_drawn: 0,
            quit_after: options.quit_after,
            show_timings: true,
            bench: options.bench.map(|frames| Bench {
                frames: frames.max(2),
                index: 0,
                count: 0,
                start: Instant::now(),
                gpu_ms: 0.0,
                rows: Vec::new(),
            }),
        };
        if app.gpu.is_none() {
            app.errors
                .push("eframe gave no wgpu device: start the viewer with the wgpu renderer".into());
            return app;
        }
        if options.files.is_empty() {
            app.open_sample(0);
        } else {
            app.open_paths(&options.files, options.stereo);
        }
        app
    }

    /// Opens built-in sample `k` (see `SAMPLES`).
    pub fn open_sample(&mut self, k: usize) {
        let (name, kind, pngs) = SAMPLES[k.min(SAMPLES.len() - 1)];
        let mut hosts = Vec::new();
        for (i, bytes) in pngs.iter().enumerate() {
            match gpucv::io::decode_with_depth(bytes) {
                Ok((h, depth)) => hosts.push((format!("{name} {}", i + 1), h, depth)),
                Err(e) => self.errors.push(format!("sample {name}: {e}")),
            }
        }
        self.set_frames(hosts, kind);
    }

    /// Opens files: one image, a stereo pair (`stereo`), a sequence (several files or one
    /// folder of images, in name order). Errors are shown; the current input stays.
    pub fn open_paths(&mut self, paths: &[PathBuf], stereo: bool) {
        let mut files: Vec<PathBuf> = Vec::new();
        for p in paths {
            if p.is_dir() {
                let mut inside: Vec<PathBuf> = std::fs::read_dir(p)
                    .map(|rd| {
                        rd.flatten()
                            .map(|e| e.path())
                            .filter(|f| is_image(f))
                            .collect()
                    })
                    .unwrap_or_default();
                inside.sort();
                if inside.is_empty() {
                    self.errors.push(format!(
                        "{}: no PNG, JPEG, TIFF, PNM, BMP, WebP or PFM images in the folder",
                        p.display()
                    ));
                }
                files.extend(inside);
            } else {
                files.push(p.clone());
            }
        }
        if files.is_empty() {
            return;
        }
        let mut hosts = Vec::new();
        for f in &files {
            match gpucv::io::read_image_with_depth(f) {
                Ok((h, depth)) => hosts.push((
                    f.file_name().map_or_else(
                        || f.display().to_string(),
                        |n| n.to_string_lossy().into_owned(),
                    ),
                    h,
                    depth,
                )),
                Err(e) => {
                    self.errors.push(e.to_string());
                    return;
                }
            }
        }
        let size = hosts[0].1.size();
        if let Some((n, h, _)) = hosts.iter().find(|(_, h, _)| h.size() != size) {
            self.errors.push(format!(
                "{n} is {}x{}, the first image {}x{}: the views must have one size",
                h.size().0,
                h.size().1,
                size.0,
                size.1
            ));
            return;
        }
        let kind = match hosts.len() {
            1 => SourceKind::Single,
            2 if stereo => SourceKind::StereoPair,
            _ => SourceKind::Sequence,
        };
        self.set_frames(hosts, kind);
    }

    fn set_frames(&mut self, hosts: Vec<(String, HostImage, Depth)>, kind: SourceKind) {
        let Some(gpu) = &self.gpu else { return };
        let mut frames = Vec::new();
        for (name, h, depth) in hosts {
            match upload(gpu, name, &h, depth) {
                Ok(f) => frames.push(f),
                Err(e) => {
                    self.errors.push(e.to_string());
                    return;
                }
            }
        }
        if frames.is_empty() {
            return;
        }
        self.frames = frames;
        self.kind = kind;
        self.current = 0;
        self.playing = false;
        self.tracker = None;
        self.tracked_frame = None;
        self.ran = None;
        self.view = View::default();
        if self.pipeline.needs_two() && self.frames.len() < 2 {
            self.pipeline = Pipeline::Canny;
        }
        self.load_calibration();
    }

    /// Reads the stereo calibration for the views' size (a bad file is shown as an error and
    /// the pairs are matched as they are).
    fn load_calibration(&mut self) {
        self.rectify = None;
        let (Some(path), Some(f)) = (&self.calib, self.frames.first()) else {
            return;
        };
        if self.kind != SourceKind::StereoPair {
            return;
        }
        let size = f.size();
        let made = gpucv::geometry::StereoRig::read(path, Some(size)).and_then(|rig| {
            if rig.size != size {
                return Err(gpucv::Error::SizeMismatch(format!(
                    "the calibration is for {}x{} images, the views are {}x{}",
                    rig.size.0, rig.size.1, size.0, size.1
                )));
            }
            Ok(pipelines::Rectify {
                rect: gpucv::geometry::stereo_rectify(&rig)?,
                rig,
            })
        });
        match made {
            Ok(r) => {
                // Depth from the rectified focal length and baseline: Z = f B / d.
                self.params.stereo_fb = (r.rect.p2[0][3].abs() as f32).max(1e-6);
                self.rectify = Some(r);
            }
            Err(e) => self.errors.push(format!("calibration: {e}")),
        }
    }

    /// The second view the pipeline takes: the right view, or the next frame.
    fn second(&self) -> Option<&Frame> {
        match self.kind {
            SourceKind::Single => None,
            SourceKind::StereoPair => self.frames.get(1),
            SourceKind::Sequence => self
                .frames
                .get((self.current + 1) % self.frames.len())
                .filter(|_| self.frames.len() > 1),
        }
    }

    /// Runs the pipeline if anything changed since the last run, and shows the result.
    pub fn process(&mut self) {
        let Some(gpu) = self.gpu.clone() else { return };
        if self.frames.is_empty() {
            return;
        }
        let key = (self.pipeline, self.params, self.current, self.stage);
        if self.ran == Some(key) {
            return;
        }
        let rerun = self
            .ran
            .is_none_or(|r| (r.0, r.1, r.2) != (key.0, key.1, key.2));
        self.ran = Some(key);
        if rerun {
            let a = &self.frames[self.current];
            let result = pipelines::run(
                &gpu,
                self.pipeline,
                &self.params,
                a,
                self.second(),
                self.rectify.as_ref(),
            );
            match result {
                Ok(out) => {
                    if self.stage >= out.stages.len() {
                        self.stage = 0;
                    }
                    self.output = Some(out);
                }
                Err(e) => {
                    self.errors.push(format!("{}: {e}", self.pipeline.name()));
                    self.output = None;
                }
            }
            if self.pipeline == Pipeline::Tracks {
                // The tracker's LK and corner search are the pipeline's GPU work: its own
                // submissions, timed and added to the frame's.
                let start = Instant::now();
                self.track(&gpu);
                let wall = start.elapsed().as_secs_f64() * 1e3;
                if let (Some(out), Some(t)) = (&mut self.output, &self.tracker) {
                    out.wall_ms += wall;
                    out.timings
                        .extend(t.last_timings().iter().map(|o| (o.label.clone(), o.gpu_ms)));
                }
            }
            if let Some(out) = &self.output {
                push(&mut self.gpu_history, out.shown_ms().0);
            }
        }
        self.present();
    }

    /// Carries the sparse tracks to the current frame (restarting when the sequence loops).
    fn track(&mut self, gpu: &Gpu) {
        let restart = match self.tracked_frame {
            Some(f) => self.current != f + 1,
            None => true,
        };
        if restart {
            self.tracker = Some(gpucv::flow::Tracker::new(pipelines::tracker_params(
                &self.params,
            )));
        }
        let frame = self.frames[self.current].gray.clone();
        if let Some(t) = &mut self.tracker {
            if let Err(e) = t.step(gpu, frame) {
                self.errors.push(format!("tracks: {e}"));
            }
        }
        self.tracked_frame = Some(self.current);
    }

    fn present(&mut self) {
        let (Some(render), Some(presenter)) = (&self.render, &self.presenter) else {
            return;
        };
        if let Some(f) = self.frames.get(self.current) {
            presenter.show(render, &mut self.input_tex, Shown::Rgba(&f.rgba, 1.0, 0.0));
        }
        if let Some(stage) = self.output.as_ref().and_then(|o| o.stages.get(self.stage)) {
            let shown = match &stage.image {
                StageImage::Gray { img, scale, offset } => Shown::Gray(img, *scale, *offset),
                StageImage::Rgba { img, scale } => Shown::Rgba(img, *scale, 0.0),
                StageImage::Rgba8(img) => Shown::Rgba8(img),
            };
            presenter.show(render, &mut self.output_tex, shown);
        }
    }

    /// A number that changes with the shown output: sum of v (v + w_i) over the current stage's
    /// displayed values v (0..255 after its mapping) with position weights w_i (read back; for
    /// tests). Not a plain sum, so that changes which keep the mean (a blur, a hybrid image's
    /// sigma) still show.
    /// The engine's context, once the window has a device.
    pub fn gpu(&self) -> Option<&Gpu> {
        self.gpu.as_deref()
    }

    pub fn output_sum(&self) -> Option<f64> {
        let gpu = self.gpu.as_ref()?;
        let stage = self.output.as_ref()?.stages.get(self.stage)?;
        let shown = |v: f32| f64::from(v.clamp(0.0, 255.0));
        let weighted = |vals: Vec<f64>| -> f64 {
            vals.iter()
                .enumerate()
                .map(|(i, v)| v * (v + (i % 13) as f64 + 1.0))
                .sum()
        };
        let sum = match &stage.image {
            StageImage::Gray { img, scale, offset } => img
                .download(gpu)
                .ok()?
                .iter()
                .map(|&v| {
                    if v.is_finite() {
                        shown(v * scale + offset)
                    } else {
                        0.0
                    }
                })
                .collect(),
            StageImage::Rgba { img, scale } => img
                .download(gpu)
                .ok()?
                .iter()
                .flat_map(|p| p[..3].to_vec())
                .map(|v| shown(v * scale))
                .collect(),
            StageImage::Rgba8(img) => img
                .download(gpu)
                .ok()?
                .iter()
                .flat_map(|p| p[..3].to_vec())
                .map(f64::from)
                .collect(),
        };
        Some(weighted(sum))
    }

    /// The live tracks (for tests and the overlay).
    pub fn tracks(&self) -> usize {
        self.tracker.as_ref().map_or(0, |t| t.active().count())
    }

    fn advance(&mut self) {
        if self.kind != SourceKind::Sequence || self.frames.len() < 2 {
            return;
        }
        self.current = (self.current + 1) % self.frames.len();
    }

    /// Saves the shown stage (PNG or PFM by extension; .flo for flow stages) and the
    /// parameters next to it (same name, .json).
    pub fn save(&mut self, path: &Path) -> Result<(), String> {
        let gpu = self.gpu.as_ref().ok_or("no GPU")?;
        let stage = self
            .output
            .as_ref()
            .and_then(|o| o.stages.get(self.stage))
            .ok_or("nothing to save yet")?;
        let is_flo = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("flo"));
        if is_flo {
            let Values::Rgba(flow) = &stage.values else {
                return Err("only flow stages save as .flo".into());
            };
            let f: Vec<[f32; 2]> = flow
                .download(gpu)
                .map_err(|e| e.to_string())?
                .iter()
                .map(|p| [p[0], p[1]])
                .collect();
            gpucv::flow::write_flo(path, flow.width(), flow.height(), &f)
                .map_err(|e| e.to_string())?;
        } else {
            let pfm = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("pfm"));
            let host = match (&stage.values, &stage.image) {
                (Values::Gray(v), _) if pfm => HostImage::Gray {
                    width: v.width(),
                    height: v.height(),
                    data: v.download(gpu).map_err(|e| e.to_string())?,
                },
                (_, StageImage::Gray { img, scale, offset }) => HostImage::Gray {
                    width: img.width(),
                    height: img.height(),
                    data: img
                        .download(gpu)
                        .map_err(|e| e.to_string())?
                        .iter()
                        .map(|v| {
                            if v.is_finite() {
                                v * scale + offset
                            } else {
                                0.0
                            }
                        })
                        .collect(),
                },
                (_, StageImage::Rgba { img, scale }) => HostImage::Rgba {
                    width: img.width(),
                    height: img.height(),
                    data: img
                        .download(gpu)
                        .map_err(|e| e.to_string())?
                        .iter()
                        .map(|p| [p[0] * scale, p[1] * scale, p[2] * scale, 255.0])
                        .collect(),
                },
                (_, StageImage::Rgba8(img)) => HostImage::Rgba {
                    width: img.width(),
                    height: img.height(),
                    data: img
                        .download(gpu)
                        .map_err(|e| e.to_string())?
                        .iter()
                        .map(|p| p.map(f32::from))
                        .collect(),
                },
            };
            gpucv::io::write_image(path, &host).map_err(|e| e.to_string())?;
        }
        let json = serde_json::json!({
            "pipeline": self.pipeline.name(),
            "stage": stage.name,
            "input": self.frames.get(self.current).map_or("", |f| f.name.as_str()),
            "params": self.params.to_json(),
        });
        let json = serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n";
        gpucv::io::write_atomic(&path.with_extension("json"), json.as_bytes())
            .map_err(|e| e.to_string())
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading("Input");
        ui.horizontal_wrapped(|ui| {
            for (k, (name, ..)) in SAMPLES.iter().enumerate() {
                if ui.button(*name).clicked() {
                    self.open_sample(k);
                }
            }
        });
        if ui.button("Open files…").clicked() {
            let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
            self.browser = Some(Browser::open(dir));
        }
        if let Some(f) = self.frames.get(self.current) {
            let (w, h) = f.size();
            ui.label(format!(
                "{} ({w}x{h}), {:?}, {} view(s)",
                f.name,
                self.kind,
                self.frames.len()
            ));
        }
        if self.kind == SourceKind::Sequence {
            ui.horizontal(|ui| {
                if ui
                    .button(if self.playing { "Pause" } else { "Play" })
                    .clicked()
                {
                    self.playing = !self.playing;
                    self.last_advance = Instant::now();
                }
                if ui.button("Step").clicked() {
                    self.advance();
                }
                ui.label(format!("frame {}/{}", self.current + 1, self.frames.len()));
            });
            ui.add(egui::Slider::new(&mut self.fps, 0.5..=60.0).text("fps"));
        }
        ui.separator();
        ui.heading("Pipeline");
        for p in Pipeline::ALL {
            let enabled = !p.needs_two() || self.frames.len() >= 2;
            ui.add_enabled_ui(enabled, |ui| {
                if ui.selectable_label(self.pipeline == p, p.name()).clicked() {
                    self.pipeline = p;
                    self.stage = 0;
                }
            });
        }
        ui.separator();
        ui.heading("Parameters");
        let p = &mut self.params;
        match self.pipeline {
            Pipeline::Blur => {
                ui.add(egui::Slider::new(&mut p.blur_sigma, 0.3..=3.7).text("sigma"));
            }
            Pipeline::Median => {
                ui.horizontal(|ui| {
                    ui.radio_value(&mut p.median_ksize, 3, "3x3");
                    ui.radio_value(&mut p.median_ksize, 5, "5x5");
                });
            }
            Pipeline::Bilateral => {
                ui.add(egui::Slider::new(&mut p.bilateral_d, 3..=9).text("diameter"));
                ui.add(
                    egui::Slider::new(&mut p.bilateral_sigma_color, 1.0..=100.0)
                        .text("sigma colour"),
                );
                ui.add(
                    egui::Slider::new(&mut p.bilateral_sigma_space, 0.5..=10.0).text("sigma space"),
                );
            }
            Pipeline::Spectrum => {
                ui.add(egui::Slider::new(&mut p.spectrum_gain, 1.0..=60.0).text("gain"));
            }
            Pipeline::Hybrid => {
                ui.add(egui::Slider::new(&mut p.hybrid_low, 1.0..=20.0).text("low-pass sigma"));
                ui.add(egui::Slider::new(&mut p.hybrid_high, 1.0..=20.0).text("high-pass sigma"));
            }
            Pipeline::Pyramid => {
                ui.add(egui::Slider::new(&mut p.pyramid_level, 1..=5).text("levels"));
            }
            Pipeline::Sobel => {
                ui.add(egui::Slider::new(&mut p.sobel_gain, 0.1..=8.0).text("display gain"));
            }
            Pipeline::Canny => {
                ui.add(egui::Slider::new(&mut p.canny_low, 0.0..=500.0).text("low threshold"));
                ui.add(egui::Slider::new(&mut p.canny_high, 0.0..=500.0).text("high threshold"));
                ui.checkbox(&mut p.canny_l2, "L2 gradient");
            }
            Pipeline::Match => {
                ui.add(egui::Slider::new(&mut p.match_size, 8..=96).text("template side"));
            }
            Pipeline::Stereo => {
                ui.add(
                    egui::Slider::new(&mut p.stereo_disparities, 16..=256)
                        .step_by(16.0)
                        .text("disparities"),
                );
                ui.add(egui::Slider::new(&mut p.stereo_p1, 1..=50).text("P1"));
                ui.add(egui::Slider::new(&mut p.stereo_p2, 10..=400).text("P2"));
                ui.checkbox(&mut p.stereo_sparse, "sparse (holes left invalid)");
                ui.add(
                    egui::Slider::new(&mut p.stereo_fb, 1.0..=100000.0)
                        .logarithmic(true)
                        .text("focal x baseline"),
                );
            }
            Pipeline::Tracks => {
                ui.add(egui::Slider::new(&mut p.tracks_max, 10..=1000).text("tracks"));
            }
            Pipeline::DenseFlow => {
                ui.checkbox(&mut p.flow_dis, "dense inverse search (else Lucas-Kanade)");
                if p.flow_dis {
                    ui.add(
                        egui::Slider::new(&mut p.flow_preset, 0..=2)
                            .text("preset (ultrafast, fast, medium)"),
                    );
                } else {
                    ui.add(egui::Slider::new(&mut p.flow_levels, 0..=5).text("levels"));
                    ui.add(egui::Slider::new(&mut p.flow_win, 3..=31).text("window"));
                    ui.add(egui::Slider::new(&mut p.flow_iters, 1..=30).text("iterations"));
                }
                ui.add(
                    egui::Slider::new(&mut p.flow_max_radius, 0.5..=30.0).text("colour scale (px)"),
                );
            }
            Pipeline::Stitch => {
                ui.horizontal(|ui| {
                    ui.radio_value(&mut p.stitch_warp, 0, "plane");
                    ui.radio_value(&mut p.stitch_warp, 1, "cylinder");
                    ui.radio_value(&mut p.stitch_warp, 2, "sphere");
                });
                ui.checkbox(&mut p.stitch_multiband, "multi-band blend (else feather)");
                ui.checkbox(&mut p.stitch_exposure, "exposure compensation");
            }
        }
        if let Some(out) = &self.output {
            if out.stages.len() > 1 {
                ui.separator();
                ui.heading("Stages");
                for (k, s) in out.stages.iter().enumerate() {
                    if ui.selectable_label(self.stage == k, s.name).clicked() {
                        self.stage = k;
                    }
                }
            }
        }
        ui.separator();
        ui.heading("Save");
        let label = ui.label("File (.png, .pfm, or .flo for flow)");
        ui.text_edit_singleline(&mut self.save_path)
            .labelled_by(label.id);
        if ui.button("Save output and parameters").clicked() {
            let path = PathBuf::from(&self.save_path);
            match self.save(&path) {
                Ok(()) => self.readout = format!("saved {}", path.display()),
                Err(e) => self.errors.push(format!("save: {e}")),
            }
        }
    }

    fn timings(&self, ui: &mut egui::Ui) {
        if let Some(out) = &self.output {
            let (total, kind) = out.shown_ms();
            ui.label(format!(
                "{kind} {total:.1} ms, frame {:.1} ms",
                self.frame_history.back().copied().unwrap_or(0.0)
            ));
            if let Some(note) = self.gpu.as_ref().and_then(|g| g.timestamp_note()) {
                ui.label(note);
            }
            let mut by_op: Vec<(String, f64)> = Vec::new();
            for (l, ms) in &out.timings {
                match by_op.iter_mut().find(|(n, _)| n == l) {
                    Some(e) => e.1 += ms,
                    None => by_op.push((l.clone(), *ms)),
                }
            }
            for (l, ms) in by_op {
                ui.label(format!("  {l}: {ms:.2} ms"));
            }
        }
        let gpu: Vec<[f64; 2]> = self
            .gpu_history
            .iter()
            .enumerate()
            .map(|(i, v)| [i as f64, *v])
            .collect();
        let frame: Vec<[f64; 2]> = self
            .frame_history
            .iter()
            .enumerate()
            .map(|(i, v)| [i as f64, *v])
            .collect();
        egui_plot::Plot::new("timings")
            .height(110.0)
            .legend(egui_plot::Legend::default())
            .show(ui, |plot| {
                plot.line(egui_plot::Line::new("GPU ms per run", gpu));
                plot.line(egui_plot::Line::new("frame ms", frame));
            });
    }

    /// One pane: the texture in the shared view, with drag to pan, scroll to zoom, and the
    /// hovered pixel. Returns the hovered pixel.
    fn pane(
        &mut self,
        ui: &mut egui::Ui,
        tex: Option<(egui::TextureId, (u32, u32))>,
        size: Vec2,
    ) -> Option<(u32, u32)> {
        let (rect, resp) = ui.allocate_exact_size(size, Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::from_gray(20));
        let (id, (w, h)) = tex?;
        let fit = (rect.width() / w as f32).min(rect.height() / h as f32);
        let scale = fit * self.view.zoom;
        let img_size = Vec2::new(w as f32, h as f32) * scale;
        let origin = rect.center() - self.view.center * img_size;
        let img_rect = Rect::from_min_size(origin, img_size);
        painter.image(
            id,
            img_rect,
            Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        if resp.dragged() {
            self.view.center -= resp.drag_delta() / img_size;
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                if let Some(pos) = resp.hover_pos() {
                    let before = (pos - origin) / img_size;
                    self.view.zoom = (self.view.zoom * (scroll * 0.003).exp()).clamp(0.1, 64.0);
                    let new_size = Vec2::new(w as f32, h as f32) * fit * self.view.zoom;
                    // Keep the point under the cursor in place.
                    self.view.center = before - (pos - rect.center()) / new_size;
                }
            }
        }
        if resp.double_clicked() {
            self.view = View::default();
        }
        let pos = resp.hover_pos()?;
        let uv = (pos - origin) / img_size;
        if uv.x < 0.0 || uv.y < 0.0 || uv.x >= 1.0 || uv.y >= 1.0 {
            return None;
        }
        Some(((uv.x * w as f32) as u32, (uv.y * h as f32) as u32))
    }

    fn overlay_tracks(&self, ui: &egui::Ui, rect: Rect) {
        let (Some(t), Some(tex)) = (&self.tracker, &self.output_tex) else {
            return;
        };
        let (w, h) = tex.size;
        let fit = (rect.width() / w as f32).min(rect.height() / h as f32);
        let img_size = Vec2::new(w as f32, h as f32) * fit * self.view.zoom;
        let origin = rect.center() - self.view.center * img_size;
        let to_screen = |x: f32, y: f32| {
            origin + Vec2::new((x + 0.5) / w as f32, (y + 0.5) / h as f32) * img_size
        };
        let painter = ui.painter_at(rect);
        for tr in t.active() {
            let hue = (tr.id.wrapping_mul(2654435761) % 360) as f32 / 360.0;
            let colour: Color32 = egui::ecolor::Hsva::new(hue, 0.9, 1.0, 1.0).into();
            let pts: Vec<egui::Pos2> = tr
                .points
                .iter()
                .rev()
                .take(10)
                .map(|p| to_screen(p.1, p.2))
                .collect();
            if pts.len() > 1 {
                painter.add(egui::Shape::line(
                    pts.clone(),
                    egui::Stroke::new(1.5, colour),
                ));
            }
            if let Some(p) = pts.first() {
                painter.circle_filled(*p, 2.5, colour);
            }
        }
    }

    fn read_output(&self, x: u32, y: u32) -> Option<String> {
        let gpu = self.gpu.as_ref()?;
        let stage = self.output.as_ref()?.stages.get(self.stage)?;
        Some(match (&stage.values, stage.meaning) {
            (Values::Gray(img), m) => {
                let v = read_pixel_gray(gpu, img, x, y)?;
                match m {
                    Meaning::Disparity { fb } if v.is_finite() && v > 0.0 => {
                        format!("disparity {v:.2} px, depth {:.3}", fb / v)
                    }
                    Meaning::Disparity { .. } => "disparity: invalid".into(),
                    Meaning::EdgeStrength => format!("edge strength {v:.2}"),
                    Meaning::Score => format!("score {v:.4}"),
                    _ => format!("value {v:.3}"),
                }
            }
            (Values::Rgba(img), Meaning::Flow { confidence }) => {
                let v = read_pixel_rgba(gpu, img, x, y)?;
                if confidence {
                    format!("flow ({:.3}, {:.3}) px, confidence {:.3}", v[0], v[1], v[2])
                } else {
                    format!("flow ({:.3}, {:.3}) px", v[0], v[1])
                }
            }
            (Values::Rgba(img), _) => {
                let v = read_pixel_rgba(gpu, img, x, y)?;
                format!("RGB ({:.1}, {:.1}, {:.1})", v[0], v[1], v[2])
            }
        })
    }

    fn browser_window(&mut self, ctx: &egui::Context) {
        let Some(b) = &mut self.browser else { return };
        let mut open = true;
        let mut go: Option<PathBuf> = None;
        let mut load = false;
        egui::Window::new("Open").open(&mut open).show(ctx, |ui| {
            ui.label(b.dir.display().to_string());
            if ui.button("..").clicked() {
                if let Some(p) = b.dir.parent() {
                    go = Some(p.to_path_buf());
                }
            }
            egui::ScrollArea::vertical()
                .max_height(300.0)
                .show(ui, |ui| {
                    for (name, is_dir) in &b.entries {
                        let path = b.dir.join(name);
                        if *is_dir {
                            if ui.button(format!("{name}/")).clicked() {
                                go = Some(path);
                            }
                        } else if is_image(&path) {
                            let mut on = b.chosen.contains(&path);
                            if ui.checkbox(&mut on, name).changed() {
                                if on {
                                    b.chosen.push(path);
                                } else {
                                    b.chosen.retain(|c| c != &path);
                                }
                            }
                        }
                    }
                });
            ui.checkbox(&mut b.stereo, "two files are a stereo pair (left, right)");
            ui.horizontal(|ui| {
                if ui.button("Open the chosen files").clicked() && !b.chosen.is_empty() {
                    load = true;
                }
                if ui.button("Open this folder as a sequence").clicked() {
                    b.chosen = vec![b.dir.clone()];
                    load = true;
                }
            });
        });
        if let Some(d) = go {
            *b = Browser::open(d);
        }
        if load {
            let (files, stereo) = (b.chosen.clone(), b.stereo);
            self.browser = None;
            self.open_paths(&files, stereo);
        } else if !open {
            self.browser = None;
        }
    }
}

impl ViewerApp {
    /// One frame of the frame-rate benchmark: the current pipeline re-runs every frame; after
    /// `frames` frames the next one starts; at the end the table is printed and the window closes.
    fn bench_step(&mut self, ctx: &egui::Context) {
        let Some(b) = &mut self.bench else { return };
        let allowed: Vec<Pipeline> = Pipeline::ALL
            .into_iter()
            .filter(|p| !p.needs_two() || self.frames.len() >= 2)
            .collect();
        if b.index >= allowed.len() {
            return;
        }
        if b.count == 0 {
            self.pipeline = allowed[b.index];
            self.stage = 0;
            b.start = Instant::now();
            b.gpu_ms = 0.0;
        } else if let Some(out) = &self.output {
            b.gpu_ms += out.shown_ms().0;
        }
        b.count += 1;
        if b.count > b.frames {
            // The first frame (pipeline switch, shader compilation) is not counted.
            let secs = b.start.elapsed().as_secs_f64();
            let n = (b.frames - 1) as f64;
            b.rows.push((allowed[b.index], n / secs, b.gpu_ms / n));
            b.index += 1;
            b.count = 0;
            if b.index >= allowed.len() {
                let (w, h) = self.frames.first().map_or((0, 0), |f| f.size());
                println!(
                    "gpucv-viewer frame rate at {w}x{h} ({} frames per pipeline)",
                    b.frames - 1
                );
                let timed = self.gpu.as_ref().is_some_and(|g| g.has_timestamps());
                let head = if timed { "GPU ms/run" } else { "wall ms/run" };
                println!("{:<20} {:>8} {:>12}", "pipeline", "fps", head);
                for (p, fps, ms) in &b.rows {
                    println!("{:<20} {:>8.1} {:>12.1}", p.name(), fps, ms);
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                return;
            }
        }
        if b.count == 1 {
            b.start = Instant::now();
        }
        // Re-run on the next frame, as a playing sequence does.
        self.ran = None;
        ctx.request_repaint();
    }
}

fn push(h: &mut VecDeque<f64>, v: f64) {
    if h.len() >= 200 {
        h.pop_front();
    }
    h.push_back(v);
}

fn is_image(p: &Path) -> bool {
    p.extension().is_some_and(|e| {
        let e = e.to_string_lossy().to_ascii_lowercase();
        matches!(
            e.as_str(),
            "png"
                | "jpg"
                | "jpeg"
                | "tif"
                | "tiff"
                | "pfm"
                | "pgm"
                | "ppm"
                | "pnm"
                | "pbm"
                | "pam"
                | "bmp"
                | "webp"
        )
    })
}

fn upload(gpu: &Gpu, name: String, h: &HostImage, depth: Depth) -> gpucv::Result<Frame> {
    let (w, hh) = h.size();
    let rgba: Vec<[f32; 4]> = match h {
        HostImage::Gray { data, .. } => data.iter().map(|&v| [v, v, v, 255.0]).collect(),
        HostImage::Rgba { data, .. } => data.clone(),
    };
    let rgba = GpuImage::<Rgba>::from_slice(gpu, w, hh, &rgba)?;
    // As cv2.cvtColor(COLOR_RGB2GRAY): OpenCV's fixed-point integers for 8-bit files.
    let gray_host = h.gray_values(depth, Luma::Rec601);
    let gray = GpuImage::<Gray>::from_slice(gpu, w, hh, &gray_host)?;
    Ok(Frame {
        name,
        rgba,
        gray,
        gray_host,
    })
}

/// Reads one pixel back (the value under the cursor): a 4- or 16-byte copy.
fn read_bytes(gpu: &Gpu, buffer: &wgpu::Buffer, offset: u64, len: u64) -> Option<Vec<u8>> {
    let device = gpu.device();
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("viewer readout"),
        size: len,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, len);
    gpu.queue().submit([enc.finish()]);
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely()).ok()?;
    let data = slice.get_mapped_range().ok()?.to_vec();
    Some(data)
}

fn read_pixel_gray(gpu: &Gpu, img: &GpuImage<Gray>, x: u32, y: u32) -> Option<f32> {
    let i = u64::from(y) * u64::from(img.width()) + u64::from(x);
    let b = read_bytes(gpu, img.buffer(), i * 4, 4)?;
    Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

fn read_pixel_rgba(gpu: &Gpu, img: &GpuImage<Rgba>, x: u32, y: u32) -> Option<[f32; 4]> {
    let i = u64::from(y) * u64::from(img.width()) + u64::from(x);
    let b = read_bytes(gpu, img.buffer(), i * 16, 16)?;
    Some(std::array::from_fn(|k| {
        f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]])
    }))
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = Instant::now();
        push(
            &mut self.frame_history,
            now.duration_since(self.last_frame).as_secs_f64() * 1e3,
        );
        self.last_frame = now;
        // Dropped files open as the new input.
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if !dropped.is_empty() {
            self.open_paths(&dropped, dropped.len() == 2);
        }
        if self.playing && self.kind == SourceKind::Sequence {
            let period = Duration::from_secs_f32(1.0 / self.fps.max(0.1));
            if now.duration_since(self.last_advance) >= period {
                self.advance();
                self.last_advance = now;
            }
            ctx.request_repaint_after(period);
        }
        self.process();
        egui::Panel::left("controls")
            .default_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.checkbox(&mut self.show_timings, "GPU timings");
            if self.show_timings {
                self.timings(ui);
            }
            ui.label(&self.readout);
            let mut clear = false;
            for e in self.errors.iter().rev().take(3) {
                ui.colored_label(Color32::from_rgb(255, 120, 100), e);
            }
            if !self.errors.is_empty() && ui.small_button("clear messages").clicked() {
                clear = true;
            }
            if clear {
                self.errors.clear();
            }
        });
        egui::CentralPanel::default().show(ui, |ui| {
            let avail = ui.available_size();
            let size = Vec2::new((avail.x - 8.0) / 2.0, avail.y);
            let input = self.input_tex.as_ref().map(|t| (t.id, t.size));
            let output = self
                .output_tex
                .as_ref()
                .filter(|_| self.output.is_some())
                .map(|t| (t.id, t.size));
            ui.horizontal(|ui| {
                let hover_in = self.pane(ui, input, size);
                let out_rect = Rect::from_min_size(ui.cursor().min, size);
                let hover_out = self.pane(ui, output, size);
                if self.pipeline == Pipeline::Tracks {
                    self.overlay_tracks(ui, out_rect);
                }
                if let Some((x, y)) = hover_in {
                    if let Some(f) = self.frames.get(self.current) {
                        let v = f.gray_host[(y * f.size().0 + x) as usize];
                        self.readout = format!("input ({x}, {y}): intensity {v:.1}");
                    }
                } else if let Some((x, y)) = hover_out {
                    if let Some(s) = self.read_output(x, y) {
                        self.readout = format!("output ({x}, {y}): {s}");
                    }
                }
            });
        });
        self.browser_window(&ctx);
        self.frames_drawn += 1;
        self.bench_step(&ctx);
        if self.quit_after.is_some_and(|n| self.frames_drawn == n) {
            // Smoke-test mode: report, and fail if anything went wrong.
            println!(
                "gpucv-viewer: {} frames drawn, pipeline {}, output {}",
                self.frames_drawn,
                self.pipeline.name(),
                if self.output.is_some() {
                    "shown"
                } else {
                    "missing"
                }
            );
            if !self.errors.is_empty() || self.output.is_none() {
                for e in &self.errors {
                    eprintln!("gpucv-viewer: {e}");
                }
                std::process::exit(1);
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if self.quit_after.is_some() {
            ctx.request_repaint();
        }
    }
}
