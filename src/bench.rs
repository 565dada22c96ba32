//! `gpucv bench`: every kernel timed with GPU timestamps on one image size, reported as GPU
//! milliseconds, achieved bandwidth, and the fraction of the adapter's own copy bandwidth.
//!
//! The FFT workloads (2D complex forward and real-to-complex at [`FFT_SIZES`]) also report
//! rustfft's time on one CPU thread in the same run.
//!
//! Achieved bandwidth counts compulsory traffic only: the bytes of the input image read once
//! plus the output image written once, divided by the kernel's GPU time. The roofline is a
//! plain `vec4<f32>` copy kernel (`shaders/util/copy_vec4.wgsl`) over an RGBA-float image of
//! the same size, measured in the same run: `ratio = achieved / copy bandwidth`.

use crate::border::Border;
use crate::color::Luma;
use crate::error::{Error, Result};
use crate::fft::Direction;
use crate::filter::Kernel2d;
use crate::gpu::Gpu;
use crate::image::{Complex, GpuImage, Gray, Pixel, Rgba, Rgba8};
use crate::kernels::{Kernel, Spec};
use crate::recording::{DispatchStat, Recorder};

impl Recorder<'_> {
    /// Copies `src` into `dst` with the `vec4` copy kernel: the bandwidth probe of `gpucv bench`.
    pub fn copy_vec4(&mut self, src: &GpuImage<Rgba>, dst: &GpuImage<Rgba>) -> Result<()> {
        src.same_size(dst, "copy_vec4")?;
        let count = src.width() * src.height();
        if src.byte_len() > self.gpu.binding_limit() {
            return Err(Error::TooLarge {
                width: src.width(),
                height: src.height(),
                bytes: src.byte_len(),
                limit_name: "max_storage_buffer_binding_size (copy probe)",
                limit: self.gpu.binding_limit(),
            });
        }
        self.keep(&src.lease);
        self.keep(&dst.lease);
        let pipeline = self.gpu.pipeline(Kernel::CopyVec4, &Spec::plain())?;
        let groups = count.div_ceil(256);
        let gx = groups.min(32768);
        let gy = groups.div_ceil(gx);
        let params = [count, gx * 256, 0, 0];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind_group = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                src.buffer().as_entire_buffer_binding(),
                dst.buffer().as_entire_buffer_binding(),
            ],
        );
        self.run("copy_vec4", &[(pipeline, bind_group, [gx, gy, 1])]);
        Ok(())
    }
}

/// One benchmarked workload.
#[derive(Clone, Debug)]
pub struct BenchRow {
    /// Workload name, e.g. `gaussian_5x5_gray`.
    pub name: String,
    /// Median GPU time per run, ms.
    pub gpu_ms: f64,
    /// Compulsory bytes moved per run (input + output).
    pub bytes: u64,
    /// `bytes / gpu_ms`, GB/s.
    pub gb_per_s: f64,
    /// `gb_per_s` over the copy kernel's bandwidth.
    pub roofline: f64,
    /// The same workload on the CPU in this run (rustfft, one thread), ms, where measured.
    pub cpu_ms: Option<f64>,
    /// The dispatches of one run: invocations, variant, loop, bound bytes.
    pub dispatches: Vec<DispatchStat>,
}

/// A whole benchmark run.
#[derive(Clone, Debug)]
pub struct BenchResult {
    /// Adapter name.
    pub adapter: String,
    /// Backend and driver.
    pub backend: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Runs timed per workload.
    pub iters: usize,
    /// Copy kernel bandwidth, GB/s (read + write).
    pub copy_gb_per_s: f64,
    /// The kernel shape the context ran ([`crate::KernelShape::name`]), and why it differs
    /// from the one asked for, if it does.
    pub shape: String,
    /// The workloads.
    pub rows: Vec<BenchRow>,
}

/// The median wall time, ms, of `runs` calls of `f` after one untimed warm-up call.
fn wall_median(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    f()?;
    let mut walls = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = std::time::Instant::now();
        f()?;
        walls.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(median(walls))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[v.len() / 2]
}

type Workload<'a> = Box<dyn Fn(&mut Recorder<'_>) -> Result<()> + 'a>;

/// Which workloads `gpucv bench` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// One representative workload per family, in under a minute on lavapipe (the default
    /// of `gpucv bench`): [`QUICK_FILTERS`], the 1024x1024 FFTs, the first stereo case, the
    /// flow workloads and the affine warp, at most 5 timed runs each.
    Quick,
    /// Every workload of every suite.
    All,
    /// The image filters at the chosen size.
    Filters,
    /// The 2D FFTs at the sizes of [`FFT_SIZES`].
    Fft,
    /// Census + SGM stereo at the sizes of [`STEREO_CASES`].
    Stereo,
    /// Corners, sparse and dense Lucas-Kanade at the chosen size.
    Flow,
    /// Resize, warps, remap and undistortion at the chosen size.
    Geometry,
    /// Brute-force descriptor matching (2,000 x 2,000), RANSAC, SIFT and ORB at 1080p
    /// ([`features_rows`]).
    Features,
}

/// The filter workloads of [`Suite::Quick`].
pub const QUICK_FILTERS: [&str; 6] = [
    "copy_vec4 (roofline)",
    "gaussian_5x5_gray",
    "median_5x5_gray",
    "pyramid_4_levels_gray",
    "canny_50_150_l2_gray",
    "ncc_64x64_template_gray",
];

/// Sizes of the FFT benchmark (C2C and R2C at each).
pub const FFT_SIZES: [(u32, u32); 7] = [
    (256, 256),
    (512, 512),
    (1024, 1024),
    (2048, 2048),
    (4096, 4096),
    (1920, 1080),
    (1000, 1000),
];

/// Stereo cases of the benchmark: (width, height, disparities, paths). The first is libSGM's
/// reference case.
pub const STEREO_CASES: [(u32, u32, u32, u32); 2] = [(1024, 440, 128, 4), (1920, 1080, 256, 8)];

impl BenchRow {
    /// A row for a workload that moved `bytes` in `ms` GPU milliseconds (roofline filled in
    /// once the copy probe is known).
    fn timed(name: impl Into<String>, ms: f64, bytes: u64) -> BenchRow {
        BenchRow {
            name: name.into(),
            gpu_ms: ms,
            bytes,
            gb_per_s: bytes as f64 / (ms * 1e-3) / 1e9,
            roofline: 0.0,
            cpu_ms: None,
            dispatches: Vec::new(),
        }
    }

    fn with(mut self, dispatches: Vec<DispatchStat>) -> BenchRow {
        self.dispatches = dispatches;
        self
    }
}

/// Runs the filter workloads on a `width` x `height` image, `iters` timed runs each.
pub fn run(gpu: &Gpu, width: u32, height: u32, iters: usize) -> Result<BenchResult> {
    run_suite(
        gpu,
        width,
        height,
        iters,
        Suite::Filters,
        &FFT_SIZES,
        &STEREO_CASES,
    )
}

/// Times one workload: a warm-up, then `iters` runs in one recording; the median over runs
/// of the GPU time of the operations each run recorded, and the warm-up's dispatches.
fn time_workload(gpu: &Gpu, work: &Workload<'_>, iters: usize) -> Result<Timed> {
    // Warm-up: compiles the pipelines and fills the pool.
    let mut rec = gpu.recorder();
    rec.log_dispatches();
    work(&mut rec)?;
    let dispatches = rec.submit()?.dispatches;
    let mut rec = gpu.recorder();
    for _ in 0..iters {
        work(&mut rec)?;
    }
    let report = rec.submit()?;
    Ok(Timed::of(&report.ops, iters, dispatches))
}

