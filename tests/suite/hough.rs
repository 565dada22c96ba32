//! Hough transforms against OpenCV on real edge maps (tests/data/make_hough_refs.py: cv2.Canny
//! of opencv-doc's sudoku.png and building.jpg, and cv2's lines and segments on them).

use crate::common::{data, gpu, gpu_of_shape, load};
use gpucv::hough::{hough_segments, HoughCircles, HoughLines, HoughLinesP, Line, Segment};
use gpucv::{Gpu, GpuImage, GpuOptions, Gray, KernelShape};

fn read_csv(name: &str) -> Vec<Vec<f64>> {
    std::fs::read_to_string(data(&format!("hough/{name}")))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn edges(name: &str) -> (Vec<f32>, u32, u32) {
    let img = load(&format!("hough/{name}_edges.png"));
    (img.data, img.width as u32, img.height as u32)
}

/// gpucv's lines against cv2.HoughLinesWithAccumulator's: on lavapipe they are the same list
/// (rho, theta and votes, in the same order), since the tables and the rounding are
/// OpenCV's. A GPU that fuses the vote's multiply-add may move a vote across a bin boundary,
/// so the assertion is the tolerance (each of cv2's lines found within 1 px and 1
/// degree with votes within 2, counts within 1 %) and at least 99 % of the lines identical.
fn check_lines(found: &[Line], want: &[Vec<f64>], what: &str) {
    let same = found
        .iter()
        .zip(want)
        .filter(|(l, w)| {
            l.rho == w[0] as f32 && l.theta == w[1] as f32 && f64::from(l.votes) == w[2]
        })
        .count();
    println!(
        "{what}: cv2 {} lines, gpucv {}, {same} identical in the same place",
        want.len(),
        found.len()
    );
    assert!(
        found.len().abs_diff(want.len()) * 100 <= want.len(),
        "{what}: {} lines against cv2's {}",
        found.len(),
        want.len()
    );
    for w in want {
        assert!(
            found.iter().any(|l| (f64::from(l.rho) - w[0]).abs() <= 1.0
                && (f64::from(l.theta) - w[1]).abs() <= 1f64.to_radians()
                && (f64::from(l.votes) - w[2]).abs() <= 2.0),
            "{what}: cv2's line {w:?} not found"
        );
    }
    assert!(
        same * 100 >= 99 * want.len(),
        "{what}: only {same} of {} lines identical",
        want.len()
    );
}

/// Both shapes of the votes (CPU adapters: an invocation per angle, no atomics; GPUs: lanes
/// over the points, atomics), and the CPU shape with its points split over dispatches of
/// 5,000 (as where a driver cuts long loops), give cv2's lines.
#[test]
fn hough_lines_match_opencv() {
    let split = Gpu::with_options(GpuOptions {
        shape: Some(KernelShape::Cpu),
        loop_budget: Some(5000),
        ..Default::default()
    })
    .unwrap();
    for g in [
        gpu_of_shape(KernelShape::Cpu),
        gpu_of_shape(KernelShape::Workgroup),
        split,
    ] {
        lines_match_opencv(&g);
    }
}

fn lines_match_opencv(g: &Gpu) {
    for (name, t) in [("sudoku", 150u32), ("building", 120)] {
        let (map, w, h) = edges(name);
        let img = GpuImage::<Gray>::from_slice(g, w, h, &map).unwrap();
        let theta = std::f64::consts::PI / 180.0;
        let found = g
            .hough_lines(&img, &HoughLines::new(1.0, theta, t))
            .unwrap();
        check_lines(&found, &read_csv(&format!("{name}_lines_t{t}.csv")), name);
        // A range of angles (0.5 to 2 radians).
        let p = HoughLines {
            min_theta: 0.5,
            max_theta: 2.0,
            ..HoughLines::new(1.0, theta, t)
        };
        let found = g.hough_lines(&img, &p).unwrap();
        assert!(found.iter().all(|l| (0.5..=2.0).contains(&l.theta)));
        let want = read_csv(&format!("{name}_lines_t{t}_range.csv"));
        check_lines(&found, &want, &format!("{name}, 0.5 to 2 rad"));
        // Strongest first.
        assert!(found.windows(2).all(|p| p[0].votes >= p[1].votes));
    }
}

/// The probabilistic transform visits the points in cv2's order with cv2's generator: the
/// segments are cv2.HoughLinesP's, exactly and in its order (host arithmetic, no GPU
/// rounding involved).
#[test]
fn hough_segments_match_opencv() {
    let g = gpu();
    for (name, t, length, gap) in [("sudoku", 80u32, 30.0, 10.0), ("building", 60, 40.0, 5.0)] {
        let (map, w, h) = edges(name);
        let p = HoughLinesP {
            min_line_length: length,
            max_line_gap: gap,
            ..HoughLinesP::new(1.0, std::f64::consts::PI / 180.0, t)
        };
        let want: Vec<Segment> = read_csv(&format!("{name}_segments_t{t}_l{length}_g{gap}.csv"))
            .iter()
            .map(|v| Segment {
                x1: v[0] as i32,
                y1: v[1] as i32,
                x2: v[2] as i32,
                y2: v[3] as i32,
            })
            .collect();
        let img = GpuImage::<Gray>::from_slice(g, w, h, &map).unwrap();
        let found = g.hough_lines_p(&img, &p).unwrap();
        println!("{name}: cv2 {} segments, gpucv {}", want.len(), found.len());
        assert_eq!(found, want, "{name}");
        assert_eq!(hough_segments(&map, w, h, &p).unwrap(), want);
    }
}

/// A synthetic map whose lines are known: a horizontal, a vertical and a diagonal line of
/// edge pixels give those three lines strongest (votes = their pixels) and segments that span
/// them; an empty map gives none.
#[test]
fn hough_finds_drawn_lines_and_nothing_in_an_empty_map() {
    let g = gpu();
    let (w, h) = (120u32, 90u32);
    let mut map = vec![0.0f32; (w * h) as usize];
    for x in 10..110 {
        map[(30 * w + x) as usize] = 255.0; // y = 30, 100 pixels
    }
    for y in 5..85 {
        map[(y * w + 70) as usize] = 255.0; // x = 70, 80 pixels
    }
    for k in 0..60 {
        map[((20 + k) * w + 20 + k) as usize] = 255.0; // x - y = 0, 60 pixels
    }
    let img = GpuImage::<Gray>::from_slice(g, w, h, &map).unwrap();
    let pi = std::f32::consts::PI;
    let lines = g
        .hough_lines(
            &img,
            &HoughLines::new(1.0, std::f64::consts::PI / 180.0, 50),
        )
        .unwrap();
    assert!(lines.len() >= 3, "{lines:?}");
    let near = |l: &Line, rho: f32, theta: f32| {
        (l.rho - rho).abs() <= 1.0 && (l.theta - theta).abs() < 0.02
    };
    // The horizontal line: theta pi/2, rho 30; the vertical: theta 0, rho 70; the diagonal:
    // theta 3 pi / 4, rho 0.
    assert!(
        near(&lines[0], 30.0, pi / 2.0) && lines[0].votes >= 100,
        "{:?}",
        lines[0]
    );
    assert!(
        near(&lines[1], 70.0, 0.0) && lines[1].votes >= 80,
        "{:?}",
        lines[1]
    );
    assert!(
        lines[2..]
            .iter()
            .any(|l| near(l, 0.0, 0.75 * pi) && l.votes >= 60),
        "{lines:?}"
    );
    let p = HoughLinesP {
        min_line_length: 50.0,
        max_line_gap: 2.0,
        ..HoughLinesP::new(1.0, std::f64::consts::PI / 180.0, 30)
    };
    let segs = g.hough_lines_p(&img, &p).unwrap();
    let spans = |s: &Segment, a: (i32, i32), b: (i32, i32)| {
        let (p, q) = ((s.x1, s.y1), (s.x2, s.y2));
        (p == a && q == b) || (p == b && q == a)
    };
    assert!(
        segs.iter().any(|s| spans(s, (10, 30), (109, 30))),
        "{segs:?}"
    );
    assert!(segs.iter().any(|s| spans(s, (70, 5), (70, 84))), "{segs:?}");
    assert!(
        segs.iter().any(|s| spans(s, (20, 20), (79, 79))),
        "{segs:?}"
    );
    let empty = GpuImage::<Gray>::from_slice(g, w, h, &vec![0.0; (w * h) as usize]).unwrap();
    assert!(g
        .hough_lines(&empty, &HoughLines::new(1.0, 0.01, 0))
        .unwrap()
        .is_empty());
    assert!(g.hough_lines_p(&empty, &p).unwrap().is_empty());
}

#[test]
fn hough_bad_input() {
    let g = gpu();
    let img = GpuImage::<Gray>::from_slice(g, 8, 8, &[0.0; 64]).unwrap();
    let err = |r: gpucv::Result<Vec<Line>>| r.unwrap_err().to_string();
    let theta = std::f64::consts::PI / 180.0;
    assert!(err(g.hough_lines(&img, &HoughLines::new(0.0, theta, 10))).contains("rho"));
    assert!(err(g.hough_lines(&img, &HoughLines::new(1.0, -1.0, 10))).contains("theta"));
    let reversed = HoughLines {
        min_theta: 2.0,
        max_theta: 1.0,
        ..HoughLines::new(1.0, theta, 10)
    };
    assert!(err(g.hough_lines(&img, &reversed)).contains("min_theta"));
    assert!(err(g.hough_lines(&img, &HoughLines::new(1e-6, theta, 10))).contains("coarser"));
    let p = HoughLinesP {
        max_line_gap: f64::NAN,
        ..HoughLinesP::new(1.0, theta, 10)
    };
    assert!(g
        .hough_lines_p(&img, &p)
        .unwrap_err()
        .to_string()
        .contains("gap"));
    assert!(
        hough_segments(&[0.0; 10], 8, 8, &HoughLinesP::new(1.0, theta, 10))
            .unwrap_err()
            .to_string()
            .contains("8x8")
    );
}

/// More peaks than the first run has room for (4,096): a noisy map at a low threshold, against
/// OpenCV's algorithm written out on the host here (the f32 tables, cvRound, the local
/// maxima and the order).
#[test]
fn hough_lines_with_many_peaks_match_a_host_reference() {
    let (w, h) = (160u32, 120u32);
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let map: Vec<f32> = (0..w * h)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            if s % 100 < 4 {
                255.0
            } else {
                0.0
            }
        })
        .collect();
    let theta = std::f64::consts::PI / 180.0;
    let threshold = 3u32;
    // The reference: 180 angles, 2 (w + h) + 1 distances.
    let (na, nr) = (180usize, (2 * (w + h) + 1) as usize);
    let irho = 1.0f32;
    let mut ang = 0.0f32;
    let table: Vec<(f32, f32)> = (0..na)
        .map(|_| {
            let a = f64::from(ang);
            ang += theta as f32;
            (
                (a.cos() * f64::from(irho)) as f32,
                (a.sin() * f64::from(irho)) as f32,
            )
        })
        .collect();
    let mut acc = vec![0u32; (na + 2) * (nr + 2)];
    for y in 0..h {
        for x in 0..w {
            if map[(y * w + x) as usize] != 0.0 {
                for (n, &(c, s)) in table.iter().enumerate() {
                    let r = (x as f32 * c + y as f32 * s).round_ties_even() as i64
                        + (nr as i64 - 1) / 2;
                    acc[(n + 1) * (nr + 2) + r as usize + 1] += 1;
                }
            }
        }
    }
    let mut want: Vec<(usize, u32)> = Vec::new();
    for r in 0..nr {
        for n in 0..na {
            let b = (n + 1) * (nr + 2) + r + 1;
            let v = acc[b];
            if v > threshold
                && v > acc[b - 1]
                && v >= acc[b + 1]
                && v > acc[b - nr - 2]
                && v >= acc[b + nr + 2]
            {
                want.push((n * nr + r, v));
            }
        }
    }
    want.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    assert!(
        want.len() > 4096,
        "{} peaks: the map must overflow the first run",
        want.len()
    );
    for g in [
        gpu_of_shape(KernelShape::Cpu),
        gpu_of_shape(KernelShape::Workgroup),
    ] {
        let img = GpuImage::<Gray>::from_slice(&g, w, h, &map).unwrap();
        let found = g
            .hough_lines(&img, &HoughLines::new(1.0, theta, threshold))
            .unwrap();
        assert_eq!(found.len(), want.len());
        for (l, &(bin, v)) in found.iter().zip(&want) {
            let (n, r) = (bin / nr, bin % nr);
            assert_eq!(l.votes, v);
            assert_eq!(l.rho, r as f32 - (nr - 1) as f32 * 0.5);
            assert_eq!(l.theta, n as f32 * theta as f32);
        }
    }
}

