//! Census + SGM stereo on random-dot stereograms with known disparity, and the stereo
//! utilities (bands, calibration, depth, colour map).

use crate::common::gpu;
use gpucv::stereo::{Calibration, Census, StereoParams, Subpixel};
use gpucv::{Gpu, GpuImage, GpuOptions, KernelShape};

/// A random-dot stereogram: the right view is random dots; the left view shows each right
/// pixel shifted by the disparity (a background plane and two raised rectangles). Returns
/// (left, right, disparity, non-occluded mask).
fn stereogram(w: usize, h: usize, d_bg: i32) -> (Vec<f32>, Vec<f32>, Vec<i32>, Vec<bool>) {
    let right = crate::common::random(w, h, 1, 42).data;
    let mut disp = vec![d_bg; w * h];
    for y in 0..h {
        for x in 0..w {
            if (w / 4..w / 2).contains(&x) && (h / 4..3 * h / 4).contains(&y) {
                disp[y * w + x] = d_bg + 9;
            }
            if (5 * w / 8..7 * w / 8).contains(&x) && (h / 8..h / 2).contains(&y) {
                disp[y * w + x] = d_bg + 4;
            }
        }
    }
    let mut left = vec![0.0; w * h];
    let mut visible = vec![false; w * h];
    for y in 0..h {
        // The right pixel each left pixel sees; a left pixel is occluded in the right view
        // when a nearer (larger-disparity) left pixel sees the same right pixel.
        let mut owner = vec![i32::MIN; w];
        for x in 0..w {
            let xr = x as i32 - disp[y * w + x];
            if xr >= 0 {
                let xr = xr as usize;
                left[y * w + x] = right[y * w + xr];
                owner[xr] = owner[xr].max(disp[y * w + x]);
            } else {
                left[y * w + x] = right[y * w + (x % 7)];
            }
        }
        for x in 0..w {
            let xr = x as i32 - disp[y * w + x];
            visible[y * w + x] = xr >= 0 && owner[xr as usize] == disp[y * w + x];
        }
    }
    // What the left camera sees and the right one does not is new texture, not a copy.
    let fresh = crate::common::random(w, h, 1, 43).data;
    for i in 0..w * h {
        if !visible[i] {
            left[i] = fresh[i];
        }
    }
    (left, right, disp, visible)
}

fn run(w: usize, h: usize, left: &[f32], right: &[f32], params: &StereoParams) -> Vec<f32> {
    run_on(gpu(), w, h, left, right, params)
}

fn run_on(
    g: &Gpu,
    w: usize,
    h: usize,
    left: &[f32],
    right: &[f32],
    params: &StereoParams,
) -> Vec<f32> {
    let l = GpuImage::from_slice(g, w as u32, h as u32, left).unwrap();
    let r = GpuImage::from_slice(g, w as u32, h as u32, right).unwrap();
    let mut rec = g.recorder();
    let d = rec.stereo_sgm(&l, &r, params).unwrap();
    rec.submit().unwrap();
    d.download(g).unwrap()
}

/// Share of non-occluded pixels whose disparity equals the truth (|d - gt| <= tol).
fn exact_share(d: &[f32], gt: &[i32], visible: &[bool], tol: f32) -> f64 {
    let mut n = 0;
    let mut good = 0;
    for i in 0..d.len() {
        if visible[i] {
            n += 1;
            if (d[i] - gt[i] as f32).abs() <= tol {
                good += 1;
            }
        }
    }
    good as f64 / n as f64
}

