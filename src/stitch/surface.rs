//! Cylindrical and spherical panoramas: the views as cameras that turn about one centre
//! (OpenCV's `HomographyBasedEstimator` and its Cylindrical / Spherical warpers).
//!
//! - Focal length: OpenCV's `focalsFromHomography` equations on each link's homography in centred
//!   coordinates, `sqrt(f_a f_b)` per link where both are defined, the median over the links
//!   (the mean of width + height per view where fewer than `views - 1` links give one, as
//!   OpenCV's `estimateFocal`).
//! - Rotations: a view's homography into the reference, `H = T_ref K R^T K^-1 T^-1` (T moving
//!   the centre to the origin), gives `R^T = K^-1 T_ref^-1 H T K` up to scale, made
//!   orthonormal from its optical axis on (Gram-Schmidt). The reference's R is I.
//! - The surface: the panorama's scale is the focal length (pixels per radian, as OpenCV's
//!   `warped_image_scale`); its extent the bounding box of every view's border mapped onto it.
//! - Bundle adjustment: the focal length and the rotations refined together by
//!   Levenberg-Marquardt on the reprojection error of the links' inlier matches
//!   ([`bundle_adjust`]), then OpenCV's horizontal wave correction ([`wave_correct`]).

use glam::{DMat3, DVec3};

use super::Link;
use crate::error::{Error, Result};
use crate::geometry::mat3_of;
use crate::image::{Complex, GpuImage};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// The surface a cylindrical or spherical panorama is drawn on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Surface {
    Cylinder,
    Sphere,
}

/// Where one view lands on the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SurfacePlacement {
    pub surface: Surface,
    /// World to camera.
    pub rotation: DMat3,
    pub focal: f64,
    /// The view's centre (half its width and height), pixels.
    pub centre: [f64; 2],
    /// Canvas pixels per radian.
    pub scale: f64,
    /// The surface coordinates (scaled) of canvas pixel (0, 0).
    pub origin: [f64; 2],
}

impl SurfacePlacement {
    /// The same placement on a canvas `zoom` times as large.
    pub(crate) fn zoomed(&self, zoom: f64) -> SurfacePlacement {
        SurfacePlacement {
            scale: self.scale * zoom,
            origin: [self.origin[0] * zoom, self.origin[1] * zoom],
            ..*self
        }
    }

    /// Records the canvas's map into this view (see `stitch/surface_map`).
    pub(crate) fn record_map(
        &self,
        rec: &mut Recorder<'_>,
        (w, h): (u32, u32),
    ) -> Result<GpuImage<Complex>> {
        let map = rec.output::<Complex>(w, h)?;
        let pipe = rec
            .gpu()
            .pipeline(Kernel::StitchSurfaceMap, &Spec::plain())?;
        let r = self.rotation;
        let row = |i: usize, w: f64| {
            let v = r.row(i);
            [v.x as f32, v.y as f32, v.z as f32, w as f32]
        };
        let kind = match self.surface {
            Surface::Cylinder => 0u32,
            Surface::Sphere => 1,
        };
        let mut words: Vec<u32> = vec![w, h, kind, 0];
        for v in [
            row(0, self.scale),
            row(1, self.focal),
            row(2, 0.0),
            [
                self.origin[0] as f32,
                self.origin[1] as f32,
                self.centre[0] as f32,
                self.centre[1] as f32,
            ],
        ] {
            words.extend(v.map(f32::to_bits));
        }
        let uniform = rec.uniform(bytemuck::cast_slice(&words));
        let bind = rec.bind_group(
            &pipe,
            &[uniform.buffer().as_entire_buffer_binding(), map.binding()],
        );
        rec.run(
            "stitch_surface_map",
            &[(pipe, bind, [w.div_ceil(16), h.div_ceil(16), 1])],
        );
        Ok(map)
    }
}

/// Surface coordinates (radians, before the scale) of a world ray.
pub(crate) fn surface_point(surface: Surface, ray: DVec3) -> [f64; 2] {
    let u = ray.x.atan2(ray.z);
    match surface {
        Surface::Cylinder => [u, ray.y / ray.x.hypot(ray.z)],
        Surface::Sphere => [
            u,
            std::f64::consts::PI - (ray.y / ray.length()).clamp(-1.0, 1.0).acos(),
        ],
    }
}

