//! Brute-force descriptor matching against a brute force on the host: every norm, k, the mask
//! and the cross-check, in both kernel shapes (the GPU shape cuts the trains into slices and
//! merges them), on descriptors whose distances are exact in f32 (integer-valued floats, and
//! bytes), so that ties and their order are checked too.

use crate::common::gpu_of_shape;
use gpucv::matching::descriptors::{DMatch, Descriptors, MatchMask, Norm};
use gpucv::{Gpu, KernelShape};

/// A pseudo-random sequence (an LCG), for descriptors and masks.
fn lcg(seed: u64) -> impl FnMut() -> u32 {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 33) as u32
    }
}

/// `rows` float descriptors of `dims` integer values in 0..levels (SIFT's are integers too).
fn floats(rows: usize, dims: usize, levels: u32, seed: u64) -> Vec<f32> {
    let mut r = lcg(seed);
    (0..rows * dims).map(|_| (r() % levels) as f32).collect()
}

/// Values as f64, for the reference.
fn wide<T: Copy + Into<f64>>(v: &[T]) -> Vec<f64> {
    v.iter().map(|&x| x.into()).collect()
}

fn bytes(rows: usize, n: usize, seed: u64) -> Vec<u8> {
    let mut r = lcg(seed);
    (0..rows * n).map(|_| r() as u8).collect()
}

/// Each query's matches: (train, distance), nearest first.
type Ranked = Vec<Vec<(usize, f64)>>;

/// The host's brute force: each query's allowed trains by (distance, index), the first k.
fn reference(
    q: &[f64],
    t: &[f64],
    dims: usize,
    k: usize,
    dist: impl Fn(&[f64], &[f64]) -> f64,
    allowed: Option<&[bool]>,
) -> Ranked {
    let nt = t.len() / dims;
    q.chunks(dims)
        .enumerate()
        .map(|(qi, a)| {
            let mut all: Vec<(usize, f64)> = (0..nt)
                .filter(|&ti| allowed.is_none_or(|m| m[qi * nt + ti]))
                .map(|ti| (ti, dist(a, &t[ti * dims..(ti + 1) * dims])))
                .collect();
            all.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
            all.truncate(k);
            all
        })
        .collect()
}

fn l1(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Bits differing, with the bytes as f64 values.
fn hamming(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from(((*x as u8) ^ (*y as u8)).count_ones()))
        .sum()
}

/// The GPU's matches equal the reference's: the same trains in the same order, distances
/// within 1e-6 relative (the L2 root in f32 against f64; L1 and Hamming are exact).
fn same(got: &[Vec<DMatch>], want: &Ranked, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: query count");
    for (qi, (g, w)) in got.iter().zip(want).enumerate() {
        let trains: Vec<usize> = g.iter().map(|m| m.train as usize).collect();
        let expected: Vec<usize> = w.iter().map(|m| m.0).collect();
        assert_eq!(trains, expected, "{what}: query {qi}");
        for (m, (_, d)) in g.iter().zip(w) {
            assert_eq!(m.query as usize, qi);
            assert!(
                (f64::from(m.distance) - d).abs() <= 1e-6 * d.max(1.0),
                "{what}: query {qi} distance {} against {d}",
                m.distance
            );
        }
    }
}

fn shapes() -> Vec<(KernelShape, Gpu)> {
    [KernelShape::Cpu, KernelShape::Workgroup]
        .into_iter()
        .map(|s| (s, gpu_of_shape(s)))
        .collect()
}

/// SIFT-sized float descriptors (128 values: 32 words, 32 trains a tile) under L1 and L2, k of
/// 1, 2 and 5: 300 queries against 1,000 trains, so that the GPU shape cuts the trains into
/// slices and merges them, and the last tile of a slice is partial.
#[test]
fn float_descriptors_match_the_brute_force_in_both_shapes() {
    let (nq, nt, dims) = (300, 1000, 128);
    // Few levels, so that equal distances occur and their order is checked.
    let qv = floats(nq, dims, 6, 1);
    let tv = floats(nt, dims, 6, 2);
    let (q64, t64) = (wide(&qv), wide(&tv));
    // The five nearest of each query under each norm; smaller k take their first ones.
    let nearest: Vec<(Norm, Ranked)> =
        [(Norm::L1, l1 as fn(&[f64], &[f64]) -> f64), (Norm::L2, l2)]
            .into_iter()
            .map(|(norm, dist)| (norm, reference(&q64, &t64, dims, 5, dist, None)))
            .collect();
    for (shape, g) in shapes() {
        let q = Descriptors::from_f32(&g, nq, dims, &qv).unwrap();
        let t = Descriptors::from_f32(&g, nt, dims, &tv).unwrap();
        for (norm, five) in &nearest {
            for k in [1, 2, 5] {
                let got = g.knn_match(&q, &t, k, *norm, None).unwrap();
                let want: Ranked = five.iter().map(|m| m[..k as usize].to_vec()).collect();
                same(&got, &want, &format!("{shape:?} {norm:?} k={k}"));
            }
        }
    }
}

/// Binary descriptors under Hamming: ORB's 32 bytes (ties are common among integer
/// distances) and AKAZE's 61 (padded to 64 with zeros), k = 2.
#[test]
fn binary_descriptors_match_the_brute_force_in_both_shapes() {
    for n in [32usize, 61] {
        let (nq, nt) = (257, 700);
        let qb = bytes(nq, n, 3);
        let tb = bytes(nt, n, 4);
        let (q64, t64) = (wide(&qb), wide(&tb));
        let want = reference(&q64, &t64, n, 2, hamming, None);
        for (shape, g) in shapes() {
            let q = Descriptors::from_bytes(&g, nq, n, &qb).unwrap();
            let t = Descriptors::from_bytes(&g, nt, n, &tb).unwrap();
            let got = g.knn_match(&q, &t, 2, Norm::Hamming, None).unwrap();
            same(&got, &want, &format!("{shape:?} {n} bytes"));
        }
    }
}