#[test]
fn random_dot_stereograms_are_recovered_exactly() {
    let (w, h) = (288usize, 160usize);
    let (left, right, gt, visible) = stereogram(w, h, 6);
    for paths in [4, 8] {
        let params = StereoParams {
            num_disparities: 32,
            paths,
            subpixel: Subpixel::None,
            ..StereoParams::sparse()
        };
        let d = run(w, h, &left, &right, &params);
        let share = exact_share(&d, &gt, &visible, 0.0);
        // The bound: exact on >= 99 % of the non-occluded pixels.
        assert!(
            share >= 0.99,
            "{paths} paths: exact on {:.2} %",
            100.0 * share
        );
        // Disparities lie in the searched range; invalid pixels are +inf (the left-right
        // check removes some at the image's left edge, where nothing matches).
        assert!(d
            .iter()
            .all(|&v| v == f32::INFINITY || (0.0..32.0).contains(&v)));
        assert!(d.contains(&f32::INFINITY));
    }
}

#[test]
fn a_minimum_disparity_and_row_bands_give_the_same_result() {
    let (w, h) = (352usize, 160usize);
    let (left, right, gt, visible) = stereogram(w, h, 40);
    let base = StereoParams {
        min_disparity: 32,
        num_disparities: 32,
        ..StereoParams::sparse()
    };
    let whole = run(w, h, &left, &right, &base);
    let share = exact_share(&whole, &gt, &visible, 0.5);
    assert!(
        share >= 0.99,
        "min disparity 32: within 0.5 px on {:.2} %",
        100.0 * share
    );
    // A budget of 40 rows of costs: bands of 20 core rows with 10-row margins.
    let banded = run(
        w,
        h,
        &left,
        &right,
        &StereoParams {
            band_bytes: Some((w * 32 * 2 * 40) as u64),
            ..base
        },
    );
    let share = exact_share(&banded, &gt, &visible, 0.5);
    assert!(
        share >= 0.99,
        "banded: within 0.5 px on {:.2} %",
        100.0 * share
    );
    let differ = whole
        .iter()
        .zip(&banded)
        .filter(|(a, b)| (*a - *b).abs() > 0.5 && !(a.is_infinite() && b.is_infinite()))
        .count();
    assert!(differ * 100 <= whole.len(), "bands change {differ} pixels");
}

/// The documented rule, on the host: along each row, an invalid (+inf) run takes the smaller
/// of the valid disparities bounding it left and right, the one there is at the row's ends;
/// a row without a valid pixel stays invalid.
fn fill_rows(d: &[f32], w: usize) -> Vec<f32> {
    let mut out = d.to_vec();
    for row in out.chunks_mut(w) {
        let mut x = 0;
        while x < w {
            if row[x] != f32::INFINITY {
                x += 1;
                continue;
            }
            let end = (x..w).find(|&e| row[e] != f32::INFINITY).unwrap_or(w);
            let left = if x > 0 { row[x - 1] } else { f32::INFINITY };
            let right = if end < w { row[end] } else { f32::INFINITY };
            row[x..end].fill(left.min(right));
            x = end;
        }
    }
    out
}

/// The dense default is the checked map (left-right check exact, uniqueness 0.9) with its
/// holes filled by the documented rule, in every shape (the CPU shape's invocation per row and
/// the GPU shapes' workgroup per row, whose lanes own chunks of 3 pixels here, so that runs
/// cross chunks); the sparse set leaves its holes +inf.
#[test]
fn the_dense_default_fills_the_checked_map_along_rows() {
    let (w, h) = (600usize, 48usize);
    let (left, right, _, _) = stereogram(w, h, 6);
    let dense = StereoParams {
        num_disparities: 24,
        ..StereoParams::default()
    };
    assert!(dense.fill_holes && dense.lr_check == Some(0.0) && dense.uniqueness == 0.9);
    for shape in SHAPES {
        let g = shaped(shape, None);
        let holes = run_on(
            &g,
            w,
            h,
            &left,
            &right,
            &StereoParams {
                fill_holes: false,
                ..dense
            },
        );
        let invalid = holes.iter().filter(|v| v.is_infinite()).count();
        // The left-right check leaves the occlusions and the left edge invalid.
        assert!(invalid > 100, "only {invalid} invalid pixels to fill");
        let filled = run_on(&g, w, h, &left, &right, &dense);
        let want = fill_rows(&holes, w);
        let differ = (0..w * h)
            .filter(|&i| filled[i].to_bits() != want[i].to_bits())
            .count();
        assert_eq!(differ, 0, "{shape:?}: {differ} pixels differ from the rule");
        // Every row has a valid pixel here, so nothing is left invalid.
        assert!(
            filled.iter().all(|v| v.is_finite()),
            "{shape:?}: holes left after filling"
        );
    }
    let sparse = run(
        w,
        h,
        &left,
        &right,
        &StereoParams {
            num_disparities: 24,
            ..StereoParams::sparse()
        },
    );
    assert!(sparse.iter().filter(|v| v.is_infinite()).count() > 100);
}

