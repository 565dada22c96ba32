//! DIS flow between two frames, written as .flo (for comparisons with OpenCV):
//! `cargo run --release --example dis_compare -- A.png B.png OUT.flo [ultrafast|fast|medium] [cpu|workgroup]`
fn main() -> gpucv::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let preset = gpucv::flow::DisPreset::parse(args.get(4).map_or("fast", |s| s)).unwrap();
    let shape = args.get(5).and_then(|s| gpucv::KernelShape::parse(s));
    let gpu = gpucv::Gpu::with_options(gpucv::GpuOptions {
        shape,
        ..Default::default()
    })?;
    let gray = |p: &str| -> gpucv::Result<(u32, u32, Vec<f32>)> {
        match gpucv::io::read_image(std::path::Path::new(p))? {
            gpucv::io::HostImage::Gray {
                width,
                height,
                data,
            } => Ok((width, height, data)),
            _ => panic!("{p}: not a grey image"),
        }
    };
    let (w, h, a) = gray(&args[1])?;
    let (_, _, b) = gray(&args[2])?;
    let ga = gpucv::GpuImage::<gpucv::Gray>::from_slice(&gpu, w, h, &a)?;
    let gb = gpucv::GpuImage::<gpucv::Gray>::from_slice(&gpu, w, h, &b)?;
    let mut f = None;
    for _ in 0..2 {
        let mut rec = gpu.recorder();
        f = Some(rec.dis_flow(&ga, &gb, &preset.params())?);
        let report = rec.submit()?;
        let mut by: std::collections::BTreeMap<String, f64> = Default::default();
        for op in &report.ops {
            *by.entry(op.label.clone()).or_default() += op.gpu_ms;
        }
        eprintln!("{:.2} ms {by:?}", report.total_ms());
    }
    let f = f.unwrap();
    let field: Vec<[f32; 2]> = f.download(&gpu)?.iter().map(|p| [p[0], p[1]]).collect();
    gpucv::flow::write_flo(std::path::Path::new(&args[3]), w, h, &field)
}