/// The world ray of surface coordinates (radians, before the scale): [`surface_point`]'s
/// inverse.
pub(crate) fn surface_ray(surface: Surface, u: f64, v: f64) -> DVec3 {
    match surface {
        Surface::Cylinder => DVec3::new(u.sin(), v, u.cos()),
        Surface::Sphere => DVec3::new(v.sin() * u.sin(), -v.cos(), v.sin() * u.cos()),
    }
}

/// Whether the views go all the way round: each of 720 longitudes seen by some view at one
/// of 9 heights across the panorama's `[v0, v1]` (scaled surface coordinates).
pub(crate) fn full_turn(
    surface: Surface,
    sizes: &[(u32, u32)],
    rotations: &[DMat3],
    focal: f64,
    [v0, v1]: [f64; 2],
) -> bool {
    const LONGITUDES: usize = 720;
    const HEIGHTS: usize = 9;
    (0..LONGITUDES).all(|k| {
        let u = std::f64::consts::TAU * (k as f64 + 0.5) / LONGITUDES as f64 - std::f64::consts::PI;
        (0..HEIGHTS).any(|j| {
            let v = (v0 + (v1 - v0) * (j as f64 + 0.5) / HEIGHTS as f64) / focal;
            let ray = surface_ray(surface, u, v);
            sizes.iter().zip(rotations).any(|(&(w, h), r)| {
                let q = *r * ray;
                q.z > 0.0
                    && (focal * q.x / q.z).abs() <= f64::from(w) / 2.0
                    && (focal * q.y / q.z).abs() <= f64::from(h) / 2.0
            })
        })
    })
}

/// The focal lengths of both views (`None` where the homography does not determine one) of
/// a homography in centred coordinates that maps view a onto view b, by the two equations
/// of OpenCV's `focalsFromHomography` for each; each focal is taken from the equation whose
/// denominator is the larger (the better conditioned: a turn about one axis leaves the
/// other's 0 / 0), the other where that one gives no positive square. OpenCV orders the two
/// candidates by size before it picks, which can take the ill-conditioned one.
pub(crate) fn focals_from_homography(h: &[[f64; 3]; 3]) -> (Option<f64>, Option<f64>) {
    let h: Vec<f64> = h.iter().flatten().copied().collect();
    let pick = |d1: f64, d2: f64, v1: f64, v2: f64| -> Option<f64> {
        let (first, second) = if d1.abs() > d2.abs() {
            (v1, v2)
        } else {
            (v2, v1)
        };
        [first, second]
            .into_iter()
            .find(|v| v.is_finite() && *v > 0.0)
            .map(f64::sqrt)
    };
    let d1 = h[6] * h[7];
    let d2 = (h[7] - h[6]) * (h[7] + h[6]);
    let v1 = -(h[0] * h[1] + h[3] * h[4]) / d1;
    let v2 = (h[0] * h[0] + h[3] * h[3] - h[1] * h[1] - h[4] * h[4]) / d2;
    let f_b = pick(d1, d2, v1, v2);
    let d1 = h[0] * h[3] + h[1] * h[4];
    let d2 = h[0] * h[0] + h[1] * h[1] - h[3] * h[3] - h[4] * h[4];
    let v1 = -h[2] * h[5] / d1;
    let v2 = (h[5] * h[5] - h[2] * h[2]) / d2;
    let f_a = pick(d1, d2, v1, v2);
    let finite = |f: Option<f64>| f.filter(|v| v.is_finite() && *v > 0.0);
    (finite(f_a), finite(f_b))
}

fn centring(c: [f64; 2]) -> DMat3 {
    mat3_of(&[[1.0, 0.0, c[0]], [0.0, 1.0, c[1]], [0.0, 0.0, 1.0]])
}