/// A low-texture pair: a background of a faint wave (amplitude 5 grey levels) at disparity 4
/// and a random-dot rectangle at disparity 10, with independent noise in each view, uniform in
/// +-`noise` grey levels, rounded to integers as a camera's. Returns (left, right, disparity).
fn faint_pair(w: usize, h: usize, noise: f32, seed: u64) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
    let (d_bg, d_obj) = (4usize, 10usize);
    let span = w + 2 * d_obj;
    let dots = crate::common::random(span, h, 1, 51).data;
    let wave = |x: usize, y: usize| {
        100.0 + 5.0 * (std::f32::consts::TAU * (x as f32 + 0.5 * y as f32) / 23.0).sin()
    };
    let object = |x: usize, y: usize| {
        (w * 5 / 16..w * 11 / 16).contains(&x) && (h / 4..h * 3 / 4).contains(&y)
    };
    let (mut left, mut right, mut gt) = (vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            (left[i], gt[i]) = if object(x, y) {
                (40.0 + 0.7 * dots[y * span + x], d_obj as f32)
            } else {
                (wave(x, y), d_bg as f32)
            };
            // The right view at x shows the left view's point x + d.
            right[i] = if object(x + d_obj, y) {
                40.0 + 0.7 * dots[y * span + x + d_obj]
            } else {
                wave(x + d_bg, y)
            };
        }
    }
    let nl = crate::common::random(w, h, 1, seed).data;
    let nr = crate::common::random(w, h, 1, seed + 1).data;
    let jitter = |v: f32, n: f32| {
        (v + noise * (2.0 * n / 255.0 - 1.0))
            .round()
            .clamp(0.0, 255.0)
    };
    for i in 0..w * h {
        left[i] = jitter(left[i], nl[i]);
        right[i] = jitter(right[i], nr[i]);
    }
    (left, right, gt)
}

/// The census threshold keeps camera noise out of the costs: on a faint, noisy background the
/// sparse output with the default threshold (2 grey levels) has clearly fewer pixels missing or
/// off by more than one than the classic census (threshold 0), and on the noiseless pair it is
/// as good. Measured on lavapipe: 4.38 % against 4.39 % noiseless, 20.8 % against 27.1 %
/// with noise of +-2 levels.
#[test]
fn the_census_threshold_keeps_noise_out_of_flat_regions() {
    let (w, h) = (160usize, 96usize);
    let bad1 = |d: &[f32], gt: &[f32]| -> f64 {
        let scored: Vec<usize> = (0..w * h).filter(|i| i % w >= 16).collect();
        let bad = scored
            .iter()
            .filter(|&&i| !d[i].is_finite() || (d[i] - gt[i]).abs() > 1.0)
            .count();
        bad as f64 / scored.len() as f64
    };
    let with = |threshold: u32| StereoParams {
        num_disparities: 16,
        census: Census {
            threshold,
            ..Census::new(9, 7)
        },
        ..StereoParams::sparse()
    };
    let mut figures = Vec::new();
    for noise in [0.0, 2.0] {
        let (left, right, gt) = faint_pair(w, h, noise, 61);
        let classic = bad1(&run(w, h, &left, &right, &with(0)), &gt);
        let thresholded = bad1(
            &run(w, h, &left, &right, &with(Census::DEFAULT_THRESHOLD)),
            &gt,
        );
        figures.push((noise, classic, thresholded));
    }
    println!("(noise, bad-1 classic, bad-1 threshold 2): {figures:?}");
    let (_, clean0, clean2) = figures[0];
    let (_, noisy0, noisy2) = figures[1];
    assert!(
        clean2 <= clean0 + 0.005,
        "noiseless: {clean2} against {clean0}"
    );
    assert!(noisy2 <= 0.85 * noisy0, "noisy: {noisy2} against {noisy0}");
}