/// One workload's timing: the median total over its runs, each stage's median (the
/// operations of one label, summed per run) and the warm-up's dispatches.
struct Timed {
    ms: f64,
    stages: Vec<(String, f64)>,
    dispatches: Vec<DispatchStat>,
}

impl Timed {
    /// From the operations of `runs` identical runs recorded one after the other.
    fn of(ops: &[crate::recording::OpTiming], runs: usize, dispatches: Vec<DispatchStat>) -> Timed {
        let per = (ops.len() / runs.max(1)).max(1);
        let ms = median(
            ops.chunks(per)
                .map(|c| c.iter().map(|o| o.gpu_ms).sum())
                .collect(),
        );
        let mut labels: Vec<&str> = Vec::new();
        for o in ops.iter().take(per) {
            if !labels.contains(&o.label.as_str()) {
                labels.push(&o.label);
            }
        }
        let stages = labels
            .into_iter()
            .map(|label| {
                let ms = median(
                    ops.chunks(per)
                        .map(|c| {
                            c.iter()
                                .filter(|o| o.label == label)
                                .map(|o| o.gpu_ms)
                                .sum()
                        })
                        .collect(),
                );
                (label.to_string(), ms)
            })
            .collect();
        Timed {
            ms,
            stages,
            dispatches,
        }
    }

    /// The workload's row, then one row per stage with its share where it has several
    /// (indented, so that readers of the table and the JSON can tell them apart).
    fn rows(self, name: &str, bytes: u64, strip: &str) -> Vec<BenchRow> {
        let mut rows = vec![BenchRow::timed(name, self.ms, bytes).with(self.dispatches)];
        if self.stages.len() > 1 {
            for (label, ms) in self.stages {
                let short = label.trim_start_matches(strip);
                let share = 100.0 * ms / self.ms;
                rows.push(BenchRow::timed(format!("  {short} {share:.0}%"), ms, bytes));
            }
        }
        rows
    }
}

/// The stereo workloads: census + SGM + refinement on a textured pair shifted by 20 pixels;
/// one row for the whole, then one per stage with its share. At most 3 timed runs each (the
/// 1080p case takes seconds per run on lavapipe).
pub fn stereo_rows(
    gpu: &Gpu,
    cases: &[(u32, u32, u32, u32)],
    iters: usize,
) -> Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    let runs = iters.clamp(1, 3);
    for &(w, h, d, paths) in cases {
        let pattern = |x: i64, y: i64| -> f32 {
            let i = (y * i64::from(w) + x).rem_euclid(1 << 30) as u64;
            (127.5
                + 60.0 * ((x as f32) * 0.05).sin() * ((y as f32) * 0.031).cos()
                + ((i * 2654435761) % 61) as f32)
                .round()
        };
        let shift = 20.min(i64::from(w) / 4);
        let left: Vec<f32> = (0..i64::from(h))
            .flat_map(|y| (0..i64::from(w)).map(move |x| (x, y)))
            .map(|(x, y)| pattern(x, y))
            .collect();
        let right: Vec<f32> = (0..i64::from(h))
            .flat_map(|y| (0..i64::from(w)).map(move |x| (x, y)))
            .map(|(x, y)| pattern(x + shift, y))
            .collect();
        let l = GpuImage::<Gray>::from_slice(gpu, w, h, &left)?;
        let r = GpuImage::<Gray>::from_slice(gpu, w, h, &right)?;
        let params = crate::stereo::StereoParams {
            num_disparities: d.min(w - 1),
            paths,
            ..Default::default()
        };
        let mut rec = gpu.recorder();
        rec.log_dispatches();
        rec.stereo_sgm(&l, &r, &params)?;
        let dispatches = rec.submit()?.dispatches;
        let mut rec = gpu.recorder();
        for _ in 0..runs {
            rec.stereo_sgm(&l, &r, &params)?;
        }
        let report = rec.submit()?;
        let bytes = 12 * u64::from(w) * u64::from(h);
        let name = format!("stereo_{w}x{h}_d{d}_p{paths}");
        rows.extend(Timed::of(&report.ops, runs, dispatches).rows(&name, bytes, "stereo_"));
    }
    Ok(rows)
}

