//! Panorama stitching of views under homographies (OpenCV's `Stitcher` in its planar form,
//! `cv2.Stitcher_create(cv2.Stitcher_SCANS)`-like, with a plane warper):
//!
//! 1. SIFT features of every view ([`Gpu::sift`]); each pair of views matched (2 nearest,
//!    Lowe's ratio) and related by RANSAC ([`Gpu::relate_features`]). A pair is kept when
//!    it has `min_inliers` inliers and, as OpenCV's matcher requires, more than
//!    `confidence (8 + 0.3 matches)` (`confidence` 1 by default, OpenCV's
//!    `panoConfidenceThresh`).
//! 2. The maximum spanning tree of the kept pairs (by inlier count); the reference view is the
//!    one with the most inliers to its neighbours in the tree, and each view's homography into
//!    the reference's plane is the product along its path. Views the tree cannot reach are an
//!    error naming them ([`Error::NoOverlap`]).
//! 3. Each view (RGBA) warped into the panorama's canvas bilinearly, with a centre weight (1
//!    at the centre falling linearly to 0 at the edges, in the view's own pixels) warped
//!    alongside. [`Warp::Plane`] keeps the reference's plane (the canvas the bounding box of
//!    all warped corners); [`Warp::Cylinder`] and [`Warp::Sphere`] take the views as cameras
//!    turning about one centre, with a focal length and rotations estimated from the
//!    homographies, refined by bundle adjustment and levelled by wave correction, and draw
//!    them on a cylinder or a sphere (see `surface.rs`: OpenCV's HomographyBasedEstimator,
//!    BundleAdjusterReproj without principal points, waveCorrect and its warpers). The
//!    bundle adjustment takes every related pair, so a loop of views closes. Views that go
//!    all the way round (every longitude seen) make a full turn: the canvas is exactly one
//!    turn wide from -pi (its scale the width over 2 pi), and it is blended on a canvas wider
//!    by the blend's reach each side, where the surface repeats, before the turn is cut out,
//!    so the last column continues into the first ([`Panorama::full_turn`]).
//! 4. Exposure: OpenCV's GainCompensator, one gain per view from the mean intensities (the
//!    norm of the colour vector, as OpenCV's) of every overlap, found on a copy of the canvas
//!    at most [`GAIN_SIDE`] pixels a side, minimising
//!    `sum N_ij ((g_i I_ij - g_j I_ji)^2 / 10^2 + (1 - g_i)^2 / 0.1^2)`.
//! 5. Blending: feathering (the views averaged under their centre weights) or multi-band
//!    (Burt and Adelson: each view's Laplacian pyramid summed under its seam mask's Gaussian
//!    pyramid, the seams a weighted Voronoi partition by centre weight, then collapsed).
//!    Pixels no view reaches are transparent (alpha 0).

mod surface;

use surface::{Surface, SurfacePlacement};

use crate::border::Border;
use crate::color::Luma;
use crate::error::{Error, Result};
use crate::features::{Detector, Relate, ViewFeatures};
use crate::geometry::{apply_homography, invert_homography, mat3_of, rows_of, Interp};
use crate::gpu::Gpu;
use crate::image::{Complex, FloatPixel, GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec};
use crate::recording::{OpTiming, Recorder};

/// Side of the reduced canvas the exposure gains are measured on.
pub const GAIN_SIDE: u32 = 512;
/// A full turn's canvas is blended this many times 2^levels columns wider each side.
const TURN_REACH: u32 = 4;
/// Most pixels of a panorama (more means views far from the reference's plane).
pub const MAX_PANORAMA_PIXELS: u64 = 64 << 20;

/// How the warped views are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    /// Each pixel the average of the views there under their centre weights.
    Feather,
    /// Laplacian-pyramid blending over `bands` levels (OpenCV's MultiBandBlender, 5 bands).
    MultiBand {
        /// Pyramid levels.
        bands: u32,
    },
}

/// The surface the panorama is drawn on (OpenCV's warpers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Warp {
    /// The reference view's plane (`PlaneWarper`): straight lines stay straight; views far
    /// from the reference stretch.
    #[default]
    Plane,
    /// A cylinder about the cameras' vertical axis (`CylindricalWarper`): wide horizontal
    /// sweeps.
    Cylinder,
    /// A sphere (`SphericalWarper`): sweeps in both directions.
    Sphere,
}