/// A smooth random texture (bicubic through random values on a 3-pixel grid) and the same
/// shifted by `shift` pixels to the right: left(x) = texture(x - shift).
fn shifted_texture(w: usize, h: usize, shift: f64) -> (Vec<f32>, Vec<f32>) {
    let (gw, gh) = (w / 3 + 4, h / 3 + 4);
    let grid = crate::common::random(gw, gh, 1, 77).data;
    let k = |t: f64| -> [f64; 4] {
        let t2 = t * t;
        let t3 = t2 * t;
        [
            (-t3 + 2.0 * t2 - t) / 2.0,
            (3.0 * t3 - 5.0 * t2 + 2.0) / 2.0,
            (-3.0 * t3 + 4.0 * t2 + t) / 2.0,
            (t3 - t2) / 2.0,
        ]
    };
    let tex = |x: f64, y: f64| -> f32 {
        let (gx, gy) = (x / 3.0 + 1.0, y / 3.0 + 1.0);
        let (fx, fy) = (gx.floor(), gy.floor());
        let (kx, ky) = (k(gx - fx), k(gy - fy));
        let mut acc = 0.0;
        for (j, wy) in ky.iter().enumerate() {
            for (i, wx) in kx.iter().enumerate() {
                let xi = (fx as usize + i).saturating_sub(1).min(gw - 1);
                let yi = (fy as usize + j).saturating_sub(1).min(gh - 1);
                acc += wx * wy * f64::from(grid[yi * gw + xi]);
            }
        }
        acc as f32
    };
    let right = (0..w * h)
        .map(|i| tex((i % w) as f64, (i / w) as f64))
        .collect();
    let left = (0..w * h)
        .map(|i| tex((i % w) as f64 - shift, (i / w) as f64))
        .collect();
    (left, right)
}

/// Sub-pixel refinement on a texture shifted by 6.25 pixels: the integer choice is 6, and the
/// fits must move towards the truth without passing it. With costs c-, c0, c+ at d - 1, d,
/// d + 1 and the true minimum at d + s (0 < s <= 1/2), the parabola's vertex is at
/// d + (c- - c+) / (2 (c- - 2 c0 + c+)) and the equiangular crossing at
/// d + (c- - c+) / (2 (max(c-, c+) - c0)). For a V, c = a |t - s|, the crossing is exact and the
/// vertex at d + s / (2 (1 - s)) (6.167 here); SGM's aggregated cost is more peaked than a V
/// (the P1 penalty raises both neighbours of the best disparity), c = g(|t - s|) with g concave
/// increasing, which moves both below that, keeping c- > c+: both fits lie in (d, d + s],
/// the parabola below the crossing (its denominator, c- - 2 c0 + c+, is the larger). Slack:
/// 1/128 pixel for the texture's own resampling (a Catmull-Rom curve through a 3-pixel grid
/// is not exactly shift-invariant) and the median over finitely many pixels.
#[test]
fn subpixel_fits_find_a_quarter_pixel_shift() {
    let (w, h) = (160usize, 48usize);
    let (left, right) = shifted_texture(w, h, 6.25);
    let median = |sub: Subpixel| -> (f64, Vec<f32>) {
        let d = run(
            w,
            h,
            &left,
            &right,
            &StereoParams {
                num_disparities: 16,
                subpixel: sub,
                ..StereoParams::sparse()
            },
        );
        // Away from the left edge (no match there) and the census window's border rows.
        let mut inner: Vec<f64> = (0..w * h)
            .filter(|i| i % w >= 24 && i % w < w - 8 && i / w >= 8 && i / w < h - 8)
            .map(|i| f64::from(d[i]))
            .collect();
        assert!(
            inner.iter().all(|v| v.is_finite()),
            "{sub:?}: invalid pixels"
        );
        inner.sort_by(f64::total_cmp);
        (inner[inner.len() / 2], d)
    };
    let (int_median, _) = median(Subpixel::None);
    assert_eq!(int_median, 6.0);
    let (parabola, _) = median(Subpixel::Parabola);
    let (equiangular, _) = median(Subpixel::Equiangular);
    println!("shift 6.25: parabola median {parabola:.4}, equiangular {equiangular:.4}");
    let slack = 1.0 / 128.0;
    assert!(
        parabola > 6.0 + slack && parabola <= 6.25 + slack,
        "parabola: {parabola}"
    );
    assert!(
        equiangular >= parabola && equiangular <= 6.25 + slack,
        "equiangular: {equiangular} (parabola {parabola})"
    );
}

