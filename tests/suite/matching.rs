//! Template matching against cv2.matchTemplate (OpenCV's CPU path, float32) and an f64 CPU
//! reference of the same formulas, through both the direct and the FFT cross term.

use crate::common::{download_gray, gpu, load, opencv, upload_gray};
use gpucv::matching::{best_matches, MatchMethod, Template};
use gpucv::GpuImage;

const METHODS: [(MatchMethod, &str); 3] = [
    (MatchMethod::SqDiff, "sqdiff"),
    (MatchMethod::CcorrNormed, "ccorr_normed"),
    (MatchMethod::CcoeffNormed, "ccoeff_normed"),
];

fn crop(img: &[f32], w: usize, (x, y, cw, ch): (usize, usize, usize, usize)) -> Vec<f32> {
    (0..ch)
        .flat_map(|j| img[(y + j) * w + x..(y + j) * w + x + cw].to_vec())
        .collect()
}

/// OpenCV's formulas (templmatch.cpp) in f64.
fn reference(
    img: &[f32],
    w: usize,
    h: usize,
    t: &[f32],
    tw: usize,
    th: usize,
    m: MatchMethod,
) -> Vec<f64> {
    let n = (tw * th) as f64;
    let mean = t.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = t
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let mut out = Vec::new();
    for y in 0..=h - th {
        for x in 0..=w - tw {
            let (mut cc, mut s1, mut s2) = (0.0, 0.0, 0.0);
            for j in 0..th {
                for i in 0..tw {
                    let v = f64::from(img[(y + j) * w + x + i]);
                    cc += v * f64::from(t[j * tw + i]);
                    s1 += v;
                    s2 += v * v;
                }
            }
            let r = match m {
                MatchMethod::SqDiff => (s2 - 2.0 * cc + (var + mean * mean) * n).max(0.0),
                _ => {
                    let (num, wm2, tn) = if m == MatchMethod::CcorrNormed {
                        (cc, 0.0, ((var + mean * mean) * n).sqrt())
                    } else {
                        (cc - s1 * mean, s1 * s1 / n, (var * n).sqrt())
                    };
                    if m == MatchMethod::CcoeffNormed && var < f64::EPSILON {
                        1.0
                    } else {
                        let diff2 = (s2 - wm2).max(0.0);
                        let tt = if diff2 <= (0.5f64).min(10.0 * f64::from(f32::EPSILON) * s2) {
                            0.0
                        } else {
                            diff2.sqrt() * tn
                        };
                        if num.abs() < tt {
                            num / tt
                        } else if num.abs() < tt * 1.125 {
                            num.signum()
                        } else {
                            0.0
                        }
                    }
                }
            };
            out.push(r);
        }
    }
    out
}

/// Largest |a - e| over the map.
fn max_diff(a: &[f32], e: &[f32]) -> f32 {
    a.iter()
        .zip(e)
        .map(|(a, e)| (a - e).abs())
        .fold(0.0, f32::max)
}

/// Largest |a - e| / (sum I^2 + sum T^2) over a TM_SQDIFF map: the score is a difference of
/// those energies, and f32 sums of a few hundred terms hold it to a few 1e-6 of their size
/// (OpenCV sums in f64).
fn sqdiff_rel(a: &[f32], e: &[f32], img: &[f32], w: usize, tw: usize, th: usize, t: &[f32]) -> f64 {
    let t2: f64 = t.iter().map(|&v| f64::from(v).powi(2)).sum();
    let ow = w - tw + 1;
    let mut worst = 0.0f64;
    for (k, (a, e)) in a.iter().zip(e).enumerate() {
        let (x, y) = (k % ow, k / ow);
        let mut i2 = 0.0;
        for j in 0..th {
            for i in 0..tw {
                i2 += f64::from(img[(y + j) * w + x + i]).powi(2);
            }
        }
        worst = worst.max(f64::from((a - e).abs()) / (i2 + t2));
    }
    worst
}

