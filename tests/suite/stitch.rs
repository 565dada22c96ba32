//! Stitching against the image its views were cut from: geometry, exposure compensation and
//! both blends, and the views it must refuse.

use crate::common::*;
use gpucv::cpu::CpuImage;
use gpucv::stitch::{Blend, Stitch};
use gpucv::{GpuImage, Rgba};

/// Columns `x0..x1` of an RGBA image, the colour channels times `gain`.
pub(crate) fn crop(img: &CpuImage, x0: usize, x1: usize, gain: f32) -> CpuImage {
    let mut data = Vec::new();
    for y in 0..img.height {
        for x in x0..x1 {
            let p = &img.data[(y * img.width + x) * 4..][..4];
            data.extend_from_slice(&[
                (p[0] * gain).min(255.0).round(),
                (p[1] * gain).min(255.0).round(),
                (p[2] * gain).min(255.0).round(),
                255.0,
            ]);
        }
    }
    CpuImage::new(x1 - x0, img.height, 4, data)
}

fn views(parts: &[CpuImage]) -> Vec<GpuImage<Rgba>> {
    parts.iter().map(upload_rgba).collect()
}

/// Mean of the colour channels of columns `x0..x1` (rows 8..h-8) where the panorama is opaque.
fn mean_of(img: &CpuImage, x0: usize, x1: usize) -> f64 {
    let (mut sum, mut n) = (0f64, 0usize);
    for y in 8..img.height - 8 {
        for x in x0..x1.min(img.width) {
            let p = &img.data[(y * img.width + x) * 4..][..4];
            if p[3] > 0.0 {
                sum += f64::from(p[0] + p[1] + p[2]) / 3.0;
                n += 1;
            }
        }
    }
    sum / n as f64
}

#[test]
fn two_views_stitch_back_into_their_image() {
    let img = load("astronaut_256.png");
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.0)];
    for blend in [Blend::Feather, Blend::MultiBand { bands: 5 }] {
        let params = Stitch {
            blend,
            exposure: false,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views(&parts), &params).unwrap();
        // The right view's pixel (14, 20) is the left one's (100, 20): it was cut 86 px on.
        let a = gpucv::geometry::apply_homography(&pano.placements[0], [100.0, 20.0]);
        let b = gpucv::geometry::apply_homography(&pano.placements[1], [14.0, 20.0]);
        assert!(
            (b[0] - a[0]).abs() < 0.3 && (b[1] - a[1]).abs() < 0.3,
            "{blend:?}: {b:?} against {a:?}"
        );
        let out = download_rgba(&pano.image);
        assert!(
            (255..=257).contains(&out.width) && (256..=258).contains(&out.height),
            "{}x{}",
            out.width,
            out.height
        );
        // Where both views agree, any blend gives the image back: pixels within a few grey
        // levels on average (bilinear resampling at the recovered sub-pixel offset).
        let (ox, oy) = (a[0] - 100.0, a[1] - 20.0);
        let (mut err, mut n) = (0f64, 0usize);
        for y in 4..252 {
            for x in 4..252 {
                let (px, py) = (
                    (x as f64 + ox).round() as usize,
                    (y as f64 + oy).round() as usize,
                );
                if px >= out.width || py >= out.height {
                    continue;
                }
                let o = &out.data[(py * out.width + px) * 4..][..4];
                let s = &img.data[(y * img.width + x) * 4..][..4];
                err += (0..3).map(|c| f64::from((o[c] - s[c]).abs())).sum::<f64>() / 3.0;
                n += 1;
            }
        }
        let mean = err / n as f64;
        assert!(mean < 3.0, "{blend:?}: mean error {mean} grey levels");
    }
}

#[test]
fn exposure_compensation_evens_out_a_brighter_view() {
    let img = load("astronaut_256.png");
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.15)];
    let balance = |exposure: bool| {
        let params = Stitch {
            exposure,
            ..Stitch::default()
        };
        let pano = gpu().stitch(&views(&parts), &params).unwrap();
        let out = download_rgba(&pano.image);
        let x = gpucv::geometry::apply_homography(&pano.placements[0], [0.0, 0.0])[0] as usize;
        // Brightness against the original in each view's own part (away from the overlap).
        let left = mean_of(&out, x, x + 80) / mean_of(&img, 0, 80);
        let right = mean_of(&out, x + 176, x + 256) / mean_of(&img, 176, 256);
        (right / left, pano.gains)
    };
    let (raw, ones) = balance(false);
    assert!((raw - 1.15).abs() < 0.02, "without gains: {raw}");
    assert_eq!(ones, vec![1.0, 1.0]);
    let (even, gains) = balance(true);
    // OpenCV's prior pulls gains towards 1; the views end within 3% of each other.
    assert!((even - 1.0).abs() < 0.03, "with gains {gains:?}: {even}");
}

#[test]
fn three_views_in_any_order_share_one_frame() {
    let img = load("astronaut_256.png");
    let parts = [
        crop(&img, 150, 256, 1.0),
        crop(&img, 0, 110, 1.0),
        crop(&img, 60, 200, 1.0),
    ];
    let pano = gpu().stitch(&views(&parts), &Stitch::default()).unwrap();
    // The middle view links to both others and becomes the reference.
    assert_eq!(pano.reference, 2);
    assert_eq!(pano.links.len(), 2);
    let out = download_rgba(&pano.image);
    assert!((255..=258).contains(&out.width), "{}", out.width);
    // Each view's column 0 lands where the image's column x0 does.
    let at = |v: usize, x: f64| gpucv::geometry::apply_homography(&pano.placements[v], [x, 100.0]);
    let base = at(1, 0.0);
    for (v, x0) in [(0, 150.0), (2, 60.0)] {
        let p = at(v, 0.0);
        assert!(
            (p[0] - base[0] - x0).abs() < 0.5 && (p[1] - base[1]).abs() < 0.5,
            "view {v}: {p:?}"
        );
    }
}

#[test]
fn stitching_refuses_what_it_cannot_place() {
    let g = gpu();
    let img = load("astronaut_256.png");
    let one = views(&[crop(&img, 0, 170, 1.0)]);
    let e = g
        .stitch(&one, &Stitch::default())
        .err()
        .expect("one view")
        .to_string();
    assert!(e.contains("at least two"), "{e}");
    let noise = random(160, 256, 4, 11);
    let parts = [crop(&img, 0, 170, 1.0), crop(&img, 86, 256, 1.0), noise];
    match g.stitch(&views(&parts), &Stitch::default()) {
        Err(gpucv::Error::NoOverlap { views, .. }) => assert_eq!(views, vec![2]),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("noise was stitched"),
    }
}
