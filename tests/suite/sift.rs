//! SIFT against cv2.SIFT_create() 5.1 on the same images (tests/data/sift, made once by
//! tests/data/make_sift_refs.py), and the exact properties of its options.

use crate::common::*;
use gpucv::features::{KeyPoint, Sift, SiftFeatures, SIFT_DIMS};
use gpucv::{Gpu, KernelShape};

struct Reference {
    keypoints: Vec<KeyPoint>,
    descriptors: Vec<f32>,
}

/// Keypoints of a reference CSV (x,y,size,angle,response,octave).
fn keypoints_csv(file: &str) -> Vec<KeyPoint> {
    let text = std::fs::read_to_string(data(file)).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            KeyPoint {
                x: v[0] as f32,
                y: v[1] as f32,
                size: v[2] as f32,
                angle: v[3] as f32,
                response: v[4] as f32,
                octave: v[5] as i32,
            }
        })
        .collect()
}

fn reference(name: &str) -> Reference {
    let keypoints = keypoints_csv(&format!("sift/{name}.csv"));
    let desc = load(&format!("sift/{name}_desc.png"));
    assert_eq!((desc.width, desc.height), (SIFT_DIMS, keypoints.len()));
    Reference {
        keypoints,
        descriptors: desc.data,
    }
}

/// A grey test image uploaded to `g`.
fn upload_to(g: &Gpu, image: &str) -> gpucv::GpuImage<gpucv::Gray> {
    let img = load(image);
    gpucv::GpuImage::from_slice(g, img.width as u32, img.height as u32, &img.data).unwrap()
}

fn sift_of(image: &str, params: &Sift) -> SiftFeatures {
    gpu().sift(&upload_gray(&load(image)), params).unwrap()
}

/// For each of cv2's keypoints, ours at the same place (0.01 px), size (0.1%), octave and
/// layer, sub-layer byte (within 1: it rounds the sub-layer offset) and angle (0.1 degree);
/// returns the pairs (cv2's index, ours).
fn agreeing(ours: &SiftFeatures, cv: &Reference) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for (i, r) in cv.keypoints.iter().enumerate() {
        let hit = ours.keypoints.iter().position(|k| {
            let da = (k.angle - r.angle + 540.0).rem_euclid(360.0) - 180.0;
            (k.x - r.x).abs() < 0.01
                && (k.y - r.y).abs() < 0.01
                && (k.size / r.size - 1.0).abs() < 1e-3
                && k.octave & 0xffff == r.octave & 0xffff
                && ((k.octave >> 16) - (r.octave >> 16)).abs() <= 1
                && da.abs() < 0.1
        });
        if let Some(j) = hit {
            pairs.push((i, j));
        }
    }
    pairs
}

/// Every agreeing keypoint's descriptor within `max_diff` of cv2's in every value, and within
/// an L2 distance of `max_l2` (descriptors have norm ~512).
fn check_descriptors(ours: &SiftFeatures, cv: &Reference, pairs: &[(usize, usize)]) {
    let mut exact = 0;
    let (mut worst_diff, mut worst_l2) = (0f32, 0f32);
    for &(i, j) in pairs {
        let a = &cv.descriptors[i * SIFT_DIMS..(i + 1) * SIFT_DIMS];
        let b = ours.descriptor(j);
        let diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max);
        let l2 = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f32>()
            .sqrt();
        worst_diff = worst_diff.max(diff);
        worst_l2 = worst_l2.max(l2);
        exact += usize::from(diff == 0.0);
    }
    println!(
        "{exact} of {} agreeing descriptors equal to cv2's; worst value {worst_diff}, worst L2 {worst_l2:.3}",
        pairs.len()
    );
    // Histogram sums run in another order on the GPU: a value whose unrounded value lies
    // within float error of a half may round the other way.
    assert!(
        worst_diff <= 2.0,
        "a descriptor value differs by {worst_diff}"
    );
    assert!(
        worst_l2 <= 3.0,
        "a descriptor is {worst_l2} from cv2's (L2)"
    );
}

/// Both shapes of the description (the CPU's: an invocation a point; the GPU's: a workgroup a
/// candidate) against cv2.
fn check_against_opencv(image: &str, name: &str, params: &Sift) {
    for shape in [KernelShape::Cpu, KernelShape::Workgroup] {
        let g = gpu_of_shape(shape);
        let ours = g.sift(&upload_to(&g, image), params).unwrap();
        println!("{name}, {shape:?} shape:");
        check_features_against_opencv(&ours, name);
    }
}