#[test]
fn bands_cover_the_image_once() {
    let b = gpucv::stereo::bands(100, 40).unwrap();
    let mut covered = vec![0; 100];
    for &(y0, rows, c0, cr) in &b {
        assert!(y0 <= c0 && c0 + cr <= y0 + rows && y0 + rows <= 100);
        for c in covered.iter_mut().skip(c0 as usize).take(cr as usize) {
            *c += 1;
        }
    }
    assert!(covered.iter().all(|&c| c == 1));
    assert_eq!(
        gpucv::stereo::bands(100, 100).unwrap(),
        vec![(0, 100, 0, 100)]
    );
}

#[test]
fn bad_stereo_input_is_a_typed_error() {
    let g = gpu();
    let a = GpuImage::from_slice(g, 64, 32, &vec![0.0; 64 * 32]).unwrap();
    let b = GpuImage::from_slice(g, 60, 32, &vec![0.0; 60 * 32]).unwrap();
    let mut rec = g.recorder();
    let e = rec
        .stereo_sgm(&a, &b, &StereoParams::default())
        .unwrap_err();
    assert!(e.to_string().contains("64x32"), "{e}");
    let e = rec
        .stereo_sgm(&a, &a, &StereoParams::default())
        .unwrap_err();
    assert!(e.to_string().contains("wider than"), "{e}");
    let wide = StereoParams {
        num_disparities: 16,
        census: Census::new(11, 9),
        ..StereoParams::sparse()
    };
    let e = rec.stereo_sgm(&a, &a, &wide).unwrap_err();
    assert!(e.to_string().contains("more than 64"), "{e}");
    let noisy = StereoParams {
        census: Census {
            threshold: 256,
            ..Census::new(9, 7)
        },
        ..wide
    };
    let e = rec.stereo_sgm(&a, &a, &noisy).unwrap_err();
    assert!(e.to_string().contains("0 to 255"), "{e}");
}

#[test]
fn depth_and_colour_map() {
    let calib = Calibration::parse(
        "cam0=[994.978 0 311.193; 0 994.978 254.877; 0 0 1]\ncam1=[994.978 0 342.279; 0 994.978 254.877; 0 0 1]\ndoffs=31.086\nbaseline=193.001\nwidth=741\n",
    )
    .unwrap();
    assert_eq!(
        (calib.focal, calib.baseline, calib.doffs),
        (994.978, 193.001, 31.086)
    );
    assert!(Calibration::parse("baseline=1").is_err());
    let g = gpu();
    let disp = GpuImage::from_slice(g, 4, 1, &[10.0, 0.0, f32::INFINITY, 50.0]).unwrap();
    let mut rec = g.recorder();
    let z = rec.disparity_to_depth(&disp, &calib).unwrap();
    let c = rec.colormap_turbo(&disp, 0.0, 50.0).unwrap();
    rec.submit().unwrap();
    let z = z.download(g).unwrap();
    let fb = 994.978f64 * 193.001;
    for (i, d) in [(0usize, 10.0f64), (1, 0.0), (3, 50.0)] {
        let want = fb / (d + 31.086);
        assert!(
            (f64::from(z[i]) - want).abs() <= 1e-5 * want,
            "depth at {i}"
        );
    }
    assert_eq!(z[2], f32::INFINITY);
    let c = c.download(g).unwrap();
    assert_eq!(c[2], [0, 0, 0, 255], "invalid is black");
    // Turbo: blue at 0.2 of the range, dark red at its top.
    assert!(
        c[0][2] > c[0][0] && c[3][0] > c[3][2] && c[3][0] < 200,
        "{c:?}"
    );
}