/// Brute-force matching of 2,000 queries against 2,000 trains, k = 2 (Lowe's ratio test),
/// RANSAC for a homography and for a fundamental matrix over 2,000 pairs, and SIFT and ORB on the 1080p [`sift_scene`]
/// (below). Matching: SIFT-
/// sized descriptors (128 integer values in 0..256, as SIFT's) under L2 and ORB-sized ones
/// (32 random bytes) under Hamming. The same in `benches/opencv_compare.py --suite features`
/// through cv2.BFMatcher. Compulsory bytes: both sets read once, the matches written once.
pub fn features_rows(gpu: &Gpu, iters: usize) -> Result<Vec<BenchRow>> {
    use crate::matching::descriptors::{Descriptors, Norm};
    let n = 2000usize;
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 33) as u32
    };
    let floats: Vec<f32> = (0..2 * n * 128).map(|_| (next() % 256) as f32).collect();
    let bytes: Vec<u8> = (0..2 * n * 32).map(|_| next() as u8).collect();
    let (fq, ft) = floats.split_at(n * 128);
    let (bq, bt) = bytes.split_at(n * 32);
    let sift = (
        Descriptors::from_f32(gpu, n, 128, fq)?,
        Descriptors::from_f32(gpu, n, 128, ft)?,
    );
    let orb = (
        Descriptors::from_bytes(gpu, n, 32, bq)?,
        Descriptors::from_bytes(gpu, n, 32, bt)?,
    );
    let out = (n * 2 * 8) as u64;
    // SIFT at 1080p on a real photograph's texture at its own scale (sift_scene).
    let scene = sift_scene(1920, 1080)?;
    let scene = GpuImage::<Gray>::from_slice(gpu, 1920, 1080, &scene)?;
    let sift_params = crate::features::Sift::default();
    // Hough lines of a 1080p edge map: a 40-pixel grid, a diagonal every 97 pixels and 1 %
    // of the pixels at random (benches/opencv_compare.py makes the same map).
    let (hw, hh) = (1920u32, 1080u32);
    let grid: Vec<f32> = (0..u64::from(hw * hh))
        .map(|i| {
            let (x, y) = (i % u64::from(hw), i / u64::from(hw));
            let on = x % 40 == 0 || y % 40 == 0 || (x + y) % 97 == 0 || (i * 2654435761) % 100 == 0;
            if on {
                255.0
            } else {
                0.0
            }
        })
        .collect();
    let grid = GpuImage::<Gray>::from_slice(gpu, hw, hh, &grid)?;
    let hough = crate::hough::HoughLines::new(1.0, std::f64::consts::PI / 180.0, 200);
    // Mean-shift filtering (cv2.pyrMeanShiftFiltering(img, 10, 20), one pyramid level) of a
    // 640x480 colour scene: the SIFT scene's v as (v, 255 - v, round(v / 2)).
    let ms_scene: Vec<[u8; 4]> = sift_scene(640, 480)?
        .iter()
        .map(|&v| {
            [
                v as u8,
                (255.0 - v) as u8,
                (v * 0.5).round_ties_even() as u8,
                255,
            ]
        })
        .collect();
    let ms_scene = GpuImage::<crate::image::Rgba8>::from_slice(gpu, 640, 480, &ms_scene)?;
    let ms_params = crate::cluster::MeanShift::new(10.0, 20.0);
    let workloads: Vec<(&str, u64, Workload<'_>)> = vec![
        (
            "knn_match_2000x2000_sift128_l2_k2",
            (2 * n * 128 * 4) as u64 + out,
            Box::new(|r| r.knn_match(&sift.0, &sift.1, 2, Norm::L2, None).map(drop)),
        ),
        (
            "knn_match_2000x2000_orb32_hamming_k2",
            (2 * n * 32) as u64 + out,
            Box::new(|r| {
                r.knn_match(&orb.0, &orb.1, 2, Norm::Hamming, None)
                    .map(drop)
            }),
        ),
    ];
    // RANSAC: 2,000 pairs under a homography, 40 % of them moved away, and the 2,000 samples
    // that `Ransac::default()` allows, solved and scored (what Gpu::find_homography_ransac
    // records; the host's sampling and refit are not timed).
    let pairs: Vec<[f32; 4]> = (0..n)
        .map(|i| {
            let (x, y) = ((next() % 1600) as f32, (next() % 1200) as f32);
            let w = 6e-5 * x - 4e-5 * y + 1.0;
            let (mut u, mut v) = (
                (0.92 * x + 0.08 * y + 35.0) / w,
                (-0.05 * x + 1.04 * y - 20.0) / w,
            );
            if i % 5 < 2 {
                u += (next() % 200) as f32 - 100.0;
                v += (next() % 200) as f32 - 100.0;
            }
            [x, y, u, v]
        })
        .collect();
    let samples: Vec<[f32; 4]> = (0..n)
        .map(|_| {
            let a = next() % n as u32;
            let b = (a + 1 + next() % (n as u32 - 1)) % n as u32;
            let c = (b + 1 + next() % 7) % n as u32;
            let d = (c + 1 + next() % 11) % n as u32;
            [a, b, c, d].map(f32::from_bits)
        })
        .collect();
    let pairs = GpuImage::<Rgba>::from_slice(gpu, n as u32, 1, &pairs)?;
    let samples = GpuImage::<Rgba>::from_slice(gpu, n as u32, 1, &samples)?;
    // RANSAC for F: 2,000 pairs of points 4 to 12 units ahead seen by two 1600x1200 cameras
    // (focal 1,000 px, the second turned 0.1 rad and moved sideways), 40 % moved away, and
    // 1,000 samples of seven (cv2's maxIters) solved and scored.
    let two_view: Vec<[f32; 4]> = (0..n)
        .map(|i| {
            let (x, y) = (
                next() as f32 / 2.0e9 * 8.0 - 4.0,
                next() as f32 / 2.0e9 * 6.0 - 3.0,
            );
            let z = 4.0 + next() as f32 / 2.0e9 * 8.0;
            let (c, sn) = (0.1f32.cos(), 0.1f32.sin());
            let (x2, z2) = (c * x + sn * z - 1.0, -sn * x + c * z + 0.2);
            let mut b = [1000.0 * x2 / z2 + 800.0, 1000.0 * y / z2 + 600.0];
            if i % 5 < 2 {
                b[0] += (next() % 200) as f32 - 100.0;
                b[1] += (next() % 200) as f32 - 100.0;
            }
            [1000.0 * x / z + 800.0, 1000.0 * y / z + 600.0, b[0], b[1]]
        })
        .collect();
    let seven: Vec<[f32; 4]> = (0..1000)
        .flat_map(|_| {
            let mut idx = [0u32; 8];
            for (k, i) in idx.iter_mut().take(7).enumerate() {
                *i = (next() % n as u32 + k as u32 * 97) % n as u32;
            }
            [
                [idx[0], idx[1], idx[2], idx[3]],
                [idx[4], idx[5], idx[6], 0],
            ]
        })
        .map(|w| w.map(f32::from_bits))
        .collect();
    // The same views' pairs for the essential matrix's row (host RANSAC), in f64.
    let views: (Vec<[f64; 2]>, Vec<[f64; 2]>) = two_view
        .iter()
        .map(|p| {
            (
                [f64::from(p[0]), f64::from(p[1])],
                [f64::from(p[2]), f64::from(p[3])],
            )
        })
        .unzip();
    let two_view = GpuImage::<Rgba>::from_slice(gpu, n as u32, 1, &two_view)?;
    let seven = GpuImage::<Rgba>::from_slice(gpu, 2000, 1, &seven)?;
    use crate::geometry::{LossTable, Ransac};
    let counting = LossTable::homographies(gpu, &Ransac::default())?;
    let magsac = Ransac {
        magsac: true,
        ..Ransac::default()
    };
    let magsac = LossTable::homographies(gpu, &magsac)?;
    let mut workloads = workloads;
    workloads.push((
        "ransac_homography_2000pairs_2000samples",
        (n * 16 * 2 + n * 4) as u64,
        Box::new(|r| {
            r.ransac_homography_scores(&pairs, &samples, 9.0, &counting)
                .map(drop)
        }),
    ));
    // The same with MAGSAC++'s summed loss (a table read a pair and a workgroup reduction).
    workloads.push((
        "ransac_homography_magsac_2000pairs_2000samples",
        (n * 16 * 2 + n * 4) as u64,
        Box::new(|r| {
            r.ransac_homography_scores(&pairs, &samples, 9.0, &magsac)
                .map(drop)
        }),
    ));
    workloads.push((
        "ransac_fundamental_2000pairs_1000samples",
        (n * 16 + 1000 * (32 + 3 * 48 + 3 * 4)) as u64,
        Box::new(|r| {
            r.ransac_fundamental_scores(&two_view, &seven, 9.0, &counting)
                .map(drop)
        }),
    ));
    workloads.push((
        "hough_lines_1920x1080_grid_edges",
        u64::from(hw * hh) * 4,
        Box::new(|r| {
            r.hough_votes(&grid, &hough, crate::hough::FIRST_CAPACITY)
                .map(drop)
        }),
    ));
    workloads.push((
        "meanshift_640x480_sp10_sr20",
        640 * 480 * 4,
        Box::new(|r| r.mean_shift(&ms_scene, &ms_params).map(drop)),
    ));
    workloads.push((
        "sift_1920x1080",
        1920 * 1080 * 4,
        Box::new(|r| r.sift_octaves(&scene, &sift_params, &[]).map(drop)),
    ));
    let mut rows = Vec::new();
    // ORB reads its candidates back between detection and description, so it is timed
    // through its own submissions: the GPU time of both, median over the runs.
    let orb_params = crate::features::Orb::default();
    gpu.orb(&scene, &orb_params)?;
    let runs = iters.clamp(1, 5);
    let mut ops = Vec::new();
    for _ in 0..runs {
        gpu.orb_timed(&scene, &orb_params, None, &mut ops)?;
    }
    let orb = Timed::of(&ops, runs, Vec::new()).rows("orb_1920x1080", 1920 * 1080 * 4, "orb_");
    // Hough circles read the centres back and estimate the radii on the host: timed through
    // their own submissions, the host's part (wall time) a stage of its own.
    let discs = GpuImage::<Gray>::from_slice(gpu, 1920, 1080, &disc_scene(1920, 1080))?;
    let circle_params = crate::hough::HoughCircles {
        param1: 100.0,
        param2: 15.0,
        min_radius: 15,
        max_radius: 45,
        ..crate::hough::HoughCircles::new(1.0, 20.0)
    };
    gpu.hough_circles(&discs, &circle_params)?;
    let mut ops = Vec::new();
    for _ in 0..runs {
        gpu.hough_circles_timed(&discs, &circle_params, &mut ops)?;
    }
    let circles = Timed::of(&ops, runs, Vec::new()).rows(
        "hough_circles_1920x1080_discs",
        1920 * 1080 * 4,
        "hough_",
    );
    for (name, bytes, work) in &workloads {
        let runs = if name.starts_with("sift") {
            iters.clamp(1, 3)
        } else {
            iters
        };
        rows.extend(time_workload(gpu, work, runs)?.rows(name, *bytes, "sift_"));
    }
    rows.extend(orb);
    rows.extend(circles);
    // k-means of a 1080p colour image's pixels (k-means++, 8 clusters, one attempt, cv2's
    // criteria (EPS + MAX_ITER, 10, 1.0)): the host draws the initial centres and steers the
    // Lloyd steps (a submission each), so the row is wall time, host and GPU together.
    let scene = sift_scene(1920, 1080)?;
    let pixels: Vec<f32> = scene
        .iter()
        .flat_map(|&v| [v, 255.0 - v, (v * 0.5).round_ties_even()])
        .collect();
    let km = crate::cluster::KMeans {
        attempts: 1,
        ..crate::cluster::KMeans::new(8)
    };
    let wall = wall_median(iters.clamp(1, 3), || gpu.kmeans(&pixels, 3, &km).map(drop))?;
    rows.push(BenchRow::timed(
        "kmeans_1920x1080_k8_wall",
        wall,
        1920 * 1080 * 12,
    ));
    // PCA of 4,096 samples of 256 values (the 16x16 blocks of the SIFT scene's 1024x1024
    // corner): the covariance on the GPU, the 256 x 256 eigenproblem on the host; wall time.
    let block = sift_scene(1024, 1024)?;
    let mut samples = Vec::with_capacity(4096 * 256);
    for b in 0..4096 {
        let (bx, by) = ((b % 64) * 16, (b / 64) * 16);
        for y in 0..16 {
            samples.extend_from_slice(&block[(by + y) * 1024 + bx..][..16]);
        }
    }
    let wall = wall_median(iters.clamp(1, 3), || {
        gpu.pca(&samples, 256, None, crate::pca::Keep::Max(0))
            .map(drop)
    })?;
    rows.push(BenchRow::timed("pca_4096x256_wall", wall, 4096 * 256 * 4));
    // Chessboard corners of opencv-doc's left01.jpg (640x480, 9x6), then cornerSubPix in an
    // 11x11 window: the saddle response on the GPU, the lattice on the host; wall time.
    let view = image::load_from_memory(include_bytes!("../tests/data/calib/left01.jpg"))
        .map_err(|e| Error::param("bench scene", format!("left01.jpg: {e}")))?
        .to_luma8();
    let view: Vec<f32> = view.pixels().map(|p| f32::from(p.0[0])).collect();
    let view = GpuImage::<Gray>::from_slice(gpu, 640, 480, &view)?;
    let wall = wall_median(iters.clamp(1, 5), || {
        let found = gpu
            .find_chessboard_corners(&view, (9, 6))?
            .ok_or_else(|| Error::param("bench scene", "no board in left01.jpg"))?;
        gpu.corner_sub_pix(&view, &found, &crate::calib::SubPix::new(11))?;
        Ok(())
    })?;
    rows.push(BenchRow::timed(
        "chessboard_640x480_9x6_wall",
        wall,
        640 * 480 * 4,
    ));
    // RANSAC for E of the fundamental row's views (their camera: focal 1000 px, centre (800,
    // 600)) with cv2.findEssentialMat's defaults (1 px Sampson, confidence 0.999): 5-point
    // samples solved and scored on the host, the best refined; wall time.
    let k = [[1000.0, 0.0, 800.0], [0.0, 1000.0, 600.0], [0.0, 0.0, 1.0]];
    let ransac = crate::geometry::Ransac::essential();
    let wall = wall_median(iters.clamp(1, 5), || {
        crate::geometry::find_essential_ransac(&views.0, &views.1, &k, &ransac).map(drop)
    })?;
    rows.push(BenchRow::timed(
        "essential_ransac_2000pairs_wall",
        wall,
        (views.0.len() * 32) as u64,
    ));
    // The same on the GPU (Gpu::find_essential_ransac: 5-point models solved and scored there).
    let wall = wall_median(iters.clamp(1, 5), || {
        gpu.find_essential_ransac(&views.0, &views.1, &k, &ransac)
            .map(drop)
    })?;
    rows.push(BenchRow::timed(
        "essential_ransac_2000pairs_gpu_wall",
        wall,
        (views.0.len() * 32) as u64,
    ));
    // Panoramas of four 640x480 views of a scene plane (tests/data/rubberwhale1.png doubled
    // to 1168x776, bilinear, as RGBA; the SIFT scene's mirrored tiles would relate views
    // through their copies) by a camera of focal 700 px turned -0.24, -0.08, 0.08 and 0.24 rad
    // about the vertical, on a sphere and on a cylinder with the stitcher's defaults (SIFT,
    // RANSAC, the bundle adjustment, gains, five bands); wall time of the whole `Gpu::stitch`.
    let photo = image::load_from_memory(include_bytes!("../tests/data/rubberwhale1.png"))
        .map_err(|e| Error::param("bench scene", format!("rubberwhale1.png: {e}")))?
        .to_luma8();
    let rgba: Vec<[f32; 4]> = photo
        .pixels()
        .map(|p| {
            let v = f32::from(p.0[0]);
            [v, v, v, 255.0]
        })
        .collect();
    let photo = GpuImage::<Rgba>::from_slice(gpu, photo.width(), photo.height(), &rgba)?;
    let views = turning_views(gpu, &photo, 700.0, &[-0.24, -0.08, 0.08, 0.24], (640, 480))?;
    for (name, warp) in [
        ("stitch_4x640x480_sphere_wall", crate::stitch::Warp::Sphere),
        (
            "stitch_4x640x480_cylinder_wall",
            crate::stitch::Warp::Cylinder,
        ),
    ] {
        let params = crate::stitch::Stitch {
            warp,
            ..crate::stitch::Stitch::default()
        };
        let wall = wall_median(iters.clamp(1, 3), || gpu.stitch(&views, &params).map(drop))?;
        rows.push(BenchRow::timed(name, wall, 4 * 640 * 480 * 16));
    }
    Ok(rows)
}