fn check_features_against_opencv(ours: &SiftFeatures, name: &str) {
    let cv = reference(name);
    let pairs = agreeing(ours, &cv);
    let n = cv.keypoints.len();
    // cv2 and gpucv find the same keypoints: 99% of cv2's at the same place, size, octave
    // and angle, and no more than 1% more of gpucv's own.
    assert!(
        pairs.len() * 100 >= n * 99,
        "{name}: {} of cv2's {n} keypoints found",
        pairs.len()
    );
    assert!(
        ours.keypoints.len() * 100 <= n * 101,
        "{name}: {} keypoints against cv2's {n}",
        ours.keypoints.len()
    );
    for &(i, j) in &pairs {
        let (r, k) = (&cv.keypoints[i], &ours.keypoints[j]);
        assert!(
            (k.response / r.response - 1.0).abs() < 1e-3,
            "{name}: response {} against {}",
            k.response,
            r.response
        );
    }
    check_descriptors(ours, &cv, &pairs);
    assert_eq!(ours.descriptors.len(), ours.keypoints.len() * SIFT_DIMS);
}

/// The largest difference of a value and the largest L2 distance between two sets of rows of
/// 128.
fn worst_differences(a: &[f32], b: &[f32]) -> (f32, f32) {
    assert_eq!(a.len(), b.len());
    let (mut diff, mut l2) = (0f32, 0f32);
    for (x, y) in a.chunks(SIFT_DIMS).zip(b.chunks(SIFT_DIMS)) {
        let d = x.iter().zip(y).map(|(p, q)| (p - q).abs());
        diff = diff.max(d.clone().fold(0.0, f32::max));
        l2 = l2.max(d.map(|v| v * v).sum::<f32>().sqrt());
    }
    (diff, l2)
}

/// `sift_compute` on cv2's own keypoints gives cv2's descriptors (the doubled scale space,
/// every octave: each keypoint's octave and layer unpacked as OpenCV's), and on cv2.ORB's
/// keypoints cv2.SIFT.compute's (tests/data/sift/NAME_orb_sift_desc.png: a scale space from
/// the undoubled image, the octave the ORB level, layer 0), each row in the keypoints' order;
/// within the bounds of detection's descriptors (a value may round the other way).
#[test]
fn sift_compute_describes_given_keypoints_as_opencv() {
    // The CPU shape sums each histogram in OpenCV's order, so that on cv2's own keypoints a
    // value may differ only where exp or the square root rounds differently: within 1 (seen:
    // 0). The GPU shape's fixed-point sums run in any order: within 2 (seen: 1).
    for (shape, within) in [(KernelShape::Cpu, 1.0), (KernelShape::Workgroup, 2.0)] {
        println!("{shape:?} shape:");
        compute_as_opencv(&gpu_of_shape(shape), within);
    }
}