impl Warp {
    /// Parses `plane`, `cylinder` (or `cylindrical`), `sphere` (or `spherical`).
    pub fn parse(s: &str) -> Option<Warp> {
        Some(match s.to_ascii_lowercase().as_str() {
            "plane" | "planar" => Warp::Plane,
            "cylinder" | "cylindrical" => Warp::Cylinder,
            "sphere" | "spherical" => Warp::Sphere,
            _ => return None,
        })
    }
}

/// Parameters of [`Gpu::stitch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stitch {
    /// Features, matching and RANSAC between pairs of views.
    pub relate: Relate,
    /// The surface the panorama is drawn on.
    pub warp: Warp,
    /// OpenCV's horizontal wave correction of a cylinder or sphere (the horizon straightened
    /// along the sweep); a plane keeps the reference's.
    pub wave_correct: bool,
    /// Blending.
    pub blend: Blend,
    /// Exposure compensation (gains per view).
    pub exposure: bool,
    /// OpenCV's `panoConfidenceThresh`: two views are related only where their RANSAC
    /// inliers exceed this times `8 + 0.3 matches` (OpenCV's pair confidence `inliers / (8 +
    /// 0.3 matches)` above it); 1 by default, as OpenCV's.
    pub confidence: f64,
}

impl Default for Stitch {
    fn default() -> Self {
        Stitch {
            relate: Relate::default(),
            warp: Warp::Plane,
            wave_correct: true,
            blend: Blend::MultiBand { bands: 5 },
            exposure: true,
            confidence: 1.0,
        }
    }
}

/// A stitched panorama.
pub struct Panorama {
    /// The panorama (RGBA, 0..255; alpha 0 where no view reaches).
    pub image: GpuImage<Rgba>,
    /// The reference view (whose plane a planar panorama lies in; whose camera's frame is
    /// the world's on a cylinder or sphere, before the wave correction turns it).
    pub reference: usize,
    /// Each view's homography into the panorama's pixels (plane), or into the reference
    /// view's pixels (cylinder, sphere).
    pub placements: Vec<[[f64; 3]; 3]>,
    /// The cameras' focal length (pixels), from the homographies and the bundle adjustment;
    /// `None` for a plane.
    pub focal: Option<f64>,
    /// The canvas's pixels per radian on a cylinder or sphere: the focal length, or for a
    /// full turn the canvas's width over 2 pi (the focal length adjusted so that a turn is a
    /// whole number of columns); `None` for a plane.
    pub scale: Option<f64>,
    /// The views go all the way round (cylinder, sphere): the canvas is one turn wide,
    /// from -pi, and its last column continues into its first (blended across).
    pub full_turn: bool,
    /// Each view's rotation (world to camera; the reference's the identity but for the wave
    /// correction), row-major; the identity for a plane.
    pub rotations: Vec<[[f64; 3]; 3]>,
    /// The surface coordinates (radians) of the canvas's pixel (0, 0) (cylinder, sphere):
    /// pixel (x, y) is (u, v) = (x / scale + origin[0], y / scale + origin[1]).
    pub origin: [f64; 2],
    /// Each view's exposure gain (1 without compensation).
    pub gains: Vec<f64>,
    /// The pairs of the spanning tree, with their inlier counts.
    pub links: Vec<(usize, usize, usize)>,
}

/// One related pair: `h` maps view `a` onto view `b`.
pub(crate) struct Link {
    a: usize,
    b: usize,
    h: [[f64; 3]; 3],
    inliers: usize,
    /// The inlier matches' positions, (in a, in b).
    pairs: Vec<([f64; 2], [f64; 2])>,
}

impl Gpu {
    /// Stitches `views` (RGBA, 0..255, opaque: alpha 255) into one panorama (see the
    /// module's doc).
    pub fn stitch(&self, views: &[GpuImage<Rgba>], params: &Stitch) -> Result<Panorama> {
        self.stitch_timed(views, params, &mut Vec::new())
    }