/// Lines longer than one invocation's loop budget on lavapipe (65,535 iterations: 640 pixels
/// x 128 disparity pairs) run in several dispatches that carry the path state. A flat strip at
/// the far right of the rows gets its disparity only from the left-to-right path: it must
/// arrive there.
#[test]
fn long_lines_carry_the_path_to_their_far_end() {
    let (w, h) = (640usize, 40usize);
    let (mut left, mut right, gt, visible) = stereogram(w, h, 20);
    // The same flat grey in both views, where the background (disparity 20) would be.
    for y in 0..h {
        for x in 590..w {
            left[y * w + x] = 128.0;
            right[y * w + x - 20] = 128.0;
        }
    }
    let d = run(
        w,
        h,
        &left,
        &right,
        &StereoParams {
            num_disparities: 256,
            paths: 4,
            subpixel: Subpixel::None,
            uniqueness: 1.0,
            lr_check: None,
            median: false,
            ..StereoParams::sparse()
        },
    );
    let textured: Vec<usize> = (0..w * h).filter(|i| i % w < 560 && visible[*i]).collect();
    let good = textured.iter().filter(|&&i| d[i] == gt[i] as f32).count();
    assert!(
        good * 100 >= textured.len() * 99,
        "textured: {good} of {}",
        textured.len()
    );
    // The CPU twin runs each path line to its end in one pass: the integer disparities must be
    // the same everywhere, the flat strip included. Its strip takes the background's 20 from
    // the left-to-right path alone (the vertical paths see flat columns), so the comparison is
    // not vacuous: a path cut off before the strip leaves none of it at 20.
    let params = StereoParams {
        num_disparities: 256,
        paths: 4,
        subpixel: Subpixel::None,
        uniqueness: 1.0,
        lr_check: None,
        median: false,
        ..StereoParams::sparse()
    };
    let want = gpucv::cpu::sgm_disparity(&left, &right, w, h, &params);
    let flat: Vec<usize> = (0..w * h).filter(|i| i % w >= 620).collect();
    let carried = flat.iter().filter(|&&i| want[i] == 20.0).count();
    assert!(
        carried > 0,
        "the reference's strip takes the background's disparity"
    );
    let differ = (0..w * h).filter(|&i| d[i] != want[i]).count();
    assert_eq!(differ, 0, "{differ} pixels differ from the CPU twin");
}

/// A context with the given kernel shape (and loop budget), checked to be that shape: on
/// lavapipe, which has subgroups of 8, every shape runs.
fn shaped(shape: KernelShape, loop_budget: Option<u32>) -> Gpu {
    let g = Gpu::with_options(GpuOptions {
        shape: Some(shape),
        loop_budget,
        ..Default::default()
    })
    .unwrap();
    assert_eq!(g.shape(), shape, "{:?}", g.shape_note());
    g
}

const SHAPES: [KernelShape; 3] = [
    KernelShape::Cpu,
    KernelShape::Subgroup,
    KernelShape::Workgroup,
];