#[test]
fn match_template_equals_opencv_direct_and_fft() {
    let g = gpu();
    let cam = load("camera_128x96.png");
    let img = upload_gray(&cam);
    // 16x16 correlates directly; 24x20 and 48x32 go through the FFT.
    for rect in [(40, 30, 16, 16), (60, 40, 24, 20), (10, 10, 48, 32)] {
        let t = crop(&cam.data, 128, rect);
        let templ = Template::from_slice(g, rect.2 as u32, rect.3 as u32, &t).unwrap();
        let mut rec = g.recorder();
        let outs: Vec<_> = METHODS
            .iter()
            .map(|(m, _)| rec.match_template(&img, &templ, *m).unwrap())
            .collect();
        rec.submit().unwrap();
        for (out, (m, name)) in outs.iter().zip(METHODS) {
            let cv = opencv(&format!("camera_match_{}x{}_{name}", rect.2, rect.3));
            let ours = download_gray(out);
            assert_eq!((ours.width, ours.height), (cv.width, cv.height));
            // Normed scores within 1e-4; squared differences within 1e-5 of the energies
            // they are the difference of.
            if m == MatchMethod::SqDiff {
                let d = sqdiff_rel(&ours.data, &cv.data, &cam.data, 128, rect.2, rect.3, &t);
                assert!(d <= 1e-5, "{name} {}x{}: relative diff {d}", rect.2, rect.3);
            } else {
                let d = max_diff(&ours.data, &cv.data);
                assert!(d <= 1e-4, "{name} {}x{}: max |diff| {d}", rect.2, rect.3);
            }
            // The template's own position is the best match.
            let best = best_matches(&ours.data, ours.width as u32, ours.height as u32, 1, 1, m);
            assert_eq!(
                (best[0].x, best[0].y),
                (rect.0 as f32, rect.1 as f32),
                "{name}"
            );
        }
    }
}

#[test]
fn flat_windows_and_flat_templates_follow_opencv_rules() {
    let g = gpu();
    // Texture with a constant patch (77) and a zero patch; templates: textured, constant.
    let (w, h) = (90usize, 70usize);
    let mut img = crate::common::random(w, h, 1, 5).data;
    for y in 10..40 {
        for x in 10..40 {
            img[y * w + x] = 77.0;
        }
    }
    for y in 45..68 {
        for x in 50..85 {
            img[y * w + x] = 0.0;
        }
    }
    let gimg = GpuImage::from_slice(g, w as u32, h as u32, &img).unwrap();
    // Templates of up to 256 pixels correlate directly, larger ones through the FFT. The
    // window sums take eight segments (or windows) an invocation for templates 8 or more
    // pixels wide (or tall), one otherwise: 5x12, 14x5 and 6x4 cover the single ones, 23x9
    // the last remainders of eight (7 and 1).
    let cases = [
        (crop(&img, w, (42, 5, 14, 12)), 14, 12, false),
        (crop(&img, w, (42, 5, 5, 12)), 5, 12, false),
        (crop(&img, w, (42, 5, 14, 5)), 14, 5, false),
        (vec![77.0f32; 6 * 4], 6, 4, true),
        (crop(&img, w, (41, 3, 23, 9)), 23, 9, false),
        (vec![77.0f32; 12 * 10], 12, 10, true),
        (crop(&img, w, (42, 5, 20, 16)), 20, 16, false),
        (vec![77.0f32; 20 * 14], 20, 14, true),
    ];
    for (t, tw, th, flat) in &cases {
        let (t, tw, th) = (t.as_slice(), *tw, *th);
        let templ = Template::from_slice(g, tw as u32, th as u32, t).unwrap();
        let mut rec = g.recorder();
        let outs: Vec<_> = METHODS
            .iter()
            .map(|(m, _)| rec.match_template(&gimg, &templ, *m).unwrap())
            .collect();
        rec.submit().unwrap();
        for (out, (m, name)) in outs.iter().zip(METHODS) {
            let ours = out.download(g).unwrap();
            let r: Vec<f32> = reference(&img, w, h, t, tw, th, m)
                .iter()
                .map(|&v| v as f32)
                .collect();
            if m == MatchMethod::SqDiff {
                let d = sqdiff_rel(&ours, &r, &img, w, tw, th, t);
                assert!(d <= 1e-5, "{name} {tw}x{th}: relative diff {d}");
            } else {
                let d = max_diff(&ours, &r);
                assert!(d <= 1e-4, "{name} {tw}x{th}: max |diff| {d}");
            }
            if m == MatchMethod::CcoeffNormed {
                let ow = w - tw + 1;
                // A flat window scores 0 (OpenCV's rule), or 1 for a constant template.
                let v = ours[15 * ow + 15];
                assert_eq!(v, if *flat { 1.0 } else { 0.0 }, "{name} flat window");
            }
        }
    }
}