    /// As [`Gpu::stitch`], adding the GPU time of the detection and blending submissions to
    /// `timings` (matching and RANSAC, a few milliseconds, are not timed).
    pub fn stitch_timed(
        &self,
        views: &[GpuImage<Rgba>],
        params: &Stitch,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Panorama> {
        if views.len() < 2 {
            return Err(Error::param(
                "views",
                format!("stitching needs at least two images, got {}", views.len()),
            ));
        }
        if let Blend::MultiBand { bands } = params.blend {
            if !(1..=10).contains(&bands) {
                return Err(Error::param(
                    "bands",
                    format!("multi-band blending takes 1 to 10 bands, got {bands}"),
                ));
            }
        }
        if !(params.confidence.is_finite() && params.confidence >= 0.0) {
            return Err(Error::param(
                "confidence",
                format!(
                    "the pair confidence threshold must be a number of 0 or more, got {}",
                    params.confidence
                ),
            ));
        }
        let features = self.stitch_features(views, &params.relate.detector, timings)?;
        let links = self.pair_links(&features, &params.relate, params.confidence)?;
        let (tree, reference) = spanning_tree(views.len(), &links)?;
        let to_reference = chain_homographies(views.len(), reference, &tree, &links)?;
        let sizes: Vec<(u32, u32)> = views.iter().map(|v| (v.width(), v.height())).collect();
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let (size, places, focal, rotations, origin, scale, wrap) = match params.warp {
            Warp::Plane => {
                let (size, placements) = plane_canvas(&sizes, &to_reference)?;
                let places: Vec<Placement> =
                    placements.iter().map(|&h| Placement::Plane(h)).collect();
                (
                    size,
                    places,
                    None,
                    vec![identity; views.len()],
                    [0.0; 2],
                    1.0,
                    false,
                )
            }
            Warp::Cylinder | Warp::Sphere => {
                let surface = if params.warp == Warp::Cylinder {
                    Surface::Cylinder
                } else {
                    Surface::Sphere
                };
                let tree_links: Vec<&Link> = tree.iter().map(|&k| &links[k]).collect();
                let focal = surface::estimate_focal(&sizes, &tree_links);
                let rotations = surface::rotations(&sizes, reference, &to_reference, focal)?;
                // Every related pair, not only the tree's: a loop of views (a full turn)
                // closes, its error shared out.
                let all_links: Vec<&Link> = links.iter().collect();
                let (focal, rotations) =
                    surface::bundle_adjust(&sizes, &all_links, reference, focal, rotations);
                let rotations = if params.wave_correct {
                    surface::wave_correct(&rotations)
                } else {
                    rotations
                };
                let [u0, v0, u1, v1] = surface::surface_bounds(surface, &sizes, &rotations, focal);
                // All the way round: the canvas is one turn, its columns wrapping.
                let turn = surface::full_turn(surface, &sizes, &rotations, focal, [v0, v1]);
                let (scale, u0, cw) = if turn {
                    let cw = (std::f64::consts::TAU * focal).round();
                    let scale = cw / std::f64::consts::TAU;
                    (scale, -std::f64::consts::PI * scale, cw)
                } else {
                    (focal, u0, (u1 - u0).ceil())
                };
                let (v0, v1) = (v0 * scale / focal, v1 * scale / focal);
                let ch = (v1 - v0).ceil();
                if !(cw * ch <= MAX_PANORAMA_PIXELS as f64 && cw <= 16384.0 && ch <= 16384.0) {
                    return Err(too_wide());
                }
                let places = rotations
                    .iter()
                    .zip(&sizes)
                    .map(|(r, &(w, h))| {
                        Placement::Surface(SurfacePlacement {
                            surface,
                            rotation: *r,
                            focal,
                            centre: [f64::from(w) / 2.0, f64::from(h) / 2.0],
                            scale,
                            origin: [u0, v0],
                        })
                    })
                    .collect();
                let rows = rotations.iter().map(rows_of).collect();
                (
                    (cw as u32, ch as u32),
                    places,
                    Some(focal),
                    rows,
                    [u0 / scale, v0 / scale],
                    scale,
                    turn,
                )
            }
        };
        let (cw, ch) = size;
        let placements = match params.warp {
            Warp::Plane => places
                .iter()
                .map(|p| match p {
                    Placement::Plane(h) => *h,
                    Placement::Surface(_) => identity,
                })
                .collect(),
            _ => to_reference.clone(),
        };
        let gains = if params.exposure {
            self.exposure_gains(views, &places, (cw, ch))?
        } else {
            vec![1.0; views.len()]
        };
        let image = self.blend_views(
            views,
            &places,
            &gains,
            (cw, ch),
            params.blend,
            wrap,
            timings,
        )?;
        Ok(Panorama {
            image,
            reference,
            placements,
            focal,
            scale: focal.map(|_| scale),
            full_turn: wrap,
            rotations,
            origin,
            gains,
            links: tree
                .iter()
                .map(|&k| (links[k].a, links[k].b, links[k].inliers))
                .collect(),
        })
    }

    fn stitch_features(
        &self,
        views: &[GpuImage<Rgba>],
        detector: &Detector,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Vec<ViewFeatures>> {
        views
            .iter()
            .map(|v| {
                let mut rec = self.recorder();
                let grey = rec.to_gray(v, Luma::Rec601)?;
                timings.extend(rec.submit()?.ops);
                self.view_features_timed(&grey, detector, timings)
            })
            .collect()
    }

    /// Every pair of views that RANSAC relates well enough.
    fn pair_links(
        &self,
        features: &[ViewFeatures],
        relate: &Relate,
        confidence: f64,
    ) -> Result<Vec<Link>> {
        let mut links = Vec::new();
        for a in 0..features.len() {
            for b in a + 1..features.len() {
                let rel = match self.relate_features(&features[a], &features[b], relate) {
                    Ok(r) => r,
                    // Too few features or matches: the pair is not related.
                    Err(Error::InvalidParameter { name: "images", .. }) => continue,
                    Err(e) => return Err(e),
                };
                let inliers = rel.inlier_count();
                if inliers as f64 > confidence * (8.0 + 0.3 * rel.matches.len() as f64) {
                    let (ka, kb) = &rel.keypoints;
                    let pairs = rel
                        .matches
                        .iter()
                        .zip(&rel.inliers)
                        .filter(|(_, &inlier)| inlier)
                        .map(|(&(i, j), _)| {
                            (
                                [f64::from(ka[i].x), f64::from(ka[i].y)],
                                [f64::from(kb[j].x), f64::from(kb[j].y)],
                            )
                        })
                        .collect();
                    links.push(Link {
                        a,
                        b,
                        h: rel.h,
                        inliers,
                        pairs,
                    });
                }
            }
        }
        Ok(links)
    }

    /// OpenCV's GainCompensator on a reduced canvas: overlap counts and mean intensities of
    /// each pair of warped views, then the gains' normal equations.
    fn exposure_gains(
        &self,
        views: &[GpuImage<Rgba>],
        placements: &[Placement],
        (cw, ch): (u32, u32),
    ) -> Result<Vec<f64>> {
        let s = (f64::from(GAIN_SIDE) / f64::from(cw.max(ch))).min(1.0);
        let (sw, sh) = (
            ((f64::from(cw) * s).round() as u32).max(1),
            ((f64::from(ch) * s).round() as u32).max(1),
        );
        let n = views.len();
        // Every view warped in one recording, then read back.
        let mut rec = self.recorder();
        let mut warped = Vec::with_capacity(n);
        for (v, p) in views.iter().zip(placements) {
            let warper = p.zoomed(s).warper(&mut rec, (sw, sh))?;
            warped.push(warper.apply(&mut rec, v, (sw, sh))?);
        }
        rec.submit()?;
        let mut grey = Vec::with_capacity(n);
        let mut cover = Vec::with_capacity(n);
        for wv in &warped {
            // OpenCV's intensity: the norm of the colour vector; the alpha is the coverage.
            let px = wv.download(self)?;
            grey.push(
                px.iter()
                    .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
                    .collect::<Vec<f32>>(),
            );
            cover.push(px.iter().map(|p| p[3] / 255.0).collect::<Vec<f32>>());
        }
        // Only pixels fully inside a view count (bilinear edges blend with the black outside).
        let inside = |k: usize, i: usize| cover[k][i] > 0.999;
        let mut count = vec![vec![0f64; n]; n];
        let mut mean = vec![vec![0f64; n]; n];
        (0..(sw * sh) as usize).for_each(|i| {
            let here: Vec<usize> = (0..n).filter(|&k| inside(k, i)).collect();
            for &a in &here {
                let v = f64::from(grey[a][i]);
                for &b in &here {
                    count[a][b] += 1.0;
                    mean[a][b] += v;
                }
            }
        });
        for a in 0..n {
            for b in 0..n {
                if count[a][b] > 0.0 {
                    mean[a][b] /= count[a][b];
                }
            }
        }
        Ok(solve_gains(&count, &mean))
    }

    /// The views warped onto a `canvas` and blended. A full turn (`turn`) is blended on a
    /// canvas wider by the multi-band blend's reach each side (the surface repeats itself
    /// there, so each side sees what lies across the seam), then the middle turn is cut out:
    /// its last column continues into its first.
    #[allow(clippy::too_many_arguments)]
    fn blend_views(
        &self,
        views: &[GpuImage<Rgba>],
        placements: &[Placement],
        gains: &[f64],
        canvas: (u32, u32),
        blend: Blend,
        turn: bool,
        timings: &mut Vec<OpTiming>,
    ) -> Result<GpuImage<Rgba>> {
        let pad = match blend {
            Blend::MultiBand { bands } if turn => {
                let levels = bands
                    .min(crate::pyramid::max_levels(canvas.0, canvas.1))
                    .max(1);
                (TURN_REACH << levels).min(canvas.0)
            }
            _ => 0,
        };
        let shifted: Vec<Placement>;
        let placements = if pad > 0 {
            shifted = placements
                .iter()
                .map(|p| p.shifted(-f64::from(pad)))
                .collect();
            &shifted
        } else {
            placements
        };
        let (cw, ch) = (canvas.0 + 2 * pad, canvas.1);
        let mut rec = self.recorder();
        let mut warped = Vec::with_capacity(views.len());
        for (v, p) in views.iter().zip(placements) {
            let weight = GpuImage::<Gray>::from_slice(
                self,
                v.width(),
                v.height(),
                &centre_weights(v.width(), v.height()),
            )?;
            let warper = p.warper(&mut rec, (cw, ch))?;
            let image = warper.apply(&mut rec, v, (cw, ch))?;
            let w = warper.apply(&mut rec, &weight, (cw, ch))?;
            warped.push((image, w));
        }
        let zero_rgba = |rec: &mut Recorder<'_>, w: u32, h: u32| -> Result<GpuImage<Rgba>> {
            let img = rec.output::<Rgba>(w, h)?;
            rec.encoder().clear_buffer(img.buffer(), 0, None);
            Ok(img)
        };
        let zero_gray = |rec: &mut Recorder<'_>, w: u32, h: u32| -> Result<GpuImage<Gray>> {
            let img = rec.output::<Gray>(w, h)?;
            rec.encoder().clear_buffer(img.buffer(), 0, None);
            Ok(img)
        };
        let out = match blend {
            Blend::Feather => {
                let acc = zero_rgba(&mut rec, cw, ch)?;
                let acc_w = zero_gray(&mut rec, cw, ch)?;
                for ((image, w), &g) in warped.iter().zip(gains) {
                    accumulate(&mut rec, image, w, g, &acc, &acc_w)?;
                }
                let mean = normalize(&mut rec, &acc, &acc_w, false)?;
                normalize(&mut rec, &mean, &acc_w, true)?
            }
            Blend::MultiBand { bands } => {
                let top = zero_gray(&mut rec, cw, ch)?;
                let scratch = zero_gray(&mut rec, 1, 1)?;
                for (_, w) in &warped {
                    seam(&mut rec, w, &top, &scratch, 0)?;
                }
                let levels = bands.min(crate::pyramid::max_levels(cw, ch)).max(1);
                let mut acc: Vec<(GpuImage<Rgba>, GpuImage<Gray>)> = Vec::new();
                for ((image, w), &g) in warped.iter().zip(gains) {
                    let mask = zero_gray(&mut rec, cw, ch)?;
                    seam(&mut rec, w, &top, &mask, 1)?;
                    let lap = rec.laplacian_pyramid(image, levels, Border::Reflect101)?;
                    let gm = rec.gaussian_pyramid(&mask, levels, Border::Reflect101)?;
                    if acc.is_empty() {
                        for l in &lap {
                            let a = zero_rgba(&mut rec, l.width(), l.height())?;
                            let aw = zero_gray(&mut rec, l.width(), l.height())?;
                            acc.push((a, aw));
                        }
                    }
                    for ((l, m), (a, aw)) in lap.iter().zip(&gm).zip(&acc) {
                        accumulate(&mut rec, l, m, g, a, aw)?;
                    }
                }
                let mut levels_out = Vec::with_capacity(acc.len());
                for (a, aw) in &acc {
                    levels_out.push(normalize(&mut rec, a, aw, false)?);
                }
                let collapsed = rec.collapse_laplacian(&levels_out)?;
                // Covered pixels: those where some view's centre weight (so the maximum) is
                // positive.
                normalize(&mut rec, &collapsed, &top, true)?
            }
        };
        let out = if pad > 0 {
            let turn = rec.output::<Rgba>(canvas.0, ch)?;
            let px = std::mem::size_of::<[f32; 4]>() as u64;
            let (row, wide_row) = (u64::from(canvas.0) * px, u64::from(cw) * px);
            for y in 0..u64::from(ch) {
                rec.encoder().copy_buffer_to_buffer(
                    out.buffer(),
                    y * wide_row + u64::from(pad) * px,
                    turn.buffer(),
                    y * row,
                    row,
                );
            }
            turn
        } else {
            out
        };
        timings.extend(rec.submit()?.ops);
        Ok(out)
    }
}