/// The focal length of the views (see the module's doc); `sizes` are the views' sizes.
pub(crate) fn estimate_focal(sizes: &[(u32, u32)], links: &[&Link]) -> f64 {
    let centre = |(w, h): (u32, u32)| [f64::from(w) / 2.0, f64::from(h) / 2.0];
    let mut focals: Vec<f64> = links
        .iter()
        .filter_map(|l| {
            let hc = centring(centre(sizes[l.b])).inverse()
                * mat3_of(&l.h)
                * centring(centre(sizes[l.a]));
            let hc = crate::geometry::rows_of(&(hc * (1.0 / hc.z_axis.z)));
            match focals_from_homography(&hc) {
                (Some(fa), Some(fb)) => Some((fa * fb).sqrt()),
                _ => None,
            }
        })
        .collect();
    if !focals.is_empty() && focals.len() + 1 >= sizes.len() {
        focals.sort_by(f64::total_cmp);
        let m = focals.len() / 2;
        if focals.len() % 2 == 1 {
            focals[m]
        } else {
            (focals[m - 1] + focals[m]) / 2.0
        }
    } else {
        sizes
            .iter()
            .map(|&(w, h)| f64::from(w) + f64::from(h))
            .sum::<f64>()
            / sizes.len() as f64
    }
}

/// The rotation whose columns are those of `m` (up to scale and sign) made orthonormal
/// from the third on (Gram-Schmidt): exact for `m = s R`, and otherwise the one that keeps
/// `m`'s optical axis (its third column: where the view's centre looks), then its x axis as
/// far as it is orthogonal to that. (The nearest rotation in norm would halve a shear, which
/// is what a homography of a sideways shift becomes.)
pub(crate) fn rotation_from(m: DMat3) -> Option<DMat3> {
    let det = m.determinant();
    if !det.is_finite() || det.abs() < 1e-300 {
        return None;
    }
    let m = if det < 0.0 { -m } else { m };
    let z = m.z_axis.normalize();
    let x = (m.x_axis - z * m.x_axis.dot(z)).normalize();
    let y = z.cross(x);
    let q = DMat3::from_cols(x, y, z);
    q.to_cols_array().iter().all(|v| v.is_finite()).then_some(q)
}

/// Each view's rotation (world to camera, the reference's I) from its homography into the
/// reference (pixels to pixels) and the focal length.
pub(crate) fn rotations(
    sizes: &[(u32, u32)],
    reference: usize,
    to_reference: &[[[f64; 3]; 3]],
    focal: f64,
) -> Result<Vec<DMat3>> {
    let k = DMat3::from_diagonal(DVec3::new(focal, focal, 1.0));
    let centre = |(w, h): (u32, u32)| [f64::from(w) / 2.0, f64::from(h) / 2.0];
    let t_ref = centring(centre(sizes[reference]));
    to_reference
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let rt = k.inverse() * t_ref.inverse() * mat3_of(h) * centring(centre(sizes[i])) * k;
            rotation_from(rt).map(|q| q.transpose()).ok_or_else(|| {
                Error::param(
                    "views",
                    format!("view {i}'s homography into the reference is not a rotation"),
                )
            })
        })
        .collect()
}