#[test]
fn large_templates_through_the_fft_match_the_f64_reference() {
    let g = gpu();
    let cam = load("coins_128x96.png");
    let img = upload_gray(&cam);
    let rect = (30, 20, 41, 37);
    let t = crop(&cam.data, 128, rect);
    let templ = Template::from_slice(g, 41, 37, &t).unwrap();
    let mut rec = g.recorder();
    let out = rec
        .match_template(&img, &templ, MatchMethod::CcoeffNormed)
        .unwrap();
    rec.submit().unwrap();
    let ours = out.download(g).unwrap();
    let r: Vec<f32> = reference(&cam.data, 128, 96, &t, 41, 37, MatchMethod::CcoeffNormed)
        .iter()
        .map(|&v| v as f32)
        .collect();
    let d = max_diff(&ours, &r);
    assert!(d <= 1e-4, "max |diff| {d}");
}

#[test]
fn multiscale_search_finds_a_template_at_half_size() {
    let g = gpu();
    let cam = load("camera_256.png");
    let img = upload_gray(&cam);
    // The template is a 24x24 patch of the image's level 1 (cv2.pyrDown): it matches the
    // image at twice its size, so level 1 must hold the best score, at (100, 60) / 2.
    let mut rec = g.recorder();
    let down = rec.pyr_down(&img, gpucv::Border::Reflect101).unwrap();
    rec.submit().unwrap();
    let half = down.download(g).unwrap();
    let t = crop(&half, 128, (50, 30, 24, 24));
    let templ = Template::from_slice(g, 24, 24, &t).unwrap();
    let mut rec = g.recorder();
    let maps = rec
        .match_template_multiscale(&img, &templ, MatchMethod::CcoeffNormed, 3)
        .unwrap();
    rec.submit().unwrap();
    assert_eq!(maps.len(), 3);
    let mut best = Vec::new();
    for (level, m) in maps.iter().enumerate() {
        let s = m.download(g).unwrap();
        let b = best_matches(&s, m.width(), m.height(), 1, 1, MatchMethod::CcoeffNormed)[0];
        best.push((level, b));
    }
    let (level, b) = best
        .iter()
        .max_by(|a, b| a.1.score.total_cmp(&b.1.score))
        .unwrap();
    assert_eq!(*level, 1);
    assert_eq!((b.x, b.y), (50.0, 30.0));
    assert!(b.score > 0.9999, "{}", b.score);
}

#[test]
fn best_matches_suppresses_neighbours_and_bad_input_is_an_error() {
    // Two peaks 3 pixels apart and one far away.
    let mut s = vec![0.0f32; 20 * 10];
    s[2 * 20 + 2] = 0.9;
    s[2 * 20 + 5] = 0.8;
    s[8 * 20 + 15] = 0.7;
    let m = best_matches(&s, 20, 10, 2, 4, MatchMethod::CcoeffNormed);
    let pos: Vec<(f32, f32)> = m.iter().map(|m| (m.x, m.y)).collect();
    assert_eq!(
        pos,
        [(2.0, 2.0), (15.0, 8.0)],
        "the 0.8 peak is within 4 px of 0.9"
    );
    let m = best_matches(&s, 20, 10, 3, 1, MatchMethod::CcoeffNormed);
    let pos: Vec<(f32, f32)> = m.iter().map(|m| (m.x, m.y)).collect();
    assert_eq!(pos, [(2.0, 2.0), (5.0, 2.0), (15.0, 8.0)]);
    // Lowest first for squared differences.
    let m = best_matches(&s, 20, 10, 1, 1, MatchMethod::SqDiff);
    assert_eq!(m[0].score, 0.0);
    let g = gpu();
    let img = upload_gray(&crate::common::random(20, 10, 1, 1));
    let templ = Template::from_slice(g, 21, 5, &vec![1.0; 105]).unwrap();
    let mut rec = g.recorder();
    let e = rec
        .match_template(&img, &templ, MatchMethod::SqDiff)
        .unwrap_err();
    assert!(e.to_string().contains("larger than the 20x10 image"), "{e}");
    assert!(Template::from_slice(g, 3, 3, &[1.0; 8]).is_err());
    assert!(Template::from_slice(g, 1, 1, &[f32::NAN]).is_err());
}