fn too_wide() -> Error {
    Error::param(
        "views",
        format!(
            "the views spread too far: the panorama would exceed {MAX_PANORAMA_PIXELS} pixels or \
             16384 a side (a plane cannot hold views turned far from the reference: try \
             a cylinder or sphere warp)"
        ),
    )
}

/// Each pixel's centre weight: (1 - |2u - 1|)(1 - |2v - 1|) at pixel centres, u and v the
/// position across the view (positive everywhere inside).
fn centre_weights(w: u32, h: u32) -> Vec<f32> {
    let tent = |i: u32, n: u32| 1.0 - ((2.0 * (i as f32 + 0.5) / n as f32) - 1.0).abs();
    (0..h)
        .flat_map(|y| (0..w).map(move |x| tent(x, w) * tent(y, h)))
        .collect()
}

/// A homography, row-major.
type Homography = [[f64; 3]; 3];

/// Where a view lands on the canvas.
enum Placement {
    /// The homography from its pixels to the canvas's.
    Plane([[f64; 3]; 3]),
    /// Its camera on the cylinder or sphere.
    Surface(SurfacePlacement),
}

impl Placement {
    /// The same placement on a canvas whose columns start `dx` pixels further left.
    fn shifted(&self, dx: f64) -> Placement {
        match self {
            Placement::Plane(h) => {
                let shift = [[1.0, 0.0, -dx], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                Placement::Plane(rows_of(&(mat3_of(&shift) * mat3_of(h))))
            }
            Placement::Surface(s) => Placement::Surface(SurfacePlacement {
                origin: [s.origin[0] + dx, s.origin[1]],
                ..*s
            }),
        }
    }

    /// The same placement on a canvas `zoom` times as large.
    fn zoomed(&self, zoom: f64) -> Placement {
        match self {
            Placement::Plane(h) => {
                let scale = [[zoom, 0.0, 0.0], [0.0, zoom, 0.0], [0.0, 0.0, 1.0]];
                Placement::Plane(rows_of(&(mat3_of(&scale) * mat3_of(h))))
            }
            Placement::Surface(s) => Placement::Surface(s.zoomed(zoom)),
        }
    }

    /// What warps the view's images into a canvas of `size` (a surface's map recorded once).
    fn warper(&self, rec: &mut Recorder<'_>, size: (u32, u32)) -> Result<Warper> {
        Ok(match self {
            Placement::Plane(h) => Warper::Homography(*h),
            Placement::Surface(s) => Warper::Map(s.record_map(rec, size)?),
        })
    }
}

enum Warper {
    Homography([[f64; 3]; 3]),
    Map(GpuImage<Complex>),
}

impl Warper {
    /// `img` warped into a canvas of `size`, bilinear, zero outside.
    fn apply<P: FloatPixel>(
        &self,
        rec: &mut Recorder<'_>,
        img: &GpuImage<P>,
        size: (u32, u32),
    ) -> Result<GpuImage<P>> {
        let zero = Border::Constant(0.0);
        match self {
            Warper::Homography(h) => {
                rec.warp_perspective(img, h, size, Interp::Bilinear, zero, false)
            }
            Warper::Map(map) => rec.remap(img, map, Interp::Bilinear, zero),
        }
    }
}

/// The planar canvas: the bounding box of every view's corners under its homography into the
/// reference; its size and each view's homography into it.
fn plane_canvas(
    sizes: &[(u32, u32)],
    to_reference: &[[[f64; 3]; 3]],
) -> Result<((u32, u32), Vec<Homography>)> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for (&(w, h), m) in sizes.iter().zip(to_reference) {
        let (w, hh) = (f64::from(w), f64::from(h));
        for p in [[0.0, 0.0], [w, 0.0], [w, hh], [0.0, hh]] {
            let q = apply_homography(m, p);
            if !(q[0].is_finite() && q[1].is_finite()) {
                return Err(too_wide());
            }
            x0 = x0.min(q[0]);
            y0 = y0.min(q[1]);
            x1 = x1.max(q[0]);
            y1 = y1.max(q[1]);
        }
    }
    let (cw, ch) = ((x1 - x0).ceil(), (y1 - y0).ceil());
    if cw * ch > MAX_PANORAMA_PIXELS as f64 || cw > 16384.0 || ch > 16384.0 {
        return Err(too_wide());
    }
    let shift = [[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]];
    let placements = to_reference
        .iter()
        .map(|h| rows_of(&(mat3_of(&shift) * mat3_of(h))))
        .collect();
    Ok(((cw as u32, ch as u32), placements))
}

