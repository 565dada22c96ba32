//! DIS at 1024x436 on the bench pattern (`gpucv bench --suite flow`'s frames, the second
//! moved by (1.5, 0.75) px): each stage's least GPU time over separate submissions, and the
//! least total. Minima of separate runs are steadier than medians on a noisy machine, so this
//! is the tool for A/B comparisons of one kernel change (build each binary, alternate them).
//!
//!     cargo run --release --example dis_stages -- [RUNS] [ultrafast|fast|medium]
//!
//! The last column is the flow's mean |error| against the true motion, which changes only
//! when the result does.

use std::collections::BTreeMap;

use gpucv::flow::DisPreset;
use gpucv::{Gpu, GpuImage, Gray, Result};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(8);
    let preset = match args.get(2).map(String::as_str) {
        Some("ultrafast") => DisPreset::UltraFast,
        Some("fast") => DisPreset::Fast,
        _ => DisPreset::Medium,
    };
    let (w, h) = (1024u32, 436u32);
    let pattern = |x: f32, y: f32| -> f32 {
        127.5 + 60.0 * (x * 0.05).sin() * (y * 0.031).cos() + 30.0 * (x * 0.21 + y * 0.17).sin()
    };
    let n = (w * h) as usize;
    let at = |i: usize, dx: f32, dy: f32| {
        pattern((i % w as usize) as f32 - dx, (i / w as usize) as f32 - dy)
    };
    let a: Vec<f32> = (0..n).map(|i| at(i, 0.0, 0.0)).collect();
    let b: Vec<f32> = (0..n).map(|i| at(i, 1.5, 0.75)).collect();
    let gpu = Gpu::new()?;
    let ga = GpuImage::<Gray>::from_slice(&gpu, w, h, &a)?;
    let gb = GpuImage::<Gray>::from_slice(&gpu, w, h, &b)?;
    let params = preset.params();
    // The first run compiles the pipelines; its flow gives the error.
    let mut rec = gpu.recorder();
    let flow = rec.dis_flow(&ga, &gb, &params)?;
    rec.submit()?;
    let error = flow
        .download(&gpu)?
        .iter()
        .map(|v| f64::from((v[0] - 1.5).abs() + (v[1] - 0.75).abs()))
        .sum::<f64>()
        / n as f64;
    let mut order: Vec<String> = Vec::new();
    let mut least: BTreeMap<String, f64> = BTreeMap::new();
    let mut total = f64::MAX;
    for _ in 0..runs {
        let mut rec = gpu.recorder();
        rec.dis_flow(&ga, &gb, &params)?;
        let report = rec.submit()?;
        let mut sums: BTreeMap<String, f64> = BTreeMap::new();
        for op in &report.ops {
            if !order.contains(&op.label) {
                order.push(op.label.clone());
            }
            *sums.entry(op.label.clone()).or_default() += op.gpu_ms;
        }
        total = total.min(sums.values().sum());
        for (label, ms) in sums {
            let e = least.entry(label).or_insert(f64::MAX);
            *e = e.min(ms);
        }
    }
    if order.is_empty() {
        println!("this adapter records no timestamps");
        return Ok(());
    }
    print!(
        "{} {}x{}: least total {total:.2} ms |",
        gpu.adapter_name(),
        w,
        h
    );
    for label in &order {
        print!(" {label} {:.2}", least[label]);
    }
    println!(" | mean |error| {error:.5} px");
    Ok(())
}
