//! The round trip a Rust caller makes for one operation on an 8-bit grey image: convert to
//! floats, upload, record, submit, download, round back to 8 bits; the median wall time of
//! each workload, one line per workload. `benches/python_overhead.py` runs it to compare the
//! same round trip through the Python binding.
//!
//!     cargo run --release --example roundtrip -- [ITERS]

use std::time::Instant;

use gpucv::{Border, Gpu, GpuImage, Gray, Recorder, Result};

type Op = fn(&mut Recorder<'_>, &GpuImage<Gray>) -> Result<GpuImage<Gray>>;

fn round_trip(gpu: &Gpu, pixels: &[u8], w: u32, h: u32, op: Op) -> Result<Vec<u8>> {
    let data: Vec<f32> = pixels.iter().map(|&v| f32::from(v)).collect();
    let img = GpuImage::<Gray>::from_slice(gpu, w, h, &data)?;
    let mut rec = gpu.recorder();
    let out = op(&mut rec, &img)?;
    rec.submit()?;
    Ok(out
        .download(gpu)?
        .iter()
        .map(|v| v.round_ties_even().clamp(0.0, 255.0) as u8)
        .collect())
}

fn main() -> Result<()> {
    let iters: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(20);
    let gpu = Gpu::new()?;
    let ops: [(&str, Op); 3] = [
        ("GaussianBlur 5x5", |r, x| {
            r.gaussian_blur(x, 5, 1.0, Border::Reflect101)
        }),
        ("medianBlur 5", |r, x| r.median_blur(x, 5)),
        ("Canny 50/150", |r, x| {
            r.canny(x, &gpucv::edges::Canny::new(50.0, 150.0))
        }),
    ];
    let mut seed = 1u32;
    for (w, h) in [(640u32, 480u32), (1920, 1080)] {
        let pixels: Vec<u8> = (0..w * h)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                (seed >> 24) as u8
            })
            .collect();
        for (name, op) in ops {
            round_trip(&gpu, &pixels, w, h, op)?;
            let mut ms: Vec<f64> = (0..iters)
                .map(|_| {
                    let t = Instant::now();
                    round_trip(&gpu, &pixels, w, h, op).map(|_| t.elapsed().as_secs_f64() * 1e3)
                })
                .collect::<Result<_>>()?;
            ms.sort_by(f64::total_cmp);
            println!("{name} {w}x{h}\t{:.3}", ms[ms.len() / 2]);
        }
    }
    Ok(())
}