fn groups_for(count: u32) -> [u32; 3] {
    let g = count.div_ceil(256);
    [g.min(65535), g.div_ceil(65535), 1]
}

fn accumulate(
    rec: &mut Recorder<'_>,
    image: &GpuImage<Rgba>,
    weight: &GpuImage<Gray>,
    gain: f64,
    acc: &GpuImage<Rgba>,
    acc_w: &GpuImage<Gray>,
) -> Result<()> {
    image.same_size(weight, "stitch accumulate")?;
    let count = image.width() * image.height();
    let pipe = rec
        .gpu()
        .pipeline(Kernel::StitchAccumulate, &Spec::plain())?;
    let uniform = rec.uniform(bytemuck::cast_slice(&[
        count,
        (gain as f32).to_bits(),
        0,
        0,
    ]));
    let bind = rec.bind_group(
        &pipe,
        &[
            uniform.buffer().as_entire_buffer_binding(),
            image.binding(),
            weight.binding(),
            acc.binding(),
            acc_w.binding(),
        ],
    );
    rec.run("stitch_accumulate", &[(pipe, bind, groups_for(count))]);
    Ok(())
}

fn normalize(
    rec: &mut Recorder<'_>,
    acc: &GpuImage<Rgba>,
    acc_w: &GpuImage<Gray>,
    cover: bool,
) -> Result<GpuImage<Rgba>> {
    acc.same_size(acc_w, "stitch normalize")?;
    let (w, h) = (acc.width(), acc.height());
    let dst = rec.output::<Rgba>(w, h)?;
    let pipe = rec
        .gpu()
        .pipeline(Kernel::StitchNormalize, &Spec::plain())?;
    let uniform = rec.uniform(bytemuck::cast_slice(&[w * h, u32::from(cover), 0, 0]));
    let bind = rec.bind_group(
        &pipe,
        &[
            uniform.buffer().as_entire_buffer_binding(),
            acc.binding(),
            acc_w.binding(),
            dst.binding(),
        ],
    );
    rec.run("stitch_normalize", &[(pipe, bind, groups_for(w * h))]);
    Ok(dst)
}