/// Bundle adjustment (OpenCV's `BundleAdjusterReproj`, without its principal points and
/// aspect): the shared focal length and every view's rotation but the reference's refined by
/// Levenberg-Marquardt over the links' inlier matches, each match reprojected both ways (a's
/// point through a's camera onto b, and b's onto a), at most [`BA_PAIRS`] matches a link.
/// Keeps the start where the adjustment does not lower the squared reprojection error.
pub(crate) fn bundle_adjust(
    sizes: &[(u32, u32)],
    links: &[&Link],
    reference: usize,
    focal: f64,
    rotations: Vec<DMat3>,
) -> (f64, Vec<DMat3>) {
    let n = sizes.len();
    let centre = |i: usize| {
        DVec3::new(
            f64::from(sizes[i].0) / 2.0,
            f64::from(sizes[i].1) / 2.0,
            0.0,
        )
    };
    // The matches used: evenly spaced through each link's inliers.
    let mut obs: Vec<(usize, usize, [f64; 2], [f64; 2])> = Vec::new();
    for l in links {
        let step = l.pairs.len().div_ceil(BA_PAIRS).max(1);
        for &(pa, pb) in l.pairs.iter().step_by(step) {
            obs.push((l.a, l.b, pa, pb));
        }
    }
    if obs.is_empty() {
        return (focal, rotations);
    }
    // Parameters: ln f, then a rotation increment (axis times angle) per view but the
    // reference's.
    let free: Vec<usize> = (0..n).filter(|&i| i != reference).collect();
    let m = 1 + 3 * free.len();
    let apply = |x: &[f64]| -> (f64, Vec<DMat3>) {
        let f = focal * x[0].exp();
        let mut r = rotations.clone();
        for (k, &i) in free.iter().enumerate() {
            let w = DVec3::new(x[1 + 3 * k], x[2 + 3 * k], x[3 + 3 * k]);
            let angle = w.length();
            if angle > 0.0 {
                r[i] = DMat3::from_axis_angle(w / angle, angle) * rotations[i];
            }
        }
        (f, r)
    };
    let residuals = |x: &[f64]| -> Vec<f64> {
        let (f, r) = apply(x);
        let project = |from: usize, to: usize, p: [f64; 2]| -> [f64; 2] {
            let c = centre(from);
            let ray = r[from].transpose() * DVec3::new((p[0] - c.x) / f, (p[1] - c.y) / f, 1.0);
            let q = r[to] * ray;
            let z = if q.z.abs() < 1e-9 { 1e-9 } else { q.z };
            let c = centre(to);
            [f * q.x / z + c.x, f * q.y / z + c.y]
        };
        let mut out = Vec::with_capacity(4 * obs.len());
        for &(a, b, pa, pb) in &obs {
            let qb = project(a, b, pa);
            let qa = project(b, a, pb);
            out.extend([qb[0] - pb[0], qb[1] - pb[1], qa[0] - pa[0], qa[1] - pa[1]]);
        }
        out
    };
    match crate::geometry::levenberg_marquardt(vec![0.0; m], residuals, 50) {
        Some(x) => apply(&x),
        None => (focal, rotations),
    }
}

/// OpenCV's horizontal wave correction (`waveCorrect(.., WAVE_CORRECT_HORIZ)`): the world
/// turned so that its vertical axis is the one most orthogonal to every camera's x axis (the
/// least eigenvector of the sum of x x^T) and its z axis the cameras' mean view direction
/// made orthogonal to it, x signed along the cameras' x: a sweep then lies along the
/// panorama's horizon. Unchanged where the x axes do not determine a vertical (all parallel:
/// a single row of views shifted rather than turned).
pub(crate) fn wave_correct(rotations: &[DMat3]) -> Vec<DMat3> {
    let mut moment = [[0.0f64; 3]; 3];
    let mut view = DVec3::ZERO;
    for r in rotations {
        let x = r.row(0);
        for (a, row) in moment.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v += x[a] * x[b];
            }
        }
        view += r.row(2);
    }
    let (values, vecs) = crate::geometry::jacobi(moment);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    // The vertical must be the one clear null direction.
    if values[order[1]] <= 1e-6 * values[order[2]].max(f64::MIN_POSITIVE) {
        return rotations.to_vec();
    }
    let k = order[0];
    let mut up = DVec3::new(vecs[0][k], vecs[1][k], vecs[2][k]);
    let mut x = up.cross(view);
    if x.length() <= 1e-12 {
        return rotations.to_vec();
    }
    x = x.normalize();
    if rotations.iter().map(|r| x.dot(r.row(0))).sum::<f64>() < 0.0 {
        x = -x;
        up = -up;
    }
    let z = x.cross(up);
    // New world coordinates w' = W w, W's rows x, up, z; world' to camera is R W^T.
    let w = DMat3::from_cols(x, up, z).transpose();
    rotations.iter().map(|r| *r * w.transpose()).collect()
}

/// Matches a link contributes to the bundle adjustment at most.
pub(crate) const BA_PAIRS: usize = 200;

