//! Camera calibration against OpenCV on opencv-doc's left01..left14.jpg
//! (tests/data/make_calib_refs.py): chessboard corners, cornerSubPix, calibrateCamera.

use crate::common::{data, gpu, load};
use gpucv::calib::{board_points, calibrate_camera, SubPix};
use gpucv::{GpuImage, Gray};

const VIEWS: [u32; 13] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14];

fn rows(name: &str) -> Vec<Vec<f64>> {
    std::fs::read_to_string(data(&format!("calib/{name}")))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect())
        .collect()
}

/// The board's corners in a left view: found, then refined as the references were (11x11
/// window).
fn corners(view: u32) -> (Vec<[f64; 2]>, (u32, u32)) {
    corners_of("left", view)
}

fn corners_of(side: &str, view: u32) -> (Vec<[f64; 2]>, (u32, u32)) {
    let g = gpu();
    let img = load(&format!("calib/{side}{view:02}.jpg"));
    let grey: Vec<f32> = if img.channels == 1 {
        img.data.clone()
    } else {
        img.data
            .chunks(img.channels)
            .map(|p| (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]).round())
            .collect()
    };
    let (w, h) = (img.width as u32, img.height as u32);
    let up = GpuImage::<Gray>::from_slice(g, w, h, &grey).unwrap();
    let found = g
        .find_chessboard_corners(&up, (9, 6))
        .unwrap()
        .unwrap_or_else(|| panic!("{side}{view:02}: no board found"));
    let refined = g.corner_sub_pix(&up, &found, &SubPix::new(11)).unwrap();
    (
        refined
            .iter()
            .map(|p| [f64::from(p[0]), f64::from(p[1])])
            .collect(),
        (w, h),
    )
}

/// Every view's 54 corners within 0.1 px of cv2's (after cornerSubPix on both sides), in
/// cv2's order.
#[test]
fn chessboard_corners_match_opencv() {
    let mut worst = 0.0f64;
    for v in VIEWS {
        let (got, _) = corners(v);
        let want = rows(&format!("left{v:02}_corners.csv"));
        assert_eq!(got.len(), want.len(), "left{v:02}");
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            let d = (a[0] - b[0]).hypot(a[1] - b[1]);
            worst = worst.max(d);
            assert!(
                d <= 0.1,
                "left{v:02} corner {i}: {a:?} against cv2's {b:?} ({d:.3} px)"
            );
        }
    }
    println!("worst corner distance from cv2's: {worst:.4} px");
}

/// calibrateCamera of cv2's own corners: K and the distortion within 1% of cv2's (the
/// distortion coefficients within 1% of the largest's magnitude), the RMS within 0.05 px;
/// and of gpucv's corners: the RMS within 0.05 px of cv2's.
#[test]
fn calibration_matches_opencv() {
    let want = rows("calibration.csv");
    let (rms, k, dist) = (want[0][0], &want[1], &want[2]);
    let board = board_points((9, 6), 25.0);
    let objects: Vec<Vec<[f64; 3]>> = VIEWS.iter().map(|_| board.clone()).collect();
    let theirs: Vec<Vec<[f64; 2]>> = VIEWS
        .iter()
        .map(|v| {
            rows(&format!("left{v:02}_corners.csv"))
                .iter()
                .map(|p| [p[0], p[1]])
                .collect()
        })
        .collect();
    let cal = calibrate_camera(&objects, &theirs, (640, 480)).unwrap();
    let got_k = [
        cal.camera.k[0][0],
        cal.camera.k[1][1],
        cal.camera.k[0][2],
        cal.camera.k[1][2],
    ];
    let d = cal.camera.dist;
    let got_d = [d.k1, d.k2, d.p1, d.p2, d.k3];
    println!(
        "gpucv on cv2's corners: rms {} K {got_k:?} dist {got_d:?}",
        cal.rms
    );
    println!("cv2: rms {rms} K {k:?} dist {dist:?}");
    for (a, b) in got_k.iter().zip(k) {
        assert!((a - b).abs() <= 0.01 * b.abs(), "K {a} against cv2's {b}");
    }
    let big = dist.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in got_d.iter().zip(dist) {
        assert!(
            (a - b).abs() <= 0.01 * big,
            "distortion {a} against cv2's {b}"
        );
    }
    assert!(
        (cal.rms - rms).abs() <= 0.05,
        "rms {} against cv2's {rms}",
        cal.rms
    );
    let ours: Vec<Vec<[f64; 2]>> = VIEWS.iter().map(|&v| corners(v).0).collect();
    let own = calibrate_camera(&objects, &ours, (640, 480)).unwrap();
    println!("gpucv end to end: rms {} K {:?}", own.rms, own.camera.k);
    assert!(
        (own.rms - rms).abs() <= 0.05,
        "rms {} against cv2's {rms}",
        own.rms
    );
}