fn seam(
    rec: &mut Recorder<'_>,
    weight: &GpuImage<Gray>,
    top: &GpuImage<Gray>,
    mask: &GpuImage<Gray>,
    mode: u32,
) -> Result<()> {
    let count = weight.width() * weight.height();
    let pipe = rec.gpu().pipeline(Kernel::StitchSeam, &Spec::plain())?;
    let uniform = rec.uniform(bytemuck::cast_slice(&[count, mode, 0, 0]));
    let bind = rec.bind_group(
        &pipe,
        &[
            uniform.buffer().as_entire_buffer_binding(),
            weight.binding(),
            top.binding(),
            mask.binding(),
        ],
    );
    rec.run("stitch_seam", &[(pipe, bind, groups_for(count))]);
    Ok(())
}

/// The maximum spanning tree (Kruskal, most inliers first) and its reference view: the one
/// with the most inliers over its tree links (ties: the lower index). Errors name the views
/// that the tree does not reach from the largest component.
fn spanning_tree(n: usize, links: &[Link]) -> Result<(Vec<usize>, usize)> {
    let mut order: Vec<usize> = (0..links.len()).collect();
    order.sort_by(|&x, &y| links[y].inliers.cmp(&links[x].inliers).then(x.cmp(&y)));
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut tree = Vec::new();
    for k in order {
        let (ra, rb) = (root(&mut parent, links[k].a), root(&mut parent, links[k].b));
        if ra != rb {
            parent[ra] = rb;
            tree.push(k);
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| root(&mut parent, i)).collect();
    let mut size = vec![0usize; n];
    for &r in &roots {
        size[r] += 1;
    }
    let main = (0..n)
        .max_by_key(|&r| (size[r], std::cmp::Reverse(r)))
        .unwrap_or(0);
    let apart: Vec<usize> = (0..n).filter(|&i| roots[i] != main).collect();
    if !apart.is_empty() {
        return Err(Error::NoOverlap {
            views: apart,
            detail: "no homography with enough inliers links them to the rest".into(),
        });
    }
    let mut score = vec![0usize; n];
    for &k in &tree {
        score[links[k].a] += links[k].inliers;
        score[links[k].b] += links[k].inliers;
    }
    let reference = (0..n)
        .max_by_key(|&i| (score[i], std::cmp::Reverse(i)))
        .unwrap_or(0);
    Ok((tree, reference))
}

/// Each view's homography into the reference's pixels, along the tree's paths.
fn chain_homographies(
    n: usize,
    reference: usize,
    tree: &[usize],
    links: &[Link],
) -> Result<Vec<[[f64; 3]; 3]>> {
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut to_ref: Vec<Option<[[f64; 3]; 3]>> = vec![None; n];
    to_ref[reference] = Some(identity);
    let mut frontier = vec![reference];
    while let Some(v) = frontier.pop() {
        let hv = to_ref[v].unwrap_or(identity);
        for &k in tree {
            let l = &links[k];
            // l.h maps a onto b.
            let (other, h_other_to_v) = if l.b == v && to_ref[l.a].is_none() {
                (l.a, l.h)
            } else if l.a == v && to_ref[l.b].is_none() {
                (l.b, invert_homography(&l.h)?)
            } else {
                continue;
            };
            to_ref[other] = Some(rows_of(&(mat3_of(&hv) * mat3_of(&h_other_to_v))));
            frontier.push(other);
        }
    }
    Ok(to_ref.into_iter().map(|h| h.unwrap_or(identity)).collect())
}

/// The gains minimising OpenCV's GainCompensator energy (alpha = 1 / 10^2 for intensity
/// differences, beta = 1 / 0.1^2 for the pull towards 1), by Gaussian elimination.
fn solve_gains(count: &[Vec<f64>], mean: &[Vec<f64>]) -> Vec<f64> {
    let n = count.len();
    let (alpha, beta) = (0.01, 100.0);
    let mut a = vec![vec![0f64; n]; n];
    let mut b = vec![0f64; n];
    for i in 0..n {
        for j in 0..n {
            b[i] += beta * count[i][j];
            a[i][i] += beta * count[i][j];
            if j == i {
                continue;
            }
            a[i][i] += 2.0 * alpha * mean[i][j] * mean[i][j] * count[i][j];
            a[i][j] -= 2.0 * alpha * mean[i][j] * mean[j][i] * count[i][j];
        }
    }
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        if a[col][col].abs() < 1e-12 {
            return vec![1.0; n];
        }
        let pivot_row = a[col].clone();
        for row in 0..n {
            if row != col {
                let f = a[row][col] / pivot_row[col];
                for (x, p) in a[row].iter_mut().zip(&pivot_row).skip(col) {
                    *x -= f * p;
                }
                b[row] -= f * b[col];
            }
        }
    }
    (0..n).map(|i| b[i] / a[i][i]).collect()
}