/// Views `size` of a scene plane `photo` (doubled, bilinear) by a camera of focal `f` that,
/// unturned, sees the plane's centre at its own scale, turned by each angle about the
/// vertical: view pixels to scene pixels `T_scene K R^T K^-1 T_view^-1`, bilinear. The same
/// in `benches/opencv_compare.py`.
fn turning_views(
    gpu: &Gpu,
    photo: &GpuImage<Rgba>,
    f: f64,
    turns: &[f64],
    (w, h): (u32, u32),
) -> Result<Vec<GpuImage<Rgba>>> {
    let mut rec = gpu.recorder();
    let (sw, sh) = (2 * photo.width(), 2 * photo.height());
    let plane = rec.resize(photo, sw, sh, crate::geometry::Interp::Bilinear)?;
    let mut views = Vec::with_capacity(turns.len());
    for &a in turns {
        let (c, s) = (a.cos(), a.sin());
        // K R^T K^-1 for R = rot_y(a), R^T = [[c, 0, -s], [0, 1, 0], [s, 0, c]]; then the
        // centres moved.
        let m =
            glam::DMat3::from_cols_array_2d(&[[c, 0.0, s / f], [0.0, 1.0, 0.0], [-s * f, 0.0, c]]);
        let to_scene = glam::DMat3::from_translation(glam::DVec2::new(
            f64::from(sw) / 2.0,
            f64::from(sh) / 2.0,
        )) * m
            * glam::DMat3::from_translation(glam::DVec2::new(
                -f64::from(w) / 2.0,
                -f64::from(h) / 2.0,
            ));
        let hm: [[f64; 3]; 3] = std::array::from_fn(|i| to_scene.row(i).to_array());
        views.push(rec.warp_perspective(
            &plane,
            &hm,
            (w, h),
            crate::geometry::Interp::Bilinear,
            Border::Reflect101,
            true,
        )?);
    }
    rec.submit()?;
    Ok(views)
}

