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

/// The board's corners in a view: found, then refined as the references were (11x11 window).
fn corners(view: u32) -> (Vec<[f64; 2]>, (u32, u32)) {
    let g = gpu();
    let img = load(&format!("calib/left{view:02}.jpg"));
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
        .unwrap_or_else(|| panic!("left{view:02}: no board found"));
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