/// The integer disparities of every kernel shape equal the CPU twin (census, the path
/// recurrence over 4 or 8 directions, winner takes all) exactly: odd and even disparity
/// counts, a minimum disparity, intensity-scaled P2, the symmetric census, every disparity
/// bucket the lanes shapes specialise for, and both of the CPU shape's ways of adding the
/// directions up.
#[test]
fn every_kernel_shape_equals_the_cpu_reference() {
    let exact = StereoParams {
        subpixel: Subpixel::None,
        uniqueness: 1.0,
        lr_check: None,
        median: false,
        ..StereoParams::sparse()
    };
    let cases = [
        (
            96,
            64,
            6,
            // The classic census (no noise threshold).
            StereoParams {
                num_disparities: 48,
                census: Census {
                    threshold: 0,
                    ..Census::new(9, 7)
                },
                ..exact
            },
        ),
        (
            80,
            48,
            9,
            StereoParams {
                num_disparities: 37,
                min_disparity: 3,
                paths: 4,
                p2_gradient: true,
                census: Census {
                    symmetric: true,
                    threshold: 3,
                    ..Census::new(5, 5)
                },
                ..exact
            },
        ),
        (
            160,
            40,
            20,
            StereoParams {
                num_disparities: 128,
                ..exact
            },
        ),
        (
            300,
            24,
            30,
            StereoParams {
                num_disparities: 256,
                p1: 7,
                p2: 90,
                ..exact
            },
        ),
        // P2 + census bits > 255: the CPU shape sums S as u16 pairs and chooses in a pass of
        // its own (below, each direction's path costs less their minimum fit a byte).
        (
            96,
            64,
            6,
            StereoParams {
                num_disparities: 32,
                p2: 260,
                paths: 4,
                ..exact
            },
        ),
    ];
    let gpus: Vec<Gpu> = SHAPES.iter().map(|&s| shaped(s, None)).collect();
    for (w, h, d_bg, params) in cases {
        let (left, right, gt, visible) = stereogram(w, h, d_bg);
        let want = gpucv::cpu::sgm_disparity(&left, &right, w, h, &params);
        // The reference itself finds the stereogram.
        assert!(exact_share(&want, &gt, &visible, 0.0) > 0.9, "{w}x{h}");
        for (g, shape) in gpus.iter().zip(SHAPES) {
            let got = run_on(g, w, h, &left, &right, &params);
            let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
            assert_eq!(
                differ, 0,
                "{shape:?} {w}x{h} {} disparities: {differ} pixels differ from the CPU",
                params.num_disparities
            );
        }
    }
}

/// Lines split over several dispatches (a small loop budget, as on Mesa 22's lavapipe) give
/// what one dispatch gives, in every shape, with row bands and the full post-processing.
#[test]
fn split_lines_and_bands_give_the_same_disparities_in_every_shape() {
    let (w, h) = (200usize, 90usize);
    let (left, right, _, _) = stereogram(w, h, 12);
    let params = StereoParams {
        num_disparities: 64,
        band_bytes: Some(200 * 64 * 2 * 40),
        ..StereoParams::sparse()
    };
    let whole = run_on(
        &shaped(KernelShape::Cpu, None),
        w,
        h,
        &left,
        &right,
        &params,
    );
    for shape in SHAPES {
        for budget in [None, Some(150)] {
            let got = run_on(&shaped(shape, budget), w, h, &left, &right, &params);
            let differ = got
                .iter()
                .zip(&whole)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(differ, 0, "{shape:?}, loop budget {budget:?}");
        }
    }
}