fn compute_as_opencv(g: &Gpu, within: f32) {
    for (name, image) in [
        ("camera_256", "camera_256.png"),
        ("astronaut_256", "astronaut_256_gray.png"),
    ] {
        let img = upload_to(g, image);
        let cv = reference(name);
        let got = g
            .sift_compute(&img, &cv.keypoints, &Sift::default())
            .unwrap();
        let (diff, l2) = worst_differences(&got, &cv.descriptors);
        println!("{name}: cv2's keypoints, worst value {diff}, worst L2 {l2:.3}");
        assert!(diff <= within && l2 <= 3.0, "{name}: {diff} / {l2}");
        let orb = keypoints_csv(&format!("sift/{name}_orb.csv"));
        let want = load(&format!("sift/{name}_orb_sift_desc.png"));
        assert_eq!((want.width, want.height), (SIFT_DIMS, orb.len()));
        let got = g.sift_compute(&img, &orb, &Sift::default()).unwrap();
        let (diff, l2) = worst_differences(&got, &want.data);
        println!("{name}: cv2.ORB's keypoints, worst value {diff}, worst L2 {l2:.3}");
        assert!(diff <= 2.0 && l2 <= 3.0, "{name} (ORB): {diff} / {l2}");
        // The rows follow the keypoints: reversed keypoints, reversed rows.
        let reversed: Vec<KeyPoint> = orb.iter().rev().copied().collect();
        let back = g.sift_compute(&img, &reversed, &Sift::default()).unwrap();
        for (i, row) in back.chunks(SIFT_DIMS).enumerate() {
            let j = orb.len() - 1 - i;
            assert_eq!(row, &got[j * SIFT_DIMS..(j + 1) * SIFT_DIMS], "row {i}");
        }
    }
    // Keypoints SIFT's pyramid does not hold are refused, each by what is wrong.
    let img = upload_to(g, "camera_256.png");
    let k = KeyPoint {
        x: 10.0,
        y: 10.0,
        size: 3.0,
        angle: 0.0,
        response: 0.0,
        octave: 0,
    };
    assert!(g
        .sift_compute(&img, &[], &Sift::default())
        .unwrap()
        .is_empty());
    for (octave, what) in [(254, "octave -2"), (6 << 8, "layer 6"), (9, "octave 9")] {
        let e = g
            .sift_compute(&img, &[KeyPoint { octave, ..k }], &Sift::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{what}: {e}");
    }
}

#[test]
fn sift_matches_opencv_on_camera() {
    check_against_opencv("camera_256.png", "camera_256", &Sift::default());
}

#[test]
fn sift_matches_opencv_on_astronaut() {
    check_against_opencv("astronaut_256_gray.png", "astronaut_256", &Sift::default());
}

#[test]
fn sift_nfeatures_keeps_opencvs_strongest() {
    let params = Sift {
        nfeatures: 100,
        ..Sift::default()
    };
    check_against_opencv("camera_256.png", "camera_256_n100", &params);
    let ours = sift_of("camera_256.png", &params);
    assert_eq!(ours.keypoints.len(), 100);
}

#[test]
fn sift_keypoints_come_sorted_and_distinct() {
    let f = sift_of("camera_256.png", &Sift::default());
    for w in f.keypoints.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert!((a.x, a.y) <= (b.x, b.y), "{a:?} before {b:?}");
        assert!(
            !(a.x == b.x && a.y == b.y && a.size == b.size && a.angle == b.angle),
            "duplicate {a:?}"
        );
    }
}

#[test]
fn root_sift_is_the_square_root_of_the_l1_normalised_descriptor() {
    let plain = sift_of("camera_256.png", &Sift::default());
    let root = sift_of(
        "camera_256.png",
        &Sift {
            root_sift: true,
            ..Sift::default()
        },
    );
    assert_eq!(plain.keypoints, root.keypoints);
    for i in 0..plain.keypoints.len() {
        let (p, r) = (plain.descriptor(i), root.descriptor(i));
        let sum: f32 = p.iter().sum();
        for (a, b) in p.iter().zip(r) {
            assert!(((a / sum).sqrt() - b).abs() < 1e-5, "{a} / {sum} -> {b}");
        }
        // Hence unit L2 norm.
        let n2: f32 = r.iter().map(|v| v * v).sum();
        assert!((n2 - 1.0).abs() < 1e-4, "{n2}");
    }
}

#[test]
fn sift_of_a_flat_or_tiny_image_is_empty() {
    let g = gpu();
    let flat = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 64, 48, &[90.0; 64 * 48]).unwrap();
    let f = g.sift(&flat, &Sift::default()).unwrap();
    assert!(f.keypoints.is_empty() && f.descriptors.is_empty());
    let tiny = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 4, 3, &[1.0; 12]).unwrap();
    assert!(g
        .sift(&tiny, &Sift::default())
        .unwrap()
        .keypoints
        .is_empty());
}

#[test]
fn sift_rejects_parameters_it_cannot_honour() {
    let g = gpu();
    let img = upload_gray(&load("coins_128x96.png"));
    for (params, word) in [
        (
            Sift {
                n_octave_layers: 0,
                ..Sift::default()
            },
            "layers",
        ),
        (
            Sift {
                n_octave_layers: 6,
                ..Sift::default()
            },
            "layers",
        ),
        (
            Sift {
                sigma: 4.0,
                ..Sift::default()
            },
            "taps",
        ),
        (
            Sift {
                contrast_threshold: f32::NAN,
                ..Sift::default()
            },
            "above 0",
        ),
    ] {
        let e = g.sift(&img, &params).expect_err("an error").to_string();
        assert!(e.contains(word), "{e}");
    }
}

