//! Each stage's least GPU time over separate submissions, and the least total, for one
//! workload: DIS at 1024x436 on the bench pattern (`gpucv bench --suite flow`'s frames, the
//! second moved by (1.5, 0.75) px), or Canny 50/150 (L2) at 1920x1080 on `gpucv bench`'s
//! pattern. Minima of separate runs are steadier than medians on a noisy machine, so this is
//! the tool for A/B comparisons of one kernel change (build each binary, alternate them).
//!
//!     cargo run --release --example stages -- dis [RUNS] [ultrafast|fast|medium]
//!     cargo run --release --example stages -- canny [RUNS]
//!     cargo run --release --example stages -- sift [RUNS]
//!     cargo run --release --example stages -- orb [RUNS]
//!
//! SIFT and ORB run on `gpucv bench`'s 1080p scene (`bench::sift_scene`), a detection (its
//! submissions and read-backs) a run; their check is the number of keypoints.
//!
//! The last column says what the result is (DIS: the flow's mean |error| against the true
//! motion; Canny: the edge pixels counted), which changes only when the result does.

use std::collections::BTreeMap;

use gpucv::edges::Canny;
use gpucv::features::{Orb, Sift};
use gpucv::flow::DisPreset;
use gpucv::{Gpu, GpuImage, Gray, OpTiming, Recorder, Result, Rgba};

/// What a run leaves to read back for the check.
enum Output {
    Edges(GpuImage<Gray>),
    Flow(GpuImage<Rgba>),
}

/// One run of the workload recorded into `rec`.
type Record<'a> = Box<dyn Fn(&mut Recorder<'_>) -> Result<Output> + 'a>;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let workload = args.get(1).map_or("dis", String::as_str);
    let runs: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(8);
    let gpu = Gpu::new()?;
    if workload == "sift" || workload == "orb" {
        return feature_stages(&gpu, workload, runs);
    }
    let (w, h, check_name): (u32, u32, &str);
    let record: Record<'_>;
    match workload {
        "canny" => {
            (w, h, check_name) = (1920, 1080, "edge pixels");
            let n = u64::from(w * h);
            // src/bench.rs's grey pattern.
            let gray: Vec<f32> = (0..n)
                .map(|i| {
                    let (x, y) = ((i % u64::from(w)) as f32, (i / u64::from(w)) as f32);
                    127.5
                        + 60.0 * (x * 0.05).sin() * (y * 0.031).cos()
                        + ((i * 2654435761) % 61) as f32
                })
                .collect();
            let g = GpuImage::<Gray>::from_slice(&gpu, w, h, &gray)?;
            let params = Canny::new(50.0, 150.0).l2(true);
            record = Box::new(move |rec| rec.canny(&g, &params).map(Output::Edges));
        }
        _ => {
            (w, h, check_name) = (1024, 436, "mean |error| px");
            let preset = match args.get(3).map(String::as_str) {
                Some("ultrafast") => DisPreset::UltraFast,
                Some("fast") => DisPreset::Fast,
                _ => DisPreset::Medium,
            };
            let pattern = |x: f32, y: f32| -> f32 {
                127.5
                    + 60.0 * (x * 0.05).sin() * (y * 0.031).cos()
                    + 30.0 * (x * 0.21 + y * 0.17).sin()
            };
            let n = (w * h) as usize;
            let at = |i: usize, dx: f32, dy: f32| {
                pattern((i % w as usize) as f32 - dx, (i / w as usize) as f32 - dy)
            };
            let a: Vec<f32> = (0..n).map(|i| at(i, 0.0, 0.0)).collect();
            let b: Vec<f32> = (0..n).map(|i| at(i, 1.5, 0.75)).collect();
            let ga = GpuImage::<Gray>::from_slice(&gpu, w, h, &a)?;
            let gb = GpuImage::<Gray>::from_slice(&gpu, w, h, &b)?;
            let params = preset.params();
            record = Box::new(move |rec| rec.dis_flow(&ga, &gb, &params).map(Output::Flow));
        }
    }
    // The first run compiles the pipelines; its result gives the check.
    let mut rec = gpu.recorder();
    let out = record(&mut rec)?;
    rec.submit()?;
    let checked = match out {
        Output::Edges(e) => e.download(&gpu)?.iter().filter(|&&v| v != 0.0).count() as f64,
        Output::Flow(f) => {
            let v = f.download(&gpu)?;
            v.iter()
                .map(|f| f64::from((f[0] - 1.5).abs() + (f[1] - 0.75).abs()))
                .sum::<f64>()
                / v.len() as f64
        }
    };
    let mut least = Least::default();
    for _ in 0..runs {
        let mut rec = gpu.recorder();
        record(&mut rec)?;
        least.add(&rec.submit()?.ops);
    }
    if least.order.is_empty() {
        println!("this adapter records no timestamps");
        return Ok(());
    }
    least.print(&gpu, workload, (w, h));
    println!(" | {check_name} {checked:.5}");
    Ok(())
}

/// Least time of each stage and least total of `runs` SIFT or ORB detections at 1080p.
fn feature_stages(gpu: &Gpu, workload: &str, runs: usize) -> Result<()> {
    let (w, h) = (1920, 1080);
    let img = GpuImage::<Gray>::from_slice(gpu, w, h, &gpucv::bench::sift_scene(w, h)?)?;
    let detect = |ops: &mut Vec<OpTiming>| -> Result<usize> {
        Ok(if workload == "sift" {
            gpu.sift_timed(&img, &Sift::default(), ops)?.keypoints.len()
        } else {
            gpu.orb_timed(&img, &Orb::default(), None, ops)?
                .keypoints
                .len()
        })
    };
    let keypoints = detect(&mut Vec::new())?;
    let mut least = Least::default();
    for _ in 0..runs {
        let mut ops = Vec::new();
        detect(&mut ops)?;
        least.add(&ops);
    }
    least.print(gpu, workload, (w, h));
    println!(" | keypoints {keypoints}");
    Ok(())
}

/// Each stage's least time over runs (the stages in their first order) and the least total.
struct Least {
    order: Vec<String>,
    least: BTreeMap<String, f64>,
    total: f64,
}

impl Default for Least {
    fn default() -> Self {
        Least {
            order: Vec::new(),
            least: BTreeMap::new(),
            total: f64::MAX,
        }
    }
}

impl Least {
    /// One run's operations, summed by label.
    fn add(&mut self, ops: &[OpTiming]) {
        let mut sums: BTreeMap<String, f64> = BTreeMap::new();
        for op in ops {
            if !self.order.contains(&op.label) {
                self.order.push(op.label.clone());
            }
            *sums.entry(op.label.clone()).or_default() += op.gpu_ms;
        }
        self.total = self.total.min(sums.values().sum());
        for (label, ms) in sums {
            let e = self.least.entry(label).or_insert(f64::MAX);
            *e = e.min(ms);
        }
    }

    /// The line's start: adapter, workload, least total and each stage (the caller ends it).
    fn print(&self, gpu: &Gpu, workload: &str, (w, h): (u32, u32)) {
        print!(
            "{} {workload} {w}x{h}: least total {:.2} ms |",
            gpu.adapter_name(),
            self.total
        );
        for label in &self.order {
            print!(" {label} {:.2}", self.least[label]);
        }
    }
}