#[test]
fn calibration_rejects_bad_input() {
    let board = board_points((9, 6), 25.0);
    let pts: Vec<[f64; 2]> = board.iter().map(|p| [p[0], p[1]]).collect();
    let two = calibrate_camera(
        &[board.clone(), board.clone()],
        &[pts.clone(), pts.clone()],
        (640, 480),
    );
    assert!(two
        .unwrap_err()
        .to_string()
        .contains("at least 3 usable views"));
    let short = calibrate_camera(
        &[board.clone(), board.clone(), board.clone()],
        &[pts.clone(), pts.clone(), pts[..10].to_vec()],
        (640, 480),
    );
    assert!(short.unwrap_err().to_string().contains("view 2"));
    // A blank image has no board.
    let g = gpu();
    let blank = GpuImage::<Gray>::from_slice(g, 64, 48, &vec![128.0; 64 * 48]).unwrap();
    assert_eq!(g.find_chessboard_corners(&blank, (9, 6)).unwrap(), None);
    assert!(g.find_chessboard_corners(&blank, (1, 6)).is_err());
}

/// stereoCalibrate with each camera's intrinsics fixed, against cv2's on the same corners
/// (cv2's, refined as the references were) and intrinsics: R within 1e-4 (entries), T within
/// 1% of its length, the RMS within 0.05 px; and end to end on gpucv's corners and
/// calibrations, the RMS within 0.05 px of cv2's.
#[test]
fn stereo_calibration_matches_opencv() {
    use gpucv::calib::stereo_calibrate;
    let want = rows("stereo.csv");
    let (rms, r, t) = (want[0][0], &want[1], &want[2]);
    let board = board_points((9, 6), 25.0);
    let objects: Vec<Vec<[f64; 3]>> = VIEWS.iter().map(|_| board.clone()).collect();
    let theirs = |side: &str| -> Vec<Vec<[f64; 2]>> {
        VIEWS
            .iter()
            .map(|v| {
                rows(&format!("{side}{v:02}_corners.csv"))
                    .iter()
                    .map(|p| [p[0], p[1]])
                    .collect()
            })
            .collect()
    };
    let (l, rt) = (theirs("left"), theirs("right"));
    let cal_l = calibrate_camera(&objects, &l, (640, 480)).unwrap();
    let cal_r = calibrate_camera(&objects, &rt, (640, 480)).unwrap();
    let found = stereo_calibrate(&objects, &l, &rt, &cal_l.camera, &cal_r.camera).unwrap();
    println!("gpucv: rms {} R {:?} T {:?}", found.rms, found.r, found.t);
    println!("cv2: rms {rms} R {r:?} T {t:?}");
    for (a, b) in found.r.iter().flatten().zip(r) {
        assert!((a - b).abs() <= 1e-4, "R {a} against cv2's {b}");
    }
    let len = t.iter().map(|v| v * v).sum::<f64>().sqrt();
    for (a, b) in found.t.iter().zip(t) {
        assert!((a - b).abs() <= 0.01 * len, "T {a} against cv2's {b}");
    }
    assert!(
        (found.rms - rms).abs() <= 0.05,
        "rms {} against {rms}",
        found.rms
    );
    // The epipolar constraint on the corners with the lens taken out: x_r' F x_l ~ 0. The
    // distance of each right corner from its left corner's line: the median asserted within
    // 0.3 px (0.10 measured, as with cv2's F; the worst, 3.76 px, is cv2's worst too).
    let f = found.f;
    let mut dists = Vec::new();
    for (a, b) in l.iter().flatten().zip(rt.iter().flatten()) {
        let a = cal_l.camera.undistort_point(*a);
        let b = cal_r.camera.undistort_point(*b);
        let line = [
            f[0][0] * a[0] + f[0][1] * a[1] + f[0][2],
            f[1][0] * a[0] + f[1][1] * a[1] + f[1][2],
            f[2][0] * a[0] + f[2][1] * a[1] + f[2][2],
        ];
        dists.push((line[0] * b[0] + line[1] * b[1] + line[2]).abs() / line[0].hypot(line[1]));
    }
    dists.sort_by(f64::total_cmp);
    let median = dists[dists.len() / 2];
    println!(
        "distance from the epipolar line: median {median:.3} px, worst {:.3}",
        dists[dists.len() - 1]
    );
    assert!(
        median <= 0.3,
        "the corners' median distance from their lines is {median} px"
    );
    let ours = |side: &str| -> Vec<Vec<[f64; 2]>> {
        VIEWS.iter().map(|&v| corners_of(side, v).0).collect()
    };
    let (ol, or) = (ours("left"), ours("right"));
    let own_l = calibrate_camera(&objects, &ol, (640, 480)).unwrap();
    let own_r = calibrate_camera(&objects, &or, (640, 480)).unwrap();
    let own = stereo_calibrate(&objects, &ol, &or, &own_l.camera, &own_r.camera).unwrap();
    println!("gpucv end to end: rms {} T {:?}", own.rms, own.t);
    assert!(
        (own.rms - rms).abs() <= 0.05,
        "rms {} against {rms}",
        own.rms
    );
}