/// gpucv's circles against cv2.HoughCircles (HOUGH_GRADIENT) on opencv-doc's smarties.png
/// (its grey levels as cv2.imread reads them), for OpenCV's whole radius range, dp 2 with a
/// radius range, and the centres only. On lavapipe the lists are identical (Canny is
/// OpenCV's to the bit, and the votes' fixed point and the radius histogram are OpenCV's);
/// the assertion is the tolerance (each of cv2's circles within 2 px in centre and
/// radius, counts within 10 %) and at least 90 % of the circles identical, for GPUs that
/// round a vote's direction differently.
#[test]
fn hough_circles_match_opencv() {
    let g = gpu();
    let img = load("hough/smarties_gray.png");
    let gi =
        GpuImage::<Gray>::from_slice(g, img.width as u32, img.height as u32, &img.data).unwrap();
    for (tag, dp, min_r, max_r) in [
        ("default", 1.0, 0, 0),
        ("dp2_r10_40", 2.0, 10, 40),
        ("centres", 1.0, 0, -1),
    ] {
        let p = HoughCircles {
            param1: 100.0,
            param2: 30.0,
            min_radius: min_r,
            max_radius: max_r,
            ..HoughCircles::new(dp, 20.0)
        };
        let found = g.hough_circles(&gi, &p).unwrap();
        let want = read_csv(&format!("smarties_circles_{tag}.csv"));
        let same = found
            .iter()
            .zip(&want)
            .filter(|(c, w)| c.x == w[0] as f32 && c.y == w[1] as f32 && c.radius == w[2] as f32)
            .count();
        println!(
            "{tag}: cv2 {} circles, gpucv {}, {same} identical in the same place",
            want.len(),
            found.len()
        );
        assert!(
            found.len().abs_diff(want.len()) * 10 <= want.len(),
            "{tag}: {} against {}",
            found.len(),
            want.len()
        );
        for w in &want {
            assert!(
                found.iter().any(
                    |c| (f64::from(c.x) - w[0]).hypot(f64::from(c.y) - w[1]) <= 2.0
                        && (f64::from(c.radius) - w[2]).abs() <= 2.0
                ),
                "{tag}: cv2's circle {w:?} not found in {found:?}"
            );
        }
        assert!(
            same * 10 >= 9 * want.len(),
            "{tag}: {same} of {} identical",
            want.len()
        );
        if max_r < 0 {
            assert!(found.iter().all(|c| c.radius == 0.0));
        }
    }
}