/// Every specialisation of the stitching kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [
        Kernel::StitchAccumulate,
        Kernel::StitchNormalize,
        Kernel::StitchSeam,
        Kernel::StitchSurfaceMap,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenCV's energy, whose normal equations solve_gains solves.
    fn energy(g: &[f64], count: &[Vec<f64>], mean: &[Vec<f64>]) -> f64 {
        let n = g.len();
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    e += 0.01 * count[i][j] * (g[i] * mean[i][j] - g[j] * mean[j][i]).powi(2);
                }
                e += 100.0 * count[i][j] * (1.0 - g[i]).powi(2);
            }
        }
        e
    }

    #[test]
    fn gains_minimise_opencvs_energy() {
        // View 1 reads 20% brighter in the overlap, view 2 overlaps view 1 only.
        let count = vec![
            vec![1000.0, 500.0, 0.0],
            vec![500.0, 1000.0, 300.0],
            vec![0.0, 300.0, 800.0],
        ];
        let mean = vec![
            vec![100.0, 100.0, 0.0],
            vec![120.0, 120.0, 90.0],
            vec![0.0, 70.0, 70.0],
        ];
        let g = solve_gains(&count, &mean);
        let e0 = energy(&g, &count, &mean);
        for k in 0..3 {
            for d in [-1e-3, 1e-3] {
                let mut h = g.clone();
                h[k] += d;
                assert!(energy(&h, &count, &mean) > e0, "{g:?} is not the minimum");
            }
        }
        // The brighter view is darkened, the others brightened.
        assert!(g[0] > 1.0 && g[1] < 1.0 && g[2] > 1.0, "{g:?}");
    }
}