/// The board is found on an image of 0..1 values as on 0..255 (the junction test's contrast is
/// relative to the image's range), the same corners to 1e-3 px; where the driver stops long
/// loops a window too large for its budget is an error, not a silently short iteration.
#[test]
fn chessboard_scale_and_loop_budget() {
    let g = gpu();
    let img = load("calib/left03.jpg");
    assert_eq!(img.channels, 1, "opencv-doc's views are grey JPEGs");
    let grey = img.data.clone();
    let (w, h) = (img.width as u32, img.height as u32);
    let full = GpuImage::<Gray>::from_slice(g, w, h, &grey).unwrap();
    let unit: Vec<f32> = grey.iter().map(|v| v / 255.0).collect();
    let unit = GpuImage::<Gray>::from_slice(g, w, h, &unit).unwrap();
    let a = g.find_chessboard_corners(&full, (9, 6)).unwrap().unwrap();
    let b = g.find_chessboard_corners(&unit, (9, 6)).unwrap().unwrap();
    for (p, q) in a.iter().zip(&b) {
        assert!(
            (p[0] - q[0]).abs() <= 1e-3 && (p[1] - q[1]).abs() <= 1e-3,
            "{p:?} against {q:?}"
        );
    }
    let budget = gpucv::Gpu::with_options(gpucv::GpuOptions {
        loop_budget: Some(5000),
        ..Default::default()
    })
    .unwrap();
    let up = GpuImage::<Gray>::from_slice(&budget, w, h, &grey).unwrap();
    let err = budget
        .corner_sub_pix(
            &up,
            &a,
            &SubPix {
                max_iter: Some(100),
                ..SubPix::new(11)
            },
        )
        .unwrap_err();
    assert!(err.to_string().contains("stops loops"), "{err}");
    assert!(budget.corner_sub_pix(&up, &a, &SubPix::new(2)).is_ok());
}