/// A device made without `Features::SUBGROUP` (an embedding app's, say) cannot run the subgroup
/// shape: asking for it gives the workgroup shape, says why, and the disparities are still the
/// CPU twin's.
#[test]
fn a_device_without_subgroups_falls_back_to_the_workgroup_shape() {
    let (device, queue) = crate::common::own_device();
    let g = Gpu::from_wgpu_with_options(
        device,
        queue,
        GpuOptions {
            shape: Some(KernelShape::Subgroup),
            ..Default::default()
        },
    );
    assert_eq!(g.subgroup_sizes(), None);
    assert_eq!(g.shape(), KernelShape::Workgroup);
    assert!(
        g.shape_note().is_some_and(|n| n.contains("subgroup")),
        "{:?}",
        g.shape_note()
    );
    let (w, h) = (64usize, 40usize);
    let (left, right, _, _) = stereogram(w, h, 5);
    let params = StereoParams {
        num_disparities: 24,
        subpixel: Subpixel::None,
        uniqueness: 1.0,
        lr_check: None,
        median: false,
        ..StereoParams::sparse()
    };
    let want = gpucv::cpu::sgm_disparity(&left, &right, w, h, &params);
    assert_eq!(run_on(&g, w, h, &left, &right, &params), want);
}

/// The 3x3 median of the post-processing equals a CPU median over the CPU twin's raw
/// disparities: the valid neighbours only (invalid ones, +inf, on the left edge here, and
/// those outside the image left out), the upper median of an even count, invalid centres
/// kept invalid.
#[test]
fn the_median_takes_the_valid_neighbours_only() {
    let raw = StereoParams {
        num_disparities: 40,
        min_disparity: 5,
        subpixel: Subpixel::None,
        uniqueness: 1.0,
        lr_check: None,
        median: false,
        ..StereoParams::sparse()
    };
    let (w, h) = (72, 40);
    // Noise over the stereogram so that the raw disparities vary from pixel to pixel.
    let (left, mut right, _, _) = stereogram(w, h, 12);
    let noise = crate::common::random(w, h, 1, 7).data;
    for (r, n) in right.iter_mut().zip(&noise) {
        *r = (*r + 0.6 * n).min(255.0);
    }
    let want_raw = gpucv::cpu::sgm_disparity(&left, &right, w, h, &raw);
    let mut want = vec![f32::INFINITY; w * h];
    for y in 0..h {
        for x in 0..w {
            if want_raw[y * w + x].is_infinite() {
                continue;
            }
            let mut v = Vec::new();
            for dy in -1i32..=1 {
                for dx in -1i32..=1 {
                    let (xx, yy) = (x as i32 + dx, y as i32 + dy);
                    if xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h {
                        let s = want_raw[yy as usize * w + xx as usize];
                        if s.is_finite() {
                            v.push(s);
                        }
                    }
                }
            }
            v.sort_by(f32::total_cmp);
            want[y * w + x] = v[v.len() / 2];
        }
    }
    assert!(want.iter().filter(|d| d.is_infinite()).count() >= 5 * h);
    let got = run(
        w,
        h,
        &left,
        &right,
        &StereoParams {
            median: true,
            ..raw
        },
    );
    let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} of {} pixels differ", w * h);
}

/// With a negative minimum disparity (the right view's disparity then reaches past the left
/// edge), an odd disparity count, 8 paths and the full post-processing (uniqueness, subpixel,
/// median, left-right check), every shape gives the same disparities bit for bit: the CPU
/// shape both with each direction's costs as bytes and, past a byte (P2 300), with S as u16
/// pairs.
#[test]
fn a_negative_minimum_disparity_gives_the_same_disparities_in_every_shape() {
    let (w, h) = (90usize, 40usize);
    let (left, right, gt, visible) = stereogram(w, h, 7);
    for p2 in [120, 300] {
        let params = StereoParams {
            min_disparity: -6,
            num_disparities: 37,
            p2,
            ..StereoParams::sparse()
        };
        let want = run_on(
            &shaped(KernelShape::Cpu, None),
            w,
            h,
            &left,
            &right,
            &params,
        );
        // The run finds the stereogram (integer truth, subpixel output).
        assert!(exact_share(&want, &gt, &visible, 0.5) > 0.8, "P2 {p2}");
        for shape in &SHAPES[1..] {
            let got = run_on(&shaped(*shape, None), w, h, &left, &right, &params);
            let differ = got
                .iter()
                .zip(&want)
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(differ, 0, "{shape:?}, P2 {p2}");
        }
    }
}
