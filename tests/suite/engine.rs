//! The engine itself: band splitting past the binding limit, pooled buffers that do not grow,
//! pipelines compiled once, several threads on one context, the caller's own device, very
//! large and very small images, and typed errors for bad parameters.

use std::sync::Arc;

use crate::common::*;
use gpucv::cpu;
use gpucv::{Border, Error, Gpu, GpuImage, GpuOptions, Gray, Kernel2d, Rgba8};

#[test]
fn band_splitting_gives_the_same_result_as_one_binding() {
    // 128 KiB bindings force a 200x300 image (240 KB grey, 960 KB RGBA) into bands.
    let small = Gpu::with_options(GpuOptions {
        max_binding_bytes: Some(128 * 1024),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(small.binding_limit(), 128 * 1024);
    let img = random(200, 300, 1, 77);
    let colour = random(200, 300, 4, 78);
    let k = Kernel2d::new(
        7,
        7,
        random(7, 7, 1, 5)
            .data
            .iter()
            .map(|v| v / 255.0 - 0.5)
            .collect(),
    )
    .unwrap();
    let run = |g: &Gpu| {
        let gi = GpuImage::<Gray>::from_slice(g, 200, 300, &img.data).unwrap();
        let px: Vec<[f32; 4]> = colour
            .data
            .chunks(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        let ci = GpuImage::<gpucv::Rgba>::from_slice(g, 200, 300, &px).unwrap();
        let mut rec = g.recorder();
        let a = rec.gaussian_blur(&gi, 31, 4.0, Border::Reflect101).unwrap();
        let b = rec.filter2d(&gi, &k, Border::Constant(3.0)).unwrap();
        let c = rec.median_blur(&ci, 5).unwrap();
        let d = rec
            .bilateral_filter(&ci, 7, 20.0, 3.0, Border::Replicate)
            .unwrap();
        let e = rec.pack_rgba8(&d).unwrap();
        rec.submit().unwrap();
        (
            a.download(g).unwrap(),
            b.download(g).unwrap(),
            c.download(g).unwrap(),
            e.download(g).unwrap(),
        )
    };
    let whole = run(gpu());
    let banded = run(&small);
    assert_eq!(whole.0, banded.0, "gaussian");
    assert_eq!(whole.1, banded.1, "filter2d");
    assert_eq!(whole.2, banded.2, "median");
    assert_eq!(whole.3, banded.3, "bilateral + pack");
    // And both agree with the CPU.
    let expected = cpu::filter2d(&img, &k, Border::Constant(3.0));
    assert_close(
        "banded_filter2d",
        &gpucv::cpu::CpuImage::new(200, 300, 1, banded.1),
        &expected,
        0.02,
        None,
    );

    // The wrap border reads the far edge, which a band does not hold: refused, with the limit named.
    let gi = GpuImage::<Gray>::from_slice(&small, 200, 300, &img.data).unwrap();
    let err = small
        .recorder()
        .gaussian_blur(&gi, 5, 1.0, Border::Wrap)
        .unwrap_err();
    assert!(
        matches!(err, Error::TooLarge { .. })
            && err.to_string().contains("max_storage_buffer_binding_size"),
        "{err}"
    );
}

#[test]
fn a_thousand_runs_do_not_grow_memory_and_compile_once() {
    // A context of its own: the shared one serves tests running in parallel.
    let g = &Gpu::new().unwrap();
    let img = GpuImage::<Gray>::from_slice(g, 64, 48, &random(64, 48, 1, 1).data).unwrap();
    // An image of another context is refused, not silently bound.
    let foreign = upload_gray(&random(4, 4, 1, 1));
    let err = g.recorder().median_blur(&foreign, 3).unwrap_err();
    assert!(err.to_string().contains("another gpucv context"), "{err}");
    let mut first = None;
    let pipelines_before = {
        let mut rec = g.recorder();
        let a = rec.gaussian_blur(&img, 5, 1.0, Border::Reflect101).unwrap();
        let _ = rec.median_blur(&a, 3).unwrap();
        rec.submit().unwrap();
        g.pipeline_count()
    };
    let mut last = Vec::new();
    for i in 0..1000 {
        let mut rec = g.recorder();
        let a = rec.gaussian_blur(&img, 5, 1.0, Border::Reflect101).unwrap();
        let b = rec.median_blur(&a, 3).unwrap();
        rec.submit().unwrap();
        if i % 100 == 0 {
            last = b.download(g).unwrap();
        }
        let stats = g.pool_stats();
        match first {
            None => first = Some(stats),
            Some(f) => assert_eq!(
                stats.bytes, f.bytes,
                "pool grew at run {i}: {f:?} -> {stats:?}"
            ),
        }
    }
    assert_eq!(g.pipeline_count(), pipelines_before, "pipelines are cached");
    assert_eq!(last.len(), 64 * 48);
}

#[test]
fn one_context_serves_several_threads() {
    let g = Arc::new(Gpu::new().unwrap());
    let handles: Vec<_> = (0..4)
        .map(|t| {
            let g = g.clone();
            std::thread::spawn(move || {
                let img = random(40 + t, 30, 1, 100 + t as u64);
                for _ in 0..5 {
                    let gi =
                        GpuImage::<Gray>::from_slice(&g, img.width as u32, 30, &img.data).unwrap();
                    let mut rec = g.recorder();
                    let out = rec.box_filter(&gi, 3, 3, true, Border::Replicate).unwrap();
                    rec.submit().unwrap();
                    let got =
                        gpucv::cpu::CpuImage::new(img.width, 30, 1, out.download(&g).unwrap());
                    let k = [1.0 / 3.0; 3];
                    assert_close(
                        &format!("thread{t}"),
                        &got,
                        &cpu::sep_filter2d(&img, &k, &k, Border::Replicate),
                        1e-4,
                        None,
                    );
                }
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}

#[test]
fn runs_on_the_callers_own_device() {
    // An embedding app (egui, Bevy) creates its device itself and hands it over.
    let (device, queue) = crate::common::own_device();
    let g = Gpu::from_wgpu(device, queue);
    assert!(
        !g.has_timestamps(),
        "the caller's device was made without TIMESTAMP_QUERY"
    );
    let img = random(50, 20, 1, 9);
    let gi = GpuImage::<Gray>::from_slice(&g, 50, 20, &img.data).unwrap();
    let mut rec = g.recorder();
    let out = rec.gaussian_blur(&gi, 3, 0.0, Border::Reflect101).unwrap();
    let report = rec.submit().unwrap();
    assert!(report.ops.is_empty());
    let taps = opencv_gaussian_taps(3, 0.0); // cv2.getGaussianKernel
    let got = gpucv::cpu::CpuImage::new(50, 20, 1, out.download(&g).unwrap());
    assert_close(
        "from_wgpu",
        &got,
        &cpu::sep_filter2d(&img, &taps, &taps, Border::Reflect101),
        1e-4,
        None,
    );
}

#[test]
fn timestamps_time_every_operation() {
    let g = gpu();
    assert!(g.has_timestamps(), "lavapipe supports TIMESTAMP_QUERY");
    let img = upload_gray(&random(32, 32, 1, 3));
    let mut rec = g.recorder();
    let mut cur = img;
    for _ in 0..150 {
        cur = rec
            .box_filter(&cur, 3, 3, true, Border::Reflect101)
            .unwrap();
    }
    let report = rec.submit().unwrap();
    assert_eq!(
        report.ops.len(),
        150,
        "one timing per operation, across several query sets"
    );
    assert!(report
        .ops
        .iter()
        .all(|o| o.label == "box_filter" && o.gpu_ms >= 0.0 && o.gpu_ms < 1000.0));
    assert!(report.total_ms() > 0.0);
}

#[test]
fn largest_image_8192_squared_round_trips_and_filters() {
    // 8192 x 8192 RGBA8 is 256 MiB: two bindings' worth on lavapipe (128 MiB), so kernels run in bands.
    let g = gpu();
    let (w, h) = (8192u32, 8192u32);
    let px: Vec<[u8; 4]> = (0..w * h)
        .map(|i| [(i % 251) as u8, (i / 8192 % 256) as u8, (i % 7) as u8, 255])
        .collect();
    let img = GpuImage::<Rgba8>::from_slice(g, w, h, &px).unwrap();
    let mut rec = g.recorder();
    let src: Vec<f32> = px.iter().map(|p| f32::from(p[0])).collect();
    let gray_in = GpuImage::<Gray>::from_slice(g, w, h, &src).unwrap();
    let blurred = rec
        .box_filter(&gray_in, 3, 3, false, Border::Reflect101)
        .unwrap();
    rec.submit().unwrap();
    assert_eq!(img.download(g).unwrap(), px);
    let out = blurred.download(g).unwrap();
    // Check rows at the band seams and the image edges against the CPU on those rows.
    let at = |x: i64, y: i64| {
        let xi = Border::Reflect101.index(x, w as i64).unwrap();
        let yi = Border::Reflect101.index(y, h as i64).unwrap();
        src[(yi * w as i64 + xi) as usize]
    };
    for y in [0i64, 1, 4095, 4096, 4097, 8191] {
        for x in [0i64, 1, 4000, 8191] {
            let mut s = 0.0;
            for j in -1..=1 {
                for i in -1..=1 {
                    s += at(x + i, y + j);
                }
            }
            assert_eq!(out[(y * w as i64 + x) as usize], s, "({x}, {y})");
        }
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    let g = gpu();
    let img = upload_gray(&random(8, 8, 1, 2));
    let mut rec = g.recorder();
    let even = rec
        .gaussian_blur(&img, 4, 1.0, Border::Reflect101)
        .unwrap_err();
    assert!(
        matches!(even, Error::InvalidParameter { name: "ksize", .. }),
        "{even}"
    );
    let sigma = rec
        .gaussian_blur(&img, 0, 0.0, Border::Reflect101)
        .unwrap_err();
    assert!(
        matches!(sigma, Error::InvalidParameter { name: "sigma", .. }),
        "{sigma}"
    );
    let huge = rec
        .gaussian_blur(&img, 0, 10.0, Border::Reflect101)
        .unwrap_err();
    assert!(huge.to_string().contains("31"), "{huge}");
    let big = Kernel2d::new(33, 3, vec![0.0; 99]).unwrap();
    let spatial = rec.filter2d(&img, &big, Border::Reflect101).unwrap_err();
    assert!(spatial.to_string().contains("up to 31 taps"), "{spatial}");
    let even = Kernel2d::new(4, 3, vec![0.0; 12]).unwrap_err();
    assert!(even.to_string().contains("must be odd"), "{even}");
    assert!(Kernel2d::new(3, 3, vec![0.0; 8]).is_err());
    assert!(rec.median_blur(&img, 7).is_err());
    assert!(rec
        .bilateral_filter(&img, 5, -1.0, 2.0, Border::Reflect101)
        .is_err());
    let zero = GpuImage::<Gray>::new(g, 0, 5).unwrap_err();
    assert!(matches!(zero, Error::InvalidSize { .. }), "{zero}");
    let too_big = GpuImage::<gpucv::Rgba>::new(g, 1 << 20, 1 << 20).unwrap_err();
    assert!(
        matches!(too_big, Error::TooLarge { .. }) || matches!(too_big, Error::InvalidSize { .. }),
        "{too_big}"
    );
    rec.submit().unwrap();
}

#[test]
fn one_by_one_image() {
    let g = gpu();
    let img = GpuImage::<Gray>::from_slice(g, 1, 1, &[42.0]).unwrap();
    let mut rec = g.recorder();
    let a = rec
        .gaussian_blur(&img, 31, 3.0, Border::Reflect101)
        .unwrap();
    let b = rec.median_blur(&a, 5).unwrap();
    let c = rec
        .bilateral_filter(&b, 9, 10.0, 3.0, Border::Wrap)
        .unwrap();
    rec.submit().unwrap();
    let v = c.download(g).unwrap();
    assert!((v[0] - 42.0).abs() < 1e-4, "{v:?}");
}

#[test]
fn submit_async_returns_at_once_and_reports_later() {
    let g = gpu();
    let img = upload_gray(&random(96, 64, 1, 21));
    let mut rec = g.recorder();
    let a = rec.gaussian_blur(&img, 9, 2.0, Border::Reflect101).unwrap();
    let b = rec.median_blur(&a, 5).unwrap();
    let pending = rec.submit_async();
    // A later recording may use the outputs at once: the queue keeps the order.
    let mut rec = g.recorder();
    let c = rec.box_filter(&b, 3, 3, true, Border::Reflect101).unwrap();
    rec.submit().unwrap();
    assert!(
        pending.is_done(),
        "the later submit waited for the GPU, so this one is done"
    );
    let report = pending.wait().unwrap();
    assert_eq!(
        report
            .ops
            .iter()
            .map(|o| o.label.as_str())
            .collect::<Vec<_>>(),
        ["gaussian_blur", "median_blur"]
    );
    let taps = opencv_gaussian_taps(9, 2.0); // cv2.getGaussianKernel
    let host = cpu::sep_filter2d(&random(96, 64, 1, 21), &taps, &taps, Border::Reflect101);
    let k = [1.0f32 / 3.0; 3];
    let expected = cpu::sep_filter2d(&cpu::median_blur(&host, 5), &k, &k, Border::Reflect101);
    assert_close("async_chain", &download_gray(&c), &expected, 1e-3, None);
}

/// Mesa 22's lavapipe ends an invocation's loops after about 65,535 iterations, every loop of
/// the invocation counted together; Mesa 25's runs loops to their end. `Gpu::loop_budget` says
/// which (gpucv splits long loops over dispatches only where it must): one loop of 100,000
/// iterations, then an inner loop entered 10 times for 10,000 each, must both count to the
/// end where the context does not split, and on Mesa 22 the first stops at 65,535 and the
/// second short of its end.
#[test]
fn long_loops_run_to_their_end_unless_the_driver_cuts_them() {
    let g = gpu();
    let device = g.device();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("loop_probe"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var<storage, read_write> out: array<u32, 2>;
             @group(0) @binding(1) var<uniform> n: vec4<u32>;
             @compute @workgroup_size(1)
             fn main() {
                 var a = 0u;
                 for (var i = 0u; i < n.x; i++) { a += 1u; }
                 var b = 0u;
                 for (var j = 0u; j < n.y; j++) {
                     for (var k = 0u; k < n.z; k++) { b += 1u; }
                 }
                 out[0] = a;
                 out[1] = b;
             }"
            .into(),
        ),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("loop_probe"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    use wgpu::util::DeviceExt;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let n = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&[100_000u32, 10, 10_000, 0]),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: out.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: n.as_entire_binding(),
            },
        ],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &readback, 0, 8);
    g.queue().submit([enc.finish()]);
    readback.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let view = readback
        .slice(..)
        .get_mapped_range()
        .expect("the readback is mapped");
    let counts: Vec<u32> = bytemuck::cast_slice(&view).to_vec();
    let driver = g
        .adapter_info()
        .map(|i| format!("{} {}", i.name, i.driver_info))
        .unwrap_or_default();
    println!(
        "{driver}: loops counted {counts:?}, budget {:?}",
        g.loop_budget()
    );
    let mesa = g
        .adapter_info()
        .and_then(|i| gpucv::mesa_version(&i.driver_info));
    match g.loop_budget() {
        None => assert_eq!(counts, [100_000, 100_000], "{driver}"),
        Some(_) if mesa.is_some_and(|(major, _)| major < 25) => {
            assert!(
                counts[0] == 65_535 && counts[1] < 100_000,
                "{driver}: {counts:?}"
            );
        }
        // A driver gpucv cannot name: whatever it does, gpucv splits.
        Some(_) => {}
    }
}

#[test]
fn the_context_cache_keeps_one_value_per_type() {
    #[derive(Default)]
    struct Counter(std::sync::atomic::AtomicU32);
    #[derive(Default)]
    struct Other(std::sync::Mutex<Vec<u32>>);
    let gpu = gpu();
    let a = gpu.cache::<Counter>();
    a.0.fetch_add(3, std::sync::atomic::Ordering::SeqCst);
    let b = gpu.cache::<Counter>();
    assert!(Arc::ptr_eq(&a, &b), "one value per type and context");
    assert_eq!(b.0.load(std::sync::atomic::Ordering::SeqCst), 3);
    gpu.cache::<Other>().0.lock().unwrap().push(7);
    assert_eq!(*gpu.cache::<Other>().0.lock().unwrap(), vec![7]);
    // Another context has its own.
    let (device, queue) = own_device();
    let other = Gpu::from_wgpu(device, queue);
    assert_eq!(
        other
            .cache::<Counter>()
            .0
            .load(std::sync::atomic::Ordering::SeqCst),
        0
    );
}