/// Discs drawn at known centres and radii are found there (within a pixel), strongest (the
/// largest) first; a flat image has none.
#[test]
fn hough_circles_find_drawn_discs() {
    let g = gpu();
    let (w, h) = (200u32, 150u32);
    let discs = [
        (60.0f32, 70.0f32, 30.0f32),
        (145.0, 50.0, 20.0),
        (140.0, 110.0, 25.0),
    ];
    let img: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            let inside = discs.iter().any(|&(cx, cy, r)| (x - cx).hypot(y - cy) <= r);
            if inside {
                200.0
            } else {
                50.0
            }
        })
        .collect();
    let gi = GpuImage::<Gray>::from_slice(g, w, h, &img).unwrap();
    // (cv2.HoughCircles finds none of them above 20 votes either: a hard disc's gradients
    // point to a few directions, and its votes spread around the centre.)
    let p = HoughCircles {
        param1: 100.0,
        param2: 10.0,
        min_radius: 10,
        max_radius: 40,
        ..HoughCircles::new(1.0, 30.0)
    };
    let found = g.hough_circles(&gi, &p).unwrap();
    assert_eq!(found.len(), 3, "{found:?}");
    for &(cx, cy, r) in &discs {
        assert!(
            found
                .iter()
                .any(|c| (c.x - cx).hypot(c.y - cy) <= 1.0 && (c.radius - r).abs() <= 1.0),
            "disc ({cx}, {cy}, {r}) not in {found:?}"
        );
    }
    assert!(found.windows(2).all(|p| p[0].support >= p[1].support));
    let flat = GpuImage::<Gray>::from_slice(g, w, h, &vec![90.0; (w * h) as usize]).unwrap();
    assert!(g.hough_circles(&flat, &p).unwrap().is_empty());
    // Bad parameters.
    for (bad, what) in [
        (HoughCircles { dp: 0.0, ..p }, "dp"),
        (
            HoughCircles {
                min_dist: -1.0,
                ..p
            },
            "min_dist",
        ),
        (
            HoughCircles {
                param1: f64::NAN,
                ..p
            },
            "param1",
        ),
        (HoughCircles { param2: 0.0, ..p }, "param2"),
    ] {
        let msg = g.hough_circles(&gi, &bad).unwrap_err().to_string();
        assert!(msg.contains(what), "{what}: {msg}");
    }
}