/// A known homography (rotation by 15 degrees and scale 0.9 about the centre, a slight
/// perspective) and `img` warped by it on the host: out(p) = img(H^-1 p), bilinear, 0 outside.
pub(crate) fn warped_view(img: &gpucv::cpu::CpuImage) -> ([[f64; 3]; 3], Vec<f32>) {
    let (w, h) = (img.width as f64, img.height as f64);
    let (c, s) = (
        15f64.to_radians().cos() * 0.9,
        15f64.to_radians().sin() * 0.9,
    );
    let m = gpucv::glam::DMat3::from_cols_array(&[c, s, 2e-4, -s, c, 1e-4, 0.0, 0.0, 1.0]);
    let centre = gpucv::glam::DMat3::from_translation(gpucv::glam::DVec2::new(-w / 2.0, -h / 2.0));
    let hm = centre.inverse() * m * centre;
    let inv = hm.inverse();
    let mut out = vec![0f32; img.width * img.height];
    for y in 0..img.height {
        for x in 0..img.width {
            let p = inv * gpucv::glam::DVec3::new(x as f64, y as f64, 1.0);
            let (sx, sy) = (p.x / p.z, p.y / p.z);
            if sx < 0.0 || sy < 0.0 || sx > w - 1.0 || sy > h - 1.0 {
                continue;
            }
            let (x0, y0) = (sx.floor() as usize, sy.floor() as usize);
            let (x1, y1) = ((x0 + 1).min(img.width - 1), (y0 + 1).min(img.height - 1));
            let (fx, fy) = (sx - x0 as f64, sy - y0 as f64);
            let at = |xx: usize, yy: usize| f64::from(img.data[yy * img.width + xx]);
            let v = (1.0 - fy) * ((1.0 - fx) * at(x0, y0) + fx * at(x1, y0))
                + fy * ((1.0 - fx) * at(x0, y1) + fx * at(x1, y1));
            out[y * img.width + x] = v.round() as f32;
        }
    }
    let rows = hm.transpose().to_cols_array_2d();
    let n = rows[2][2];
    (rows.map(|r| r.map(|v| v / n)), out)
}

/// Mean distance between the image corners mapped by two homographies.
pub(crate) fn corner_error(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3], w: f64, h: f64) -> f64 {
    [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]
        .iter()
        .map(|&p| {
            let (pa, pb) = (
                gpucv::geometry::apply_homography(a, p),
                gpucv::geometry::apply_homography(b, p),
            );
            ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2)).sqrt()
        })
        .sum::<f64>()
        / 4.0
}

#[test]
fn relate_views_recovers_a_known_homography() {
    let img = load("astronaut_256_gray.png");
    let (truth, warped) = warped_view(&img);
    let g = gpu();
    let b = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 256, 256, &warped).unwrap();
    let rel = g
        .relate_views(&upload_gray(&img), &b, &gpucv::features::Relate::default())
        .unwrap();
    let err = corner_error(&rel.h, &truth, 256.0, 256.0);
    // The corners of the view within half a pixel of where the true homography puts them.
    assert!(err < 0.5, "corner error {err} px; H = {:?}", rel.h);
    assert!(rel.inlier_count() >= 100, "{} inliers", rel.inlier_count());
    // Inliers are matches the true homography maps within RANSAC's 3 px.
    for (k, &(i, j)) in rel.matches.iter().enumerate() {
        if rel.inliers[k] {
            let (pa, pb) = (&rel.keypoints.0[i], &rel.keypoints.1[j]);
            let p = gpucv::geometry::apply_homography(&truth, [pa.x.into(), pa.y.into()]);
            let d = ((p[0] - f64::from(pb.x)).powi(2) + (p[1] - f64::from(pb.y)).powi(2)).sqrt();
            assert!(d < 3.5, "inlier {k} is {d} px off the truth");
        }
    }
}

#[test]
fn relate_views_refuses_views_that_do_not_overlap() {
    let g = gpu();
    let a = upload_gray(&load("astronaut_256_gray.png"));
    let b = upload_gray(&random(256, 256, 1, 7));
    let e = g
        .relate_views(&a, &b, &gpucv::features::Relate::default())
        .expect_err("noise and a photograph share no homography")
        .to_string();
    assert!(e.contains("overlap"), "{e}");
    let flat = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 64, 64, &[5.0; 64 * 64]).unwrap();
    let e = g
        .relate_views(&a, &flat, &gpucv::features::Relate::default())
        .expect_err("a flat image has no features")
        .to_string();
    assert!(e.contains("the second image has 0 keypoints"), "{e}");
}

fn orb_reference(name: &str) -> Vec<KeyPoint> {
    keypoints_csv(&format!("sift/{name}_orb.csv"))
}

