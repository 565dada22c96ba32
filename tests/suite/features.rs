//! Corner responses against cv2.cornerMinEigenVal / cv2.cornerHarris (float input) and
//! goodFeaturesToTrack against cv2.goodFeaturesToTrack (8-bit input), OpenCV 5.1.

use crate::common::{data, download_gray, gpu, load, opencv, upload_gray};
use gpucv::features::{GoodFeatures, Response};

#[test]
fn corner_responses_match_opencv() {
    let g = gpu();
    let img = upload_gray(&load("camera_128x96.png"));
    for block in [3u32, 5] {
        let mut rec = g.recorder();
        let eig = rec
            .corner_response(&img, block, Response::MinEigen)
            .unwrap();
        let har = rec
            .corner_response(&img, block, Response::Harris { k: 0.04 })
            .unwrap();
        rec.submit().unwrap();
        for (out, name) in [(eig, "mineigen"), (har, "harris")] {
            let ours = download_gray(&out);
            let cv = opencv(&format!("camera_{name}_b{block}"));
            let scale = cv.data.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            let worst = ours
                .data
                .iter()
                .zip(&cv.data)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            // f32 sums in another order: within 1e-5 of the largest response.
            assert!(
                worst <= 1e-5 * scale,
                "{name} block {block}: max |diff| {worst} of {scale}"
            );
        }
    }
}

#[test]
fn good_features_to_track_picks_opencvs_corners() {
    let g = gpu();
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("opencv/manifest.json")).unwrap())
            .unwrap();
    let refs = &manifest["good_features_camera256"];
    let img = upload_gray(&load("camera_256.png"));
    for (name, response) in [
        ("shi_tomasi", Response::MinEigen),
        ("harris", Response::Harris { k: 0.04 }),
    ] {
        let params = GoodFeatures {
            max_corners: 200,
            quality_level: 0.01,
            min_distance: 10.0,
            block_size: 3,
            response,
        };
        let ours = g.good_features_to_track(&img, &params).unwrap();
        let cv: Vec<(f32, f32)> = refs["corners"][name]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32))
            .collect();
        let same = cv
            .iter()
            .filter(|(x, y)| ours.iter().any(|c| c.x == *x && c.y == *y))
            .count();
        println!(
            "{name}: {same} of {} OpenCV corners, {} returned",
            cv.len(),
            ours.len()
        );
        // OpenCV's 8-bit path scales the response by 1/255^2 and rounds differently, which
        // may swap near-ties; at least 97 % of its corners must be ours too, in about the
        // same number.
        assert!(
            same * 100 >= cv.len() * 97,
            "{name}: {same} of OpenCV's {} corners found ({} returned)",
            cv.len(),
            ours.len()
        );
        assert!(ours.len().abs_diff(cv.len()) * 100 <= cv.len() * 3);
        // Best first, and no two closer than the minimum distance.
        assert!(ours.windows(2).all(|p| p[0].response >= p[1].response));
        for (i, a) in ours.iter().enumerate() {
            for b in &ours[..i] {
                assert!((a.x - b.x).hypot(a.y - b.y) >= 10.0);
            }
        }
    }
}

#[test]
fn corner_bad_input_is_a_typed_error() {
    let g = gpu();
    let img = upload_gray(&load("coins_128x96.png"));
    let mut rec = g.recorder();
    let e = rec
        .corner_response(&img, 4, Response::MinEigen)
        .unwrap_err();
    assert!(e.to_string().contains("odd, 3 to 7"), "{e}");
    let bad = GoodFeatures {
        quality_level: 1.5,
        ..GoodFeatures::default()
    };
    assert!(g.good_features_to_track(&img, &bad).is_err());
}
