//! k-means against cv2.kmeans (tests/data/make_cluster_refs.py: the same seeds, attempts,
//! criteria and flags on real images and on blobs that leave clusters empty).

use crate::common::{data, gpu, load};
use gpucv::cluster::{KMeans, KMeansInit};

struct Want {
    compactness: f64,
    centres: Vec<f32>,
    labels: Vec<u32>,
}

fn want(name: &str, labels: Vec<u32>) -> Want {
    let text = std::fs::read_to_string(data(&format!("cluster/{name}.csv"))).unwrap();
    let mut lines = text.lines();
    let compactness = lines.next().unwrap().parse().unwrap();
    let centres = lines
        .flat_map(|l| {
            l.split(',')
                .map(|v| v.parse::<f32>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    Want {
        compactness,
        centres,
        labels,
    }
}

/// gpucv's clusters against cv2's: the same k-means++ or random centres (OpenCV's generator)
/// and the same Lloyd steps give cv2's labels (all of them on lavapipe; at least 99.9 % is
/// asserted, as centre sums added in another order may move a sample that is as near two
/// centres), compactness within 1e-5 relative (measured 1e-7: cv2 adds the distances in f64,
/// gpucv in f32) and centres within 1e-3.
fn check(found: &gpucv::cluster::Clusters, want: &Want, what: &str) {
    let same = found
        .labels
        .iter()
        .zip(&want.labels)
        .filter(|(a, b)| a == b)
        .count();
    let rel = (found.compactness - want.compactness).abs() / want.compactness;
    println!(
        "{what}: compactness {} against cv2's {} ({rel:.1e}), {same} of {} labels equal",
        found.compactness,
        want.compactness,
        want.labels.len()
    );
    assert_eq!(found.labels.len(), want.labels.len());
    assert!(
        same * 1000 >= 999 * want.labels.len(),
        "{what}: {same} labels equal"
    );
    assert!(rel <= 1e-5, "{what}: compactness {rel} off");
    assert_eq!(found.centres.len(), want.centres.len());
    for (a, b) in found.centres.iter().zip(&want.centres) {
        assert!((a - b).abs() <= 1e-3, "{what}: centre {a} against {b}");
    }
}

#[test]
fn kmeans_matches_opencv_on_real_images() {
    let g = gpu();
    for (name, image, k, attempts, init, seed) in [
        (
            "astronaut_k8_pp",
            "astronaut_128x96.png",
            8,
            3,
            KMeansInit::PlusPlus,
            1,
        ),
        (
            "astronaut_k5_random",
            "astronaut_128x96.png",
            5,
            2,
            KMeansInit::Random,
            9,
        ),
        (
            "camera_k4_pp",
            "camera_128x96.png",
            4,
            3,
            KMeansInit::PlusPlus,
            3,
        ),
    ] {
        let img = load(image);
        // cv2.imread's order: B, G, R (or the grey value).
        let samples: Vec<f32> = if img.channels == 1 {
            img.data.clone()
        } else {
            img.data
                .chunks(img.channels)
                .flat_map(|p| [p[2], p[1], p[0]])
                .collect()
        };
        let dims = if img.channels == 1 { 1 } else { 3 };
        let params = KMeans {
            attempts,
            init,
            seed,
            ..KMeans::new(k)
        };
        let found = g.kmeans(&samples, dims, &params).unwrap();
        let labels = load(&format!("cluster/{name}_labels.png"))
            .data
            .iter()
            .map(|&v| v as u32)
            .collect();
        check(&found, &want(name, labels), name);
    }
}

/// Two tight blobs and five random centres: clusters start empty, and OpenCV's rule (the
/// farthest sample of the largest cluster moves into each) gives cv2's result.
#[test]
fn kmeans_refills_empty_clusters_as_opencv() {
    let g = gpu();
    let text = std::fs::read_to_string(data("cluster/blobs.csv")).unwrap();
    let samples: Vec<f32> = text
        .lines()
        .flat_map(|l| {
            l.split(',')
                .map(|v| v.parse::<f32>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    let labels = std::fs::read_to_string(data("cluster/blobs_k5_random_labels.csv"))
        .unwrap()
        .lines()
        .map(|l| l.trim().parse().unwrap())
        .collect();
    let params = KMeans {
        attempts: 1,
        init: KMeansInit::Random,
        seed: 5,
        ..KMeans::new(5)
    };
    let found = g.kmeans(&samples, 2, &params).unwrap();
    check(&found, &want("blobs_k5_random", labels), "blobs");
}

#[test]
fn kmeans_bad_input() {
    let g = gpu();
    let err = |data: &[f32], dims: usize, k: u32| {
        g.kmeans(data, dims, &KMeans::new(k))
            .unwrap_err()
            .to_string()
    };
    assert!(err(&[1.0, 2.0, 3.0], 1, 4).contains("1 to 3 clusters"));
    assert!(err(&[1.0, 2.0, 3.0], 1, 0).contains("1 to 3 clusters"));
    assert!(err(&[1.0, 2.0, 3.0], 2, 1).contains("samples of 2"));
    assert!(err(&[1.0, f32::NAN], 1, 1).contains("finite"));
    assert!(err(&vec![0.0; 8 * 200], 8, 100).contains("k x (dims + 1)"));
    assert!(err(&vec![0.0; 17 * 4], 17, 2).contains("up to 16 values"));
    // One cluster: the mean, and the sum of squared distances to it.
    let one = g.kmeans(&[1.0, 2.0, 6.0], 1, &KMeans::new(1)).unwrap();
    assert_eq!(one.labels, vec![0, 0, 0]);
    assert!((one.centres[0] - 3.0).abs() < 1e-6);
    assert!((one.compactness - 14.0).abs() < 1e-4, "{}", one.compactness);
}

/// Connected components against a flood fill written out here: random maps (a third of the
/// pixels set, and a map with long snakes) in both connectivities give the same labels, the
/// components numbered in the raster order of their first pixel.
#[test]
fn components_match_a_flood_fill() {
    let g = gpu();
    let (w, h) = (97usize, 61usize);
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let random: Vec<f32> = (0..w * h)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            if s.is_multiple_of(3) {
                255.0
            } else {
                0.0
            }
        })
        .collect();
    // Snakes: every other row set, joined at alternating ends (one long 4-connected path).
    let snake: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let on = y % 2 == 0 || (y % 4 == 1 && x == w - 1) || (y % 4 == 3 && x == 0);
            if on {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    for map in [&random, &snake] {
        for conn in [4u32, 8] {
            let img =
                gpucv::GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, map).unwrap();
            let found = g.connected_components(&img, conn).unwrap();
            let want = flood(map, w, h, conn);
            assert_eq!(found.labels, want, "connectivity {conn}");
            let n = want.iter().max().copied().unwrap_or(0) + 1;
            assert_eq!(found.count, n);
            // Areas and boxes from the labels.
            for (l, st) in found.stats.iter().enumerate() {
                let px: Vec<usize> = (0..w * h).filter(|&i| want[i] == l as u32).collect();
                assert_eq!(st.area as usize, px.len());
                let left = px.iter().map(|i| i % w).min().unwrap() as i32;
                let top = px.iter().map(|i| i / w).min().unwrap() as i32;
                assert_eq!((st.left, st.top), (left, top));
            }
        }
    }
    let snake_img =
        gpucv::GpuImage::<gpucv::Gray>::from_slice(g, w as u32, h as u32, &snake).unwrap();
    assert_eq!(
        g.connected_components(&snake_img, 4).unwrap().count,
        2,
        "one snake"
    );
    assert!(g
        .connected_components(&snake_img, 6)
        .unwrap_err()
        .to_string()
        .contains("4 or 8"));
}

fn flood(map: &[f32], w: usize, h: usize, conn: u32) -> Vec<u32> {
    let mut labels = vec![0u32; w * h];
    let mut next = 1;
    for start in 0..w * h {
        if map[start] == 0.0 || labels[start] != 0 {
            continue;
        }
        labels[start] = next;
        let mut stack = vec![start];
        while let Some(i) = stack.pop() {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, -1),
                (-1, 1),
                (1, 1),
            ]
            .into_iter()
            .take(if conn == 8 { 8 } else { 4 })
            {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if map[j] != 0.0 && labels[j] == 0 {
                    labels[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    labels
}

/// A binarised sudoku.png (tests/data/make_cluster_refs.py): the same components as
/// cv2.connectedComponentsWithStats (2,935 and 3,375 besides the background), compared as
/// sets of (box, area, centroid) since the label order may differ; the background's row is
/// the same row.
#[test]
fn components_match_opencv_on_a_real_image() {
    let g = gpu();
    let img = load("cluster/sudoku_binary.png");
    let gi = gpucv::GpuImage::<gpucv::Gray>::from_slice(
        g,
        img.width as u32,
        img.height as u32,
        &img.data,
    )
    .unwrap();
    for conn in [4u32, 8] {
        let text = std::fs::read_to_string(data(&format!("cluster/sudoku_components_{conn}.csv")))
            .unwrap();
        let key = |v: &[f64]| -> (i64, i64, i64, i64, i64, i64, i64) {
            let r = |x: f64| (x * 1e6).round() as i64;
            (
                v[0] as i64,
                v[1] as i64,
                v[2] as i64,
                v[3] as i64,
                v[4] as i64,
                r(v[5]),
                r(v[6]),
            )
        };
        let want: Vec<_> = text
            .lines()
            .skip(1)
            .map(|l| {
                key(&l
                    .split(',')
                    .map(|v| v.parse::<f64>().unwrap())
                    .collect::<Vec<_>>())
            })
            .collect();
        let found = g.connected_components(&gi, conn).unwrap();
        let got: Vec<_> = found
            .stats
            .iter()
            .zip(&found.centroids)
            .map(|(s, c)| {
                key(&[
                    f64::from(s.left),
                    f64::from(s.top),
                    f64::from(s.width),
                    f64::from(s.height),
                    f64::from(s.area),
                    c[0],
                    c[1],
                ])
            })
            .collect();
        println!(
            "connectivity {conn}: cv2 {} labels, gpucv {}",
            want.len(),
            got.len()
        );
        assert_eq!(got.len(), want.len());
        assert_eq!(got[0], want[0], "the background");
        let (mut a, mut b) = (got[1..].to_vec(), want[1..].to_vec());
        a.sort();
        b.sort();
        assert_eq!(a, b, "connectivity {conn}");
    }
}

/// An image of `load` (4 channels) as packed RGBA8, cropped to `w x h` from the top left.
fn packed(img: &gpucv::cpu::CpuImage, w: usize, h: usize) -> Vec<[u8; 4]> {
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let p = &img.data[(y * img.width + x) * 4..][..4];
            out.push([p[0] as u8, p[1] as u8, p[2] as u8, 255]);
        }
    }
    out
}

/// cv2.pyrMeanShiftFiltering (tests/data/make_cluster_refs.py) for 0, 1 and 2 pyramid levels,
/// an odd size, a fractional sp and sr and other criteria: every pixel identical (asserted
/// 100 %: the arithmetic is OpenCV's integer arithmetic, the pyramid exact).
#[test]
fn mean_shift_matches_opencv() {
    use gpucv::cluster::MeanShift;
    let g = gpu();
    let img = load("astronaut_128x96.png");
    let cases: [(&str, (usize, usize), MeanShift); 4] = [
        (
            "meanshift_l0",
            (128, 96),
            MeanShift {
                max_level: 0,
                ..MeanShift::new(6.0, 20.0)
            },
        ),
        ("meanshift_l1", (128, 96), MeanShift::new(8.0, 16.0)),
        (
            "meanshift_odd_l2",
            (127, 95),
            MeanShift {
                max_level: 2,
                ..MeanShift::new(12.0, 24.0)
            },
        ),
        (
            "meanshift_frac",
            (128, 96),
            MeanShift {
                max_iter: Some(10),
                epsilon: Some(3.0),
                ..MeanShift::new(5.5, 12.5)
            },
        ),
    ];
    for (name, (w, h), params) in cases {
        let src = packed(&img, w, h);
        let up = gpucv::GpuImage::<gpucv::Rgba8>::from_slice(g, w as u32, h as u32, &src).unwrap();
        let mut rec = g.recorder();
        let out = rec.mean_shift(&up, &params).unwrap();
        rec.submit().unwrap();
        let got = out.download(g).unwrap();
        let want = packed(&load(&format!("cluster/{name}.png")), w, h);
        let same = got
            .iter()
            .zip(&want)
            .filter(|(a, b)| a[..3] == b[..3])
            .count();
        println!("{name}: {same} of {} pixels identical to cv2's", want.len());
        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
            if a[..3] != b[..3] {
                println!("DIFF {} {} got {:?} want {:?}", i % w, i / w, a, b);
            }
        }
        assert_eq!(
            same,
            want.len(),
            "{name}: {same} of {} pixels identical",
            want.len()
        );
    }
}

/// Mean-shift segments against a flood fill here (4- and 8-connected, tolerance 1 as OpenCV's
/// segmentation sample): the same partition of the pixels.
#[test]
fn mean_shift_segments_match_a_flood_fill() {
    use gpucv::cluster::MeanShift;
    let g = gpu();
    let img = load("astronaut_128x96.png");
    let (w, h) = (128usize, 96usize);
    let src = packed(&img, w, h);
    let up = gpucv::GpuImage::<gpucv::Rgba8>::from_slice(g, w as u32, h as u32, &src).unwrap();
    let mut rec = g.recorder();
    let filtered = rec.mean_shift(&up, &MeanShift::new(8.0, 16.0)).unwrap();
    rec.submit().unwrap();
    let colours = filtered.download(g).unwrap();
    for (connectivity, tolerance) in [(4u32, 1u32), (8, 1), (4, 6)] {
        let found = g
            .mean_shift_segments(&filtered, tolerance, connectivity)
            .unwrap();
        let near = |a: [u8; 4], b: [u8; 4]| (0..3).all(|c| a[c].abs_diff(b[c]) as u32 <= tolerance);
        let mut want = vec![0u32; w * h];
        let mut next = 0;
        for start in 0..w * h {
            if want[start] != 0 {
                continue;
            }
            next += 1;
            want[start] = next;
            let mut stack = vec![start];
            while let Some(p) = stack.pop() {
                let (x, y) = ((p % w) as i64, (p / w) as i64);
                for (dx, dy) in [
                    (-1i64, 0i64),
                    (1, 0),
                    (0, -1),
                    (0, 1),
                    (-1, -1),
                    (1, -1),
                    (-1, 1),
                    (1, 1),
                ]
                .into_iter()
                .take(if connectivity == 8 { 8 } else { 4 })
                {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let q = ny as usize * w + nx as usize;
                    if want[q] == 0 && near(colours[p], colours[q]) {
                        want[q] = next;
                        stack.push(q);
                    }
                }
            }
        }
        // Raster-order numbering on both sides: the partitions are equal iff the labels are.
        println!(
            "{connectivity}-connected, tolerance {tolerance}: {next} segments, gpucv {}",
            found.count - 1
        );
        assert_eq!(found.count - 1, next);
        assert_eq!(found.labels, want);
        assert_eq!(found.stats[0].area, 0, "no background");
    }
}

#[test]
fn mean_shift_rejects_bad_parameters() {
    use gpucv::cluster::MeanShift;
    let g = gpu();
    let up = gpucv::GpuImage::<gpucv::Rgba8>::from_slice(g, 2, 2, &[[0u8; 4]; 4]).unwrap();
    let mut rec = g.recorder();
    let bad = [
        MeanShift {
            max_level: 9,
            ..MeanShift::new(5.0, 5.0)
        },
        MeanShift::new(-1.0, 5.0),
        MeanShift::new(5.0, f64::NAN),
    ];
    for p in bad {
        assert!(rec.mean_shift(&up, &p).is_err(), "{p:?}");
    }
    assert!(g.mean_shift_segments(&up, 1, 6).is_err());
    // Where the driver stops long loops, a window beyond its budget is an error.
    let budget = gpucv::Gpu::with_options(gpucv::GpuOptions {
        loop_budget: Some(5000),
        ..Default::default()
    })
    .unwrap();
    let small = gpucv::GpuImage::<gpucv::Rgba8>::from_slice(&budget, 2, 2, &[[0u8; 4]; 4]).unwrap();
    let mut rec = budget.recorder();
    let err = rec
        .mean_shift(&small, &MeanShift::new(40.0, 5.0))
        .unwrap_err();
    assert!(err.to_string().contains("stops loops"), "{err}");
    assert!(rec.mean_shift(&small, &MeanShift::new(5.0, 5.0)).is_ok());
}