#[test]
fn orb_keypoints_follow_cv2() {
    for (image, name) in [
        ("camera_256.png", "camera_256"),
        ("astronaut_256_gray.png", "astronaut_256"),
    ] {
        let cv = orb_reference(name);
        // FAST in both shapes (the CPU's streams four columns an invocation, the GPU's scores
        // a pixel an invocation): the same scores, so the same keypoints and descriptors.
        let [ours, gpu_shaped] = [KernelShape::Cpu, KernelShape::Workgroup].map(|shape| {
            let g = gpu_of_shape(shape);
            g.orb(&upload_to(&g, image), &gpucv::features::Orb::default())
                .unwrap()
        });
        assert_eq!(ours.keypoints, gpu_shaped.keypoints, "{name}");
        assert_eq!(ours.descriptors, gpu_shaped.descriptors, "{name}");
        assert_eq!(ours.descriptors.len(), ours.keypoints.len() * 32);
        // gpucv's levels are resized in float and read rounded where cv2's are 8-bit
        // throughout, so a few FAST scores and Harris ranks differ at the margins: 90% of
        // cv2's keypoints at the same level within 1 px, the count within 3%.
        let n = cv.len();
        assert!(
            ours.keypoints.len().abs_diff(n) * 100 <= n * 3,
            "{name}: {} keypoints against cv2's {n}",
            ours.keypoints.len()
        );
        let mut found = 0;
        let mut close_angles = 0;
        for r in &cv {
            let hit = ours.keypoints.iter().find(|k| {
                k.octave == r.octave && (k.x - r.x).abs() < 1.0 && (k.y - r.y).abs() < 1.0
            });
            if let Some(k) = hit {
                found += 1;
                assert!((k.size - r.size).abs() < 1e-3 * r.size, "{k:?} {r:?}");
                let da = (k.angle - r.angle + 540.0).rem_euclid(360.0) - 180.0;
                close_angles += usize::from(da.abs() < 0.5);
            }
        }
        assert!(found * 10 >= n * 9, "{name}: {found} of cv2's {n}");
        // The intensity-centroid angle, from the same 8-bit patch where the level agrees.
        assert!(
            close_angles * 100 >= found * 95,
            "{name}: {close_angles} of {found}"
        );
    }
}

#[test]
fn orb_relates_a_known_homography() {
    let img = load("astronaut_256_gray.png");
    let (truth, warped) = warped_view(&img);
    let g = gpu();
    let b = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 256, 256, &warped).unwrap();
    let params = gpucv::features::Relate {
        detector: gpucv::features::Detector::Orb(gpucv::features::Orb::default()),
        ..Default::default()
    };
    let rel = g.relate_views(&upload_gray(&img), &b, &params).unwrap();
    let err = corner_error(&rel.h, &truth, 256.0, 256.0);
    assert!(err < 1.0, "corner error {err} px");
    assert!(rel.inlier_count() >= 40, "{} inliers", rel.inlier_count());
}

#[test]
fn orb_rejects_parameters_it_cannot_honour() {
    let g = gpu();
    let img = upload_gray(&load("coins_128x96.png"));
    for (p, word) in [
        (
            gpucv::features::Orb {
                scale_factor: 1.0,
                ..Default::default()
            },
            "scaleFactor",
        ),
        (
            gpucv::features::Orb {
                edge_threshold: 10,
                ..Default::default()
            },
            "edgeThreshold",
        ),
        (
            gpucv::features::Orb {
                nlevels: 0,
                ..Default::default()
            },
            "nlevels",
        ),
    ] {
        let e = g.orb(&img, &p).expect_err("an error").to_string();
        assert!(e.contains(word), "{e}");
    }
    // A mask of the wrong size is refused; an empty mask keeps nothing; a full one keeps
    // what no mask keeps.
    let e = g
        .orb_masked(&img, &Default::default(), &[255; 10])
        .expect_err("an error")
        .to_string();
    assert!(e.contains("mask"), "{e}");
    let astro = upload_gray(&load("astronaut_256_gray.png"));
    let none = g
        .orb_masked(&astro, &Default::default(), &[0; 65536])
        .unwrap();
    assert!(none.keypoints.is_empty());
    let full = g
        .orb_masked(&astro, &Default::default(), &[255; 65536])
        .unwrap();
    let plain = g.orb(&astro, &Default::default()).unwrap();
    assert_eq!(full.keypoints, plain.keypoints);
    // An image smaller than two borders has no keypoints.
    let tiny = gpucv::GpuImage::<gpucv::Gray>::from_slice(g, 40, 40, &[9.0; 1600]).unwrap();
    assert!(g
        .orb(&tiny, &Default::default())
        .unwrap()
        .keypoints
        .is_empty());
}