/// The Hough circles bench scene: discs of radius 20 to 35 (200 on 60) on a 120-pixel grid,
/// with noise of 0 to 30 levels. The same in `benches/opencv_compare.py`.
pub fn disc_scene(w: u32, h: u32) -> Vec<f32> {
    (0..u64::from(w) * u64::from(h))
        .map(|i| {
            let (x, y) = ((i % u64::from(w)) as i64, (i / u64::from(w)) as i64);
            let (cx, cy) = (x / 120 * 120 + 60, y / 120 * 120 + 60);
            let r = 20 + 5 * ((x / 120 + y / 120) % 4);
            let inside = (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r;
            let noise = ((i * 2654435761) % 31) as f32;
            (if inside { 200.0 } else { 60.0 }) + noise
        })
        .collect()
}

/// The SIFT bench scene: tests/data/camera_256.png mirrored into a 512x512 block (the image,
/// flipped left-right to its right, flipped up-down below), the block tiled from the top left
/// and cut to `w x h`; real texture at its own scale with no seams. The same in
/// `benches/opencv_compare.py`.
pub fn sift_scene(w: u32, h: u32) -> Result<Vec<f32>> {
    let png = include_bytes!("../tests/data/camera_256.png");
    let img = image::load_from_memory(png)
        .map_err(|e| Error::param("bench scene", format!("camera_256.png: {e}")))?
        .to_luma8();
    let (iw, ih) = (img.width(), img.height());
    Ok((0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (bx, by) = (x % (2 * iw), y % (2 * ih));
            let sx = if bx < iw { bx } else { 2 * iw - 1 - bx };
            let sy = if by < ih { by } else { 2 * ih - 1 - by };
            f32::from(img.get_pixel(sx, sy).0[0])
        })
        .collect())
}

/// The geometry workloads on the bench pattern (`g` grey, `c` RGBA): resize to half (area,
/// bilinear on RGBA) and to double (bilinear, from half size), an affine and a perspective
/// warp (bilinear, same size), a remap with a wavy map and an undistortion. The same in
/// `benches/opencv_compare.py --suite geometry`. `only` keeps the workloads whose name starts
/// with it.
pub fn geometry_rows(
    gpu: &Gpu,
    g: &GpuImage<Gray>,
    c: &GpuImage<Rgba>,
    iters: usize,
    only: Option<&str>,
) -> Result<Vec<BenchRow>> {
    use crate::geometry::{Camera, Distortion, Interp};
    let (w, h) = (g.width(), g.height());
    let (hw, hh) = (w.div_ceil(2), h.div_ceil(2));
    let mut rec = gpu.recorder();
    let half = rec.resize(g, hw, hh, Interp::Area)?;
    rec.submit()?;
    let (cx, cy) = (f64::from(w - 1) / 2.0, f64::from(h - 1) / 2.0);
    let (a, s) = (5f64.to_radians(), 1.1);
    let aff = [
        [
            s * a.cos(),
            -s * a.sin(),
            cx - s * (a.cos() * cx - a.sin() * cy),
        ],
        [
            s * a.sin(),
            s * a.cos(),
            cy - s * (a.sin() * cx + a.cos() * cy),
        ],
    ];
    let hom = [[1.02, 0.05, -4.0], [-0.03, 0.97, 3.0], [2e-5, -1e-5, 1.0]];
    let map: Vec<[f32; 2]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x as f32, y as f32)))
        .map(|(x, y)| [x + 3.0 * (y / 9.0).sin(), y + 2.0 * (x / 13.0).cos()])
        .collect();
    let map = GpuImage::<Complex>::from_slice(gpu, w, h, &map)?;
    let mut cam = Camera::new(0.9 * f64::from(w), 0.9 * f64::from(w), cx, cy);
    cam.dist = Distortion {
        k1: -0.28,
        k2: 0.09,
        p1: 0.001,
        p2: -0.002,
        k3: 0.0,
    };
    let b = Border::Reflect101;
    let lin = Interp::Bilinear;
    let gb = u64::from(Gray::BYTES) * u64::from(w) * u64::from(h);
    let cb = u64::from(Rgba::BYTES) * u64::from(w) * u64::from(h);
    let workloads: Vec<(&str, u64, Workload<'_>)> = vec![
        (
            "resize_half_area_gray",
            gb + gb / 4,
            Box::new(|r| r.resize(g, hw, hh, Interp::Area).map(drop)),
        ),
        (
            "resize_half_linear_rgba",
            cb + cb / 4,
            Box::new(|r| r.resize(c, hw, hh, lin).map(drop)),
        ),
        (
            "resize_double_linear_gray",
            gb + gb / 4,
            Box::new(|r| r.resize(&half, w, h, lin).map(drop)),
        ),
        (
            "resize_double_cubic_gray",
            gb + gb / 4,
            Box::new(|r| r.resize(&half, w, h, Interp::Bicubic).map(drop)),
        ),
        (
            "warp_affine_linear_gray",
            2 * gb,
            Box::new(|r| r.warp_affine(g, &aff, (w, h), lin, b, false).map(drop)),
        ),
        (
            "warp_perspective_linear_gray",
            2 * gb,
            Box::new(|r| r.warp_perspective(g, &hom, (w, h), lin, b, false).map(drop)),
        ),
        (
            "remap_linear_gray",
            4 * gb,
            Box::new(|r| r.remap(g, &map, lin, b).map(drop)),
        ),
        (
            "undistort_linear_gray",
            2 * gb,
            Box::new(|r| r.undistort(g, &cam, lin).map(drop)),
        ),
    ];
    let mut rows = Vec::new();
    for (name, bytes, work) in &workloads {
        if only.is_some_and(|o| !name.starts_with(o)) {
            continue;
        }
        rows.extend(time_workload(gpu, work, iters)?.rows(name, *bytes, ""));
    }
    Ok(rows)
}

