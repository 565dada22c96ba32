//! The commands about the engine itself rather than an image: `info` (the adapter and what
//! it offers), `demo` (every pipeline on built-in samples) and `bench` (GPU times of every
//! kernel against the adapter's copy bandwidth).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::io;
use gpucv::{Error, Gpu, Result};

use crate::args::parse_size;
use crate::files::resolve_output;

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the results.
    #[arg(short, long, default_value = "gpucv-demo")]
    out: PathBuf,
}

impl DemoArgs {
    pub fn run(self) -> Result<()> {
        demo(&self.out)
    }
}

#[derive(Args)]
pub struct BenchArgs {
    /// Also write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Image size.
    #[arg(long, default_value = "1920x1080", value_parser = parse_size)]
    size: (u32, u32),
    /// Timed runs per kernel (the median is reported).
    #[arg(long, default_value_t = 20)]
    iters: usize,
    /// Which workloads: quick (one per family, under a minute on lavapipe), all, filters
    /// (at --size), fft (2D FFTs from 256x256 to 4096x4096), stereo, flow (corners,
    /// sparse and dense LK at --size), geometry or features (descriptor matching, RANSAC,
    /// SIFT and ORB at 1080p).
    #[arg(long, default_value = "quick", value_parser = parse_suite)]
    suite: gpucv::bench::Suite,
    /// FFT sizes, comma-separated (default: 256x256 to 4096x4096, 1920x1080, 1000x1000).
    #[arg(long, value_delimiter = ',', value_parser = parse_size)]
    fft_sizes: Vec<(u32, u32)>,
    /// Stereo cases WxH:DISPARITIES:PATHS, comma-separated (default:
    /// 1024x440:128:4,1920x1080:256:8).
    #[arg(long, value_delimiter = ',', value_parser = parse_stereo_case)]
    stereo: Vec<(u32, u32, u32, u32)>,
}

impl BenchArgs {
    pub fn run(self) -> Result<()> {
        bench(
            self.json.as_deref(),
            self.size,
            self.iters,
            self.suite,
            &self.fft_sizes,
            &self.stereo,
        )
    }
}

fn parse_suite(s: &str) -> std::result::Result<gpucv::bench::Suite, String> {
    match s {
        "quick" => Ok(gpucv::bench::Suite::Quick),
        "all" => Ok(gpucv::bench::Suite::All),
        "filters" => Ok(gpucv::bench::Suite::Filters),
        "fft" => Ok(gpucv::bench::Suite::Fft),
        "stereo" => Ok(gpucv::bench::Suite::Stereo),
        "flow" => Ok(gpucv::bench::Suite::Flow),
        "geometry" => Ok(gpucv::bench::Suite::Geometry),
        "features" => Ok(gpucv::bench::Suite::Features),
        _ => Err(format!(
            "unknown suite {s:?}: use quick, all, filters, fft, stereo, flow, geometry or features"
        )),
    }
}

fn parse_stereo_case(s: &str) -> std::result::Result<(u32, u32, u32, u32), String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [size, d, p] = parts.as_slice() else {
        return Err(format!(
            "expected WxH:DISPARITIES:PATHS, e.g. 1024x440:128:4, got {s:?}"
        ));
    };
    let (w, h) = parse_size(size)?;
    let d: u32 = d
        .parse()
        .map_err(|_| format!("bad disparity count in {s:?}"))?;
    let p: u32 = p.parse().map_err(|_| format!("bad path count in {s:?}"))?;
    Ok((w, h, d, p))
}

pub fn info() -> Result<()> {
    let gpu = Gpu::new()?;
    if let Some(i) = gpu.adapter_info() {
        println!("adapter:  {}", i.name);
        println!("type:     {:?}", i.device_type);
        println!("backend:  {:?}", i.backend);
        println!("driver:   {} {}", i.driver, i.driver_info);
        if let Some((major, minor)) = gpucv::mesa_version(&i.driver_info) {
            println!("mesa:     {major}.{minor}");
        }
        println!("vendor:   0x{:04x}, device 0x{:04x}", i.vendor, i.device);
    }
    match gpu.subgroup_sizes() {
        Some((lo, hi)) => println!("subgroups: {lo} to {hi} lanes"),
        None => println!("subgroups: none (the workgroup-memory variants run instead)"),
    }
    println!(
        "kernel shape: {} (chosen by the adapter's type; GPUCV_SHAPE=cpu|subgroup|workgroup forces one)",
        gpu.shape().name()
    );
    if let Some(note) = gpu.shape_note() {
        println!("  note: {note}");
    }
    match gpu.loop_budget() {
        Some(n) => println!(
            "long loops: split over dispatches at {n} iterations (the driver may cut loops at 65,535)"
        ),
        None => println!("long loops: run to their end in one dispatch"),
    }
    let l = gpu.limits();
    println!("limits:");
    println!(
        "  max_buffer_size                      {}",
        l.max_buffer_size
    );
    println!(
        "  max_storage_buffer_binding_size      {}",
        l.max_storage_buffer_binding_size
    );
    println!(
        "  max_compute_workgroup_storage_size   {}",
        l.max_compute_workgroup_storage_size
    );
    println!(
        "  max_compute_invocations_per_workgroup {}",
        l.max_compute_invocations_per_workgroup
    );
    println!(
        "  max_compute_workgroups_per_dimension {}",
        l.max_compute_workgroups_per_dimension
    );
    println!(
        "  min_storage_buffer_offset_alignment  {}",
        l.min_storage_buffer_offset_alignment
    );
    println!("features: {:?}", gpu.device().features());
    println!(
        "timestamps: {}",
        if gpu.has_timestamps() {
            "yes (per-operation GPU times)"
        } else {
            "no"
        }
    );
    Ok(())
}

fn demo(out: &Path) -> Result<()> {
    let gpu = Gpu::new()?;
    println!("gpucv demo on {}", gpu.adapter_name());
    let stages = gpucv::demo::run(&gpu, out)?;
    for s in &stages {
        println!(
            "{:<48} {:>8.3} ms GPU  {}",
            s.name,
            s.gpu_ms,
            s.file.display()
        );
    }
    let total: f64 = stages.iter().map(|s| s.gpu_ms).sum();
    let together = stages.iter().filter(|s| !s.separate).count();
    println!(
        "{} stages ({together} in one submission; SIFT and stitching read back between steps), {:.3} ms GPU; results in {}",
        stages.len(),
        total,
        out.display()
    );
    Ok(())
}

fn bench(
    json: Option<&Path>,
    size: (u32, u32),
    iters: usize,
    suite: gpucv::bench::Suite,
    fft_sizes: &[(u32, u32)],
    stereo: &[(u32, u32, u32, u32)],
) -> Result<()> {
    if let Some(j) = json {
        if resolve_output(j).is_none() {
            return Err(Error::Io {
                path: j.into(),
                message: "the output folder does not exist".into(),
            });
        }
    }
    let gpu = Gpu::new()?;
    let fft_sizes = if fft_sizes.is_empty() {
        &gpucv::bench::FFT_SIZES[..]
    } else {
        fft_sizes
    };
    let stereo = if stereo.is_empty() {
        &gpucv::bench::STEREO_CASES[..]
    } else {
        stereo
    };
    let result = gpucv::bench::run_suite(&gpu, size.0, size.1, iters, suite, fft_sizes, stereo)?;
    print!("{}", result.table());
    if let Some(j) = json {
        let text = serde_json::to_string_pretty(&result.to_json()).map_err(|e| Error::Io {
            path: j.into(),
            message: e.to_string(),
        })?;
        io::write_atomic(j, text.as_bytes())?;
    }
    Ok(())
}
