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
    // One cluster: the mean, and the sum of squared distances to it.
    let one = g.kmeans(&[1.0, 2.0, 6.0], 1, &KMeans::new(1)).unwrap();
    assert_eq!(one.labels, vec![0, 0, 0]);
    assert!((one.centres[0] - 3.0).abs() < 1e-6);
    assert!((one.compactness - 14.0).abs() < 1e-4, "{}", one.compactness);
}