/// The optical-flow workloads at `width x height`: the corner response (goodFeaturesToTrack's
/// GPU part), sparse LK of 2,000 points (21x21, 3 levels) and dense LK (one timed run: it takes
/// tens of seconds on lavapipe at 1080p), between the bench pattern and itself moved by
/// (1.5, 0.75) pixels.
pub fn flow_rows(gpu: &Gpu, width: u32, height: u32, iters: usize) -> Result<Vec<BenchRow>> {
    let pattern = |x: f32, y: f32| -> f32 {
        127.5 + 60.0 * (x * 0.05).sin() * (y * 0.031).cos() + 30.0 * (x * 0.21 + y * 0.17).sin()
    };
    let n = u64::from(width) * u64::from(height);
    let a: Vec<f32> = (0..n)
        .map(|i| pattern((i % u64::from(width)) as f32, (i / u64::from(width)) as f32))
        .collect();
    let b: Vec<f32> = (0..n)
        .map(|i| {
            pattern(
                (i % u64::from(width)) as f32 - 1.5,
                (i / u64::from(width)) as f32 - 0.75,
            )
        })
        .collect();
    let ga = GpuImage::<Gray>::from_slice(gpu, width, height, &a)?;
    let gb = GpuImage::<Gray>::from_slice(gpu, width, height, &b)?;
    // 2,000 points on a grid inside the frame.
    let pts: Vec<[f32; 2]> = (0..2000)
        .map(|i| {
            [
                32.0 + (i % 50) as f32 * (width as f32 - 64.0) / 50.0,
                32.0 + (i / 50) as f32 * (height as f32 - 64.0) / 40.0,
            ]
        })
        .collect();
    let points = GpuImage::<crate::image::Complex>::from_slice(gpu, 2000, 1, &pts)?;
    // 3 levels above the frame where the 21-pixel window fits them (small bench sizes).
    let mut max_level = 0;
    while max_level < 3 && width.min(height) >> (max_level + 1) >= 11 {
        max_level += 1;
    }
    let lk = crate::flow::LkParams {
        max_level,
        ..Default::default()
    };
    let gb_bytes = u64::from(Gray::BYTES) * n;
    let (dis_medium, dis_fast) = (
        crate::flow::DisPreset::Medium.params(),
        crate::flow::DisPreset::Fast.params(),
    );
    let mut rows = Vec::new();
    // (name, bytes, workload, timed runs; 0: one run after a warm-up on a small frame).
    let mut cases: Vec<(&str, u64, Workload<'_>, usize)> = vec![
        (
            "corner_response_3x3_gray",
            2 * gb_bytes,
            Box::new(|r| {
                r.corner_response(&ga, 3, crate::features::Response::MinEigen)
                    .map(drop)
            }),
            iters,
        ),
        (
            "lk_sparse_2000pts_21x21_l3",
            2 * gb_bytes,
            Box::new(|r| r.lk_track(&ga, &gb, &points, &lk).map(drop)),
            iters.min(5),
        ),
        (
            "dense_lk_15x15_l3",
            2 * gb_bytes + 16 * n,
            Box::new(|r| {
                r.dense_flow(&ga, &gb, &crate::flow::DenseParams::default())
                    .map(drop)
            }),
            0,
        ),
    ];
    // DIS where the frame has its levels (not the smallest bench sizes).
    if dis_medium.supports(width, height) && dis_fast.supports(width, height) {
        let (ga, gb) = (&ga, &gb);
        cases.push((
            "dis_medium",
            2 * gb_bytes + 16 * n,
            Box::new(move |r| r.dis_flow(ga, gb, &dis_medium).map(drop)),
            iters.min(3),
        ));
        cases.push((
            "dis_fast",
            2 * gb_bytes + 16 * n,
            Box::new(move |r| r.dis_flow(ga, gb, &dis_fast).map(drop)),
            iters.min(3),
        ));
    }
    for (name, bytes, work, runs) in &cases {
        let timed = if *runs == 0 {
            // Compile the pipelines on a small frame, then one timed run.
            let small = GpuImage::<Gray>::from_slice(gpu, 64, 64, &[0.0; 4096])?;
            let mut rec = gpu.recorder();
            rec.dense_flow(&small, &small, &crate::flow::DenseParams::default())?;
            rec.submit()?;
            let mut rec = gpu.recorder();
            rec.log_dispatches();
            work(&mut rec)?;
            let report = rec.submit()?;
            Timed::of(&report.ops, 1, report.dispatches)
        } else {
            time_workload(gpu, work, *runs)?
        };
        rows.extend(timed.rows(name, *bytes, ""));
    }
    Ok(rows)
}