/// The bounding box (scaled surface coordinates) of every view's border on the surface.
pub(crate) fn surface_bounds(
    surface: Surface,
    sizes: &[(u32, u32)],
    rotations: &[DMat3],
    focal: f64,
) -> [f64; 4] {
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for (&(w, h), r) in sizes.iter().zip(rotations) {
        let (w, h) = (f64::from(w), f64::from(h));
        let steps = 64;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            for p in [[t * w, 0.0], [t * w, h], [0.0, t * h], [w, t * h]] {
                let ray = r.transpose()
                    * DVec3::new((p[0] - w / 2.0) / focal, (p[1] - h / 2.0) / focal, 1.0);
                let [u, v] = surface_point(surface, ray);
                b = [
                    b[0].min(u * focal),
                    b[1].min(v * focal),
                    b[2].max(u * focal),
                    b[3].max(v * focal),
                ];
            }
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cameras turning about a vertical axis in a world tilted by 0.2 rad: the correction
    /// puts every camera's x axis back on the horizon and keeps their relative turns; cameras
    /// whose x axes are parallel are left alone.
    #[test]
    fn wave_correction_levels_a_tilted_sweep() {
        let tilt = DMat3::from_rotation_x(0.2) * DMat3::from_rotation_z(0.1);
        let rots: Vec<DMat3> = [-0.4, -0.1, 0.3]
            .iter()
            .map(|&a| DMat3::from_rotation_y(a) * tilt)
            .collect();
        let level = wave_correct(&rots);
        for (r, l) in rots.iter().zip(&level) {
            assert!(l.row(0).y.abs() < 1e-9, "x axis {:?}", l.row(0));
            // Relative turns kept: R_i R_0^T.
            let d = (*l * level[0].transpose()) - (*r * rots[0].transpose());
            assert!(d.to_cols_array().iter().all(|v| v.abs() < 1e-9));
        }
        let same = vec![tilt; 2];
        assert_eq!(wave_correct(&same), same);
    }

    /// Exact matches of three views of a turning camera (f = 300): from a focal 10 % off and
    /// rotations 0.02 rad off, the adjustment lands on the truth.
    #[test]
    fn bundle_adjustment_recovers_the_cameras() {
        let f = 300.0;
        let truth = [
            DMat3::from_rotation_y(-0.3),
            DMat3::IDENTITY,
            DMat3::from_rotation_y(0.3) * DMat3::from_rotation_x(0.05),
        ];
        let sizes = [(320u32, 240u32); 3];
        let project = |r: &DMat3, ray: DVec3| {
            let q = *r * ray;
            [f * q.x / q.z + 160.0, f * q.y / q.z + 120.0]
        };
        let mut links = Vec::new();
        for (a, b) in [(0usize, 1usize), (1, 2)] {
            let mut pairs = Vec::new();
            for k in 0..60 {
                // Rays between the two cameras' axes, spread over the overlap.
                let u = (k % 10) as f64 / 9.0 - 0.5;
                let v = (k / 10) as f64 / 5.0 - 0.5;
                let mid =
                    (truth[a].transpose() * DVec3::Z + truth[b].transpose() * DVec3::Z).normalize();
                let ray = mid + DVec3::new(0.25 * u, 0.5 * v, 0.0);
                pairs.push((project(&truth[a], ray), project(&truth[b], ray)));
            }
            links.push(Link {
                a,
                b,
                h: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                inliers: pairs.len(),
                pairs,
            });
        }
        let refs: Vec<&Link> = links.iter().collect();
        let start = vec![
            DMat3::from_rotation_z(0.02) * truth[0],
            truth[1],
            DMat3::from_rotation_x(-0.02) * truth[2],
        ];
        let (focal, rot) = bundle_adjust(&sizes, &refs, 1, 330.0, start);
        assert!((focal - f).abs() < 1e-3, "focal {focal}");
        for (r, t) in rot.iter().zip(&truth) {
            let err = (*r - *t)
                .to_cols_array()
                .iter()
                .map(|v| v.abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-5, "rotation off by {err}");
        }
    }

    #[test]
    fn focals_and_rotations_of_a_turning_camera() {
        // H = K R K^-1 in centred coordinates for f = 800 and a turn of 0.3 rad about y and
        // 0.05 about x: both focals are 800, and the rotation comes back.
        let f = 800.0;
        let k = DMat3::from_diagonal(DVec3::new(f, f, 1.0));
        let r = DMat3::from_rotation_y(0.3) * DMat3::from_rotation_x(0.05);
        let h = k * r * k.inverse();
        let h = crate::geometry::rows_of(&(h * (1.0 / h.z_axis.z)));
        let (fa, fb) = focals_from_homography(&h);
        assert!((fa.unwrap() - f).abs() < 1e-6 && (fb.unwrap() - f).abs() < 1e-6);
        let back = rotation_from(k.inverse() * mat3_of(&h) * k * -2.5).unwrap();
        let err = (back - r)
            .to_cols_array()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{err}");
    }
}