/// A mask leaves pairs out (fewer than k matches where fewer trains are allowed, none where
/// none is), and the cross-check keeps the pairs that are each other's nearest, the backward
/// search reading the mask transposed.
#[test]
fn masks_and_the_cross_check_follow_opencv() {
    let (nq, nt, dims) = (90, 150, 16);
    let qv = floats(nq, dims, 200, 5);
    let tv = floats(nt, dims, 200, 6);
    let (q64, t64) = (wide(&qv), wide(&tv));
    let mut r = lcg(7);
    let mut allowed: Vec<bool> = (0..nq * nt).map(|_| r() % 10 < 7).collect();
    // Query 0 may match nothing, query 1 only train 5.
    for t in 0..nt {
        allowed[t] = false;
        allowed[nt + t] = t == 5;
    }
    for (shape, g) in shapes() {
        let q = Descriptors::from_f32(&g, nq, dims, &qv).unwrap();
        let t = Descriptors::from_f32(&g, nt, dims, &tv).unwrap();
        let mask = MatchMask::new(&g, nq, nt, &allowed).unwrap();
        let got = g.knn_match(&q, &t, 3, Norm::L2, Some(&mask)).unwrap();
        let want = reference(&q64, &t64, dims, 3, l2, Some(&allowed));
        same(&got, &want, &format!("{shape:?} masked"));
        assert!(got[0].is_empty() && got[1].len() == 1 && got[1][0].train == 5);
        for masked in [false, true] {
            let m = masked.then_some(&mask);
            let crossed = g.match_descriptors(&q, &t, Norm::L2, true, m).unwrap();
            let a = if masked {
                Some(allowed.as_slice())
            } else {
                None
            };
            let fwd = reference(&q64, &t64, dims, 1, l2, a);
            let back = if masked {
                let transposed: Vec<bool> = (0..nt * nq)
                    .map(|i| allowed[(i % nq) * nt + i / nq])
                    .collect();
                reference(&t64, &q64, dims, 1, l2, Some(&transposed))
            } else {
                reference(&t64, &q64, dims, 1, l2, None)
            };
            let want: Vec<(u32, u32)> = fwd
                .iter()
                .enumerate()
                .filter_map(|(qi, m)| m.first().map(|&(ti, _)| (qi, ti)))
                .filter(|&(qi, ti)| back[ti].first().is_some_and(|b| b.0 == qi))
                .map(|(qi, ti)| (qi as u32, ti as u32))
                .collect();
            let pairs: Vec<(u32, u32)> = crossed.iter().map(|m| (m.query, m.train)).collect();
            assert_eq!(pairs, want, "{shape:?} cross-check, mask {masked}");
            assert!(!want.is_empty() && want.len() < nq, "{} pairs", want.len());
            // Without the cross-check every query with an allowed train has its nearest.
            let plain = g.match_descriptors(&q, &t, Norm::L2, false, m).unwrap();
            assert_eq!(plain.len(), fwd.iter().filter(|m| !m.is_empty()).count());
        }
    }
}

#[test]
fn bad_matching_input_is_a_typed_error() {
    let g = crate::common::gpu();
    let f = Descriptors::from_f32(g, 2, 4, &[0.0; 8]).unwrap();
    let f5 = Descriptors::from_f32(g, 2, 5, &[0.0; 10]).unwrap();
    let b = Descriptors::from_bytes(g, 2, 32, &[0; 64]).unwrap();
    let message = |r: gpucv::Result<Vec<Vec<DMatch>>>| r.unwrap_err().to_string();
    assert!(message(g.knn_match(&f, &f, 2, Norm::Hamming, None)).contains("binary"));
    assert!(message(g.knn_match(&b, &b, 2, Norm::L2, None)).contains("float"));
    assert!(message(g.knn_match(&f, &f5, 2, Norm::L2, None)).contains("5 values"));
    assert!(message(g.knn_match(&f, &f, 0, Norm::L2, None)).contains("1 to 16"));
    assert!(message(g.knn_match(&f, &f, 17, Norm::L2, None)).contains("1 to 16"));
    let e = Descriptors::from_f32(g, 3, 4, &[0.0; 8]).err().unwrap();
    assert!(e.to_string().contains("need 12"), "{e}");
    assert!(Descriptors::from_f32(g, 1, 0, &[]).is_err());
    assert!(Descriptors::from_bytes(g, 1, 1025, &[0; 1025]).is_err());
    let mask = MatchMask::new(g, 3, 2, &[true; 6]).unwrap();
    let e = g
        .match_descriptors(&f, &f, Norm::L2, false, Some(&mask))
        .unwrap_err();
    assert!(e.to_string().contains("3 x 2"), "{e}");
    // Empty sets match nothing, as OpenCV's.
    let none = Descriptors::from_f32(g, 0, 4, &[]).unwrap();
    assert_eq!(
        g.knn_match(&f, &none, 2, Norm::L2, None).unwrap(),
        vec![vec![]; 2]
    );
    assert!(g
        .knn_match(&none, &f, 2, Norm::L2, None)
        .unwrap()
        .is_empty());
}