/// rustfft's 2D complex transform (rows, transpose, rows, transpose) on one CPU thread, ms.
fn rustfft_2d_ms(width: u32, height: u32, iters: usize) -> f64 {
    use rustfft::num_complex::Complex32;
    let (w, h) = (width as usize, height as usize);
    let mut planner = rustfft::FftPlanner::<f32>::new();
    let (fw, fh) = (planner.plan_fft_forward(w), planner.plan_fft_forward(h));
    let mut data: Vec<Complex32> = (0..w * h)
        .map(|i| Complex32::new((i % 251) as f32, 0.0))
        .collect();
    let mut t = vec![Complex32::new(0.0, 0.0); w * h];
    let mut once = || {
        fw.process(&mut data);
        for y in 0..h {
            for x in 0..w {
                t[x * h + y] = data[y * w + x];
            }
        }
        fh.process(&mut t);
        for y in 0..h {
            for x in 0..w {
                data[y * w + x] = t[x * h + y];
            }
        }
    };
    once();
    let mut times = Vec::new();
    for _ in 0..iters.clamp(1, 5) {
        let t0 = std::time::Instant::now();
        once();
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    median(times)
}

/// The FFT workloads: 2D C2C forward and R2C at each size.
fn fft_rows(gpu: &Gpu, sizes: &[(u32, u32)], iters: usize) -> Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    for &(w, h) in sizes {
        let n = u64::from(w) * u64::from(h);
        let real: Vec<f32> = (0..n).map(|i| ((i * 2654435761) % 251) as f32).collect();
        let cplx: Vec<[f32; 2]> = real.iter().map(|&v| [v, 0.0]).collect();
        let g = GpuImage::<Gray>::from_slice(gpu, w, h, &real)?;
        let c = GpuImage::<Complex>::from_slice(gpu, w, h, &cplx)?;
        let half = u64::from(w / 2 + 1) * u64::from(h);
        let cases: [(String, u64, Workload<'_>, Option<f64>); 2] = [
            (
                format!("fft_c2c_{w}x{h}"),
                16 * n,
                Box::new(|r| r.fft2(&c, Direction::Forward).map(drop)),
                Some(rustfft_2d_ms(w, h, iters)),
            ),
            (
                format!("fft_r2c_{w}x{h}"),
                4 * n + 8 * half,
                Box::new(|r| r.rfft2(&g).map(drop)),
                None,
            ),
        ];
        for (name, bytes, work, cpu_ms) in &cases {
            let mut timed = time_workload(gpu, work, iters)?.rows(name, *bytes, "");
            timed[0].cpu_ms = *cpu_ms;
            rows.extend(timed);
        }
    }
    Ok(rows)
}

/// Kernel sides of the spatial / FFT convolution crossover measurement.
pub const CROSSOVER_SIDES: [u32; 6] = [7, 11, 13, 15, 21, 31];

/// The same box-like correlation through `filter2d` (spatial) and `fft_convolve`, at the
/// filter image size: where the FFT starts to win is `convolve`'s switch-over point.
fn conv_crossover(gpu: &Gpu, g: &GpuImage<Gray>, iters: usize) -> Result<Vec<BenchRow>> {
    let bytes = 2 * u64::from(Gray::BYTES) * u64::from(g.width()) * u64::from(g.height());
    let mut rows = Vec::new();
    for k in CROSSOVER_SIDES {
        let kernel = Kernel2d::new(k, k, vec![1.0 / (k * k) as f32; (k * k) as usize])?;
        let b = Border::Reflect101;
        let cases: [(String, Workload<'_>); 2] = [
            (
                format!("conv_spatial_{k}x{k}"),
                Box::new(|r| r.filter2d(g, &kernel, b).map(drop)),
            ),
            (
                format!("conv_fft_{k}x{k}"),
                Box::new(|r| r.fft_convolve(g, &kernel, b).map(drop)),
            ),
        ];
        for (name, work) in &cases {
            rows.extend(time_workload(gpu, work, iters.min(5))?.rows(name, bytes, ""));
        }
    }
    Ok(rows)
}

/// Runs the workloads of `suite`: filters on a `width` x `height` image, FFTs at `fft_sizes`.
pub fn run_suite(
    gpu: &Gpu,
    width: u32,
    height: u32,
    iters: usize,
    suite: Suite,
    fft_sizes: &[(u32, u32)],
    stereo_cases: &[(u32, u32, u32, u32)],
) -> Result<BenchResult> {
    if !gpu.has_timestamps() {
        return Err(Error::Gpu(
            "this adapter has no TIMESTAMP_QUERY; gpucv bench measures with GPU timestamps".into(),
        ));
    }
    let quick = suite == Suite::Quick;
    let iters = if quick {
        iters.clamp(1, 5)
    } else {
        iters.max(1)
    };
    let n = u64::from(width) * u64::from(height);
    // A smooth test pattern with texture, so median and bilateral see realistic data.
    let gray: Vec<f32> = (0..n)
        .map(|i| {
            let (x, y) = ((i % u64::from(width)) as f32, (i / u64::from(width)) as f32);
            127.5 + 60.0 * (x * 0.05).sin() * (y * 0.031).cos() + ((i * 2654435761) % 61) as f32
        })
        .collect();
    let rgba: Vec<[f32; 4]> = gray
        .iter()
        .map(|&v| [v, 255.0 - v, v * 0.5, 255.0])
        .collect();
    let rgba8: Vec<[u8; 4]> = rgba.iter().map(|p| p.map(|c| c as u8)).collect();
    let g = GpuImage::<Gray>::from_slice(gpu, width, height, &gray)?;
    let c = GpuImage::<Rgba>::from_slice(gpu, width, height, &rgba)?;
    let c8 = GpuImage::<Rgba8>::from_slice(gpu, width, height, &rgba8)?;
    let copy_dst = GpuImage::<Rgba>::new(gpu, width, height)?;
    let k3 = Kernel2d::new(3, 3, vec![1.0 / 9.0; 9])?;
    let k7 = Kernel2d::new(7, 7, vec![1.0 / 49.0; 49])?;
    let k15 = Kernel2d::new(15, 15, vec![1.0 / 225.0; 225])?;
    // NCC template: a 64x64 patch of the image (or what fits).
    let (tw, th) = (64.min(width), 64.min(height));
    let patch: Vec<f32> = (0..th)
        .flat_map(|y| {
            let row = ((height - th) / 2 + y) * width + (width - tw) / 2;
            gray[row as usize..(row + tw) as usize].to_vec()
        })
        .collect();
    let templ = crate::matching::Template::from_slice(gpu, tw, th, &patch)?;
    let canny = crate::edges::Canny::new(50.0, 150.0).l2(true);
    let gb = u64::from(Gray::BYTES) * n;
    // Each pyrDown reads its level and writes a quarter of it.
    let pyramid_bytes = (0..3).map(|l| gb / (1 << (2 * l)) * 5 / 4).sum::<u64>();
    let cb = u64::from(Rgba::BYTES) * n;
    let c8b = u64::from(Rgba8::BYTES) * n;
    let b = Border::Reflect101;
    let workloads: Vec<(&str, u64, Workload<'_>)> = vec![
        (
            "copy_vec4 (roofline)",
            2 * cb,
            Box::new(|r| r.copy_vec4(&c, &copy_dst)),
        ),
        (
            "gaussian_5x5_gray",
            2 * gb,
            Box::new(|r| r.gaussian_blur(&g, 5, 1.0, b).map(drop)),
        ),
        (
            "gaussian_17x17_gray",
            2 * gb,
            Box::new(|r| r.gaussian_blur(&g, 0, 2.0, b).map(drop)),
        ),
        (
            "gaussian_5x5_rgba",
            2 * cb,
            Box::new(|r| r.gaussian_blur(&c, 5, 1.0, b).map(drop)),
        ),
        (
            "box_5x5_gray",
            2 * gb,
            Box::new(|r| r.box_filter(&g, 5, 5, true, b).map(drop)),
        ),
        (
            "filter2d_3x3_gray",
            2 * gb,
            Box::new(|r| r.filter2d(&g, &k3, b).map(drop)),
        ),
        (
            "filter2d_7x7_gray",
            2 * gb,
            Box::new(|r| r.filter2d(&g, &k7, b).map(drop)),
        ),
        (
            "filter2d_15x15_gray",
            2 * gb,
            Box::new(|r| r.filter2d(&g, &k15, b).map(drop)),
        ),
        (
            "filter2d_7x7_rgba",
            2 * cb,
            Box::new(|r| r.filter2d(&c, &k7, b).map(drop)),
        ),
        (
            "median_3x3_gray",
            2 * gb,
            Box::new(|r| r.median_blur(&g, 3).map(drop)),
        ),
        (
            "median_5x5_gray",
            2 * gb,
            Box::new(|r| r.median_blur(&g, 5).map(drop)),
        ),
        (
            "bilateral_d5_gray",
            2 * gb,
            Box::new(|r| r.bilateral_filter(&g, 5, 30.0, 3.0, b).map(drop)),
        ),
        (
            "bilateral_d5_rgba",
            2 * cb,
            Box::new(|r| r.bilateral_filter(&c, 5, 30.0, 3.0, b).map(drop)),
        ),
        (
            "pyramid_4_levels_gray",
            pyramid_bytes,
            Box::new(|r| r.gaussian_pyramid(&g, 4, b).map(drop)),
        ),
        (
            "sobel_dx_dy_3x3_gray",
            4 * gb,
            Box::new(|r| {
                r.sobel(&g, 1, 0, 3, 1.0, b)?;
                r.sobel(&g, 0, 1, 3, 1.0, b).map(drop)
            }),
        ),
        (
            "canny_50_150_l2_gray",
            2 * gb,
            Box::new(|r| r.canny(&g, &canny).map(drop)),
        ),
        (
            "ncc_64x64_template_gray",
            2 * gb,
            Box::new(|r| {
                r.match_template(&g, &templ, crate::matching::MatchMethod::CcoeffNormed)
                    .map(drop)
            }),
        ),
        (
            "to_gray_rec601",
            cb + gb,
            Box::new(|r| r.to_gray(&c, Luma::Rec601).map(drop)),
        ),
        (
            "unpack_rgba8",
            c8b + cb,
            Box::new(|r| r.unpack_rgba8(&c8).map(drop)),
        ),
        (
            "pack_rgba8",
            cb + c8b,
            Box::new(|r| r.pack_rgba8(&c).map(drop)),
        ),
    ];
    let mut rows = Vec::new();
    for (i, (name, bytes, work)) in workloads.iter().enumerate() {
        if i > 0
            && matches!(
                suite,
                Suite::Fft | Suite::Stereo | Suite::Flow | Suite::Geometry | Suite::Features
            )
        {
            break;
        }
        if quick && !QUICK_FILTERS.contains(name) {
            continue;
        }
        rows.extend(time_workload(gpu, work, iters)?.rows(name, *bytes, ""));
    }
    drop(workloads);
    if quick {
        rows.extend(fft_rows(gpu, &[(1024, 1024)], iters)?);
        rows.extend(stereo_rows(
            gpu,
            &stereo_cases[..1.min(stereo_cases.len())],
            1,
        )?);
    }
    if suite == Suite::All || suite == Suite::Fft {
        rows.extend(fft_rows(gpu, fft_sizes, iters)?);
        rows.extend(conv_crossover(gpu, &g, iters)?);
    }
    if suite == Suite::All || suite == Suite::Stereo {
        rows.extend(stereo_rows(gpu, stereo_cases, iters)?);
    }
    if suite == Suite::All || suite == Suite::Flow || quick {
        rows.extend(flow_rows(gpu, width, height, iters)?);
    }
    if suite == Suite::All || suite == Suite::Features {
        rows.extend(features_rows(gpu, iters)?);
    }
    if suite == Suite::All || suite == Suite::Geometry {
        rows.extend(geometry_rows(gpu, &g, &c, iters, None)?);
    } else if quick {
        // Geometry's representative: the affine warp.
        rows.extend(geometry_rows(gpu, &g, &c, iters, Some("warp_affine"))?);
    }
    let copy = rows[0].gb_per_s;
    for r in &mut rows {
        r.roofline = r.gb_per_s / copy;
    }
    let (adapter, backend) = match gpu.adapter_info() {
        Some(i) => (
            i.name.clone(),
            format!("{:?}, {} {}", i.backend, i.driver, i.driver_info),
        ),
        None => (gpu.adapter_name(), "caller's device".into()),
    };
    let shape = match gpu.shape_note() {
        Some(note) => format!("{} ({note})", gpu.shape().name()),
        None => gpu.shape().name().to_string(),
    };
    Ok(BenchResult {
        adapter,
        backend,
        width,
        height,
        iters,
        copy_gb_per_s: copy,
        shape,
        rows,
    })
}

impl BenchResult {
    /// The table `gpucv bench` prints, then every workload's dispatches.
    pub fn table(&self) -> String {
        let mut s = format!(
            "adapter: {} ({})\nkernel shape: {}\nimage: {}x{}, median of {} runs, GPU timestamps\ncopy roofline: {:.2} GB/s\n\n{:<24} {:>10} {:>10} {:>9} {:>12}\n",
            self.adapter, self.backend, self.shape, self.width, self.height, self.iters, self.copy_gb_per_s,
            "kernel", "GPU ms", "GB/s", "roofline", "rustfft ms"
        );
        for r in &self.rows {
            let cpu = r.cpu_ms.map(|c| format!("{c:.3}")).unwrap_or_default();
            s.push_str(&format!(
                "{:<24} {:>10.3} {:>10.2} {:>8.0}% {:>12}\n",
                r.name,
                r.gpu_ms,
                r.gb_per_s,
                r.roofline * 100.0,
                cpu
            ));
        }
        s.push_str(&self.dispatch_table());
        s
    }

    /// Per workload, its dispatches grouped by kernel and variant: how many, the fewest
    /// invocations one launched, the workgroup size, the longest loop an invocation runs
    /// (where the operation states it), the bytes bound for reading and writing against the
    /// workload's compulsory bytes, and `!` where the dispatch is GPU-hostile
    /// ([`DispatchStat::gpu_hostile`]).
    pub fn dispatch_table(&self) -> String {
        let mut s = String::from(
            "\ndispatches: n, fewest invocations, workgroup, longest loop per invocation, bound MB read/written (x the compulsory bytes); ! GPU-hostile (< 65,536 invocations for more work than that, or a loop > 4,096 that is not inherently sequential)\n",
        );
        for r in &self.rows {
            if r.dispatches.is_empty() {
                continue;
            }
            let bound: u64 = r
                .dispatches
                .iter()
                .map(|d| d.bound_read + d.bound_written)
                .sum();
            s.push_str(&format!(
                "{} (bound {:.1}x the compulsory bytes)\n",
                r.name.trim(),
                bound as f64 / r.bytes.max(1) as f64
            ));
            for g in group_dispatches(&r.dispatches) {
                let wg = g.first.workgroup_size;
                let loop_text = match (g.longest_loop, g.first.sequential) {
                    (Some(n), Some(_)) => format!("{n} (sequential)"),
                    (Some(n), None) => n.to_string(),
                    (None, _) => "-".into(),
                };
                s.push_str(&format!(
                    "  {} {:<26} {:>4} x {:>9} inv  wg {:>3}x{}x{}  loop {:<18} {:>8.1}/{:<8.1} {}\n",
                    if g.hostile { "!" } else { " " },
                    g.first.kernel,
                    g.count,
                    g.fewest,
                    wg[0],
                    wg[1],
                    wg[2],
                    loop_text,
                    g.read as f64 / 1e6,
                    g.written as f64 / 1e6,
                    g.first.variant
                ));
            }
        }
        s
    }

    /// The same as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "adapter": self.adapter,
            "backend": self.backend,
            "width": self.width,
            "height": self.height,
            "iters": self.iters,
            "copy_gb_per_s": self.copy_gb_per_s,
            "shape": self.shape,
            "rows": self.rows.iter().map(|r| serde_json::json!({
                "name": r.name, "gpu_ms": r.gpu_ms, "bytes": r.bytes,
                "gb_per_s": r.gb_per_s, "roofline": r.roofline, "cpu_ms": r.cpu_ms,
                "dispatches": group_dispatches(&r.dispatches).iter().map(|g| serde_json::json!({
                    "kernel": g.first.kernel, "variant": g.first.variant, "count": g.count,
                    "fewest_invocations": g.fewest, "workgroup_size": g.first.workgroup_size,
                    "longest_loop": g.longest_loop, "sequential": g.first.sequential,
                    "bound_read": g.read, "bound_written": g.written, "gpu_hostile": g.hostile,
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        })
    }
}

/// The dispatches of one kernel variant within a workload.
struct DispatchGroup<'a> {
    first: &'a DispatchStat,
    count: usize,
    fewest: u64,
    longest_loop: Option<u64>,
    read: u64,
    written: u64,
    hostile: bool,
}

fn group_dispatches(stats: &[DispatchStat]) -> Vec<DispatchGroup<'_>> {
    let mut groups: Vec<DispatchGroup<'_>> = Vec::new();
    for d in stats {
        match groups
            .iter_mut()
            .find(|g| g.first.kernel == d.kernel && g.first.variant == d.variant)
        {
            Some(g) => {
                g.count += 1;
                g.fewest = g.fewest.min(d.invocations);
                g.longest_loop = g.longest_loop.max(d.longest_loop);
                g.read += d.bound_read;
                g.written += d.bound_written;
                g.hostile |= d.gpu_hostile();
            }
            None => groups.push(DispatchGroup {
                first: d,
                count: 1,
                fewest: d.invocations,
                longest_loop: d.longest_loop,
                read: d.bound_read,
                written: d.bound_written,
                hostile: d.gpu_hostile(),
            }),
        }
    }
    groups
}
