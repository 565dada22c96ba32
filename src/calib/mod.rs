//! Camera calibration with OpenCV's semantics: the chessboard's corners
//! ([`Gpu::find_chessboard_corners`], [`Gpu::corner_sub_pix`], on the GPU) and Zhang's
//! calibration from them ([`calibrate_camera`], `cv2.calibrateCamera`, on the host).
//!
//! [`calibrate_camera`] starts as OpenCV does (`cvInitIntrinsicParams2D`: the principal point
//! at the image centre, the focal lengths from the orthogonality of each view's homography's
//! vanishing points, no distortion; each view's pose from its homography), then refines the
//! intrinsics (fx, fy, cx, cy), the 5 distortion coefficients and every view's pose together by
//! Levenberg-Marquardt on the reprojection error, in f64. The RMS error is OpenCV's:
//! `sqrt(sum of squared pixel errors / points)`.

mod chessboard;

pub use chessboard::SubPix;

use glam::{DMat3, DVec3};

use crate::error::{Error, Result};
use crate::geometry::{find_homography, rows_of, Camera, Distortion};

/// What [`calibrate_camera`] returns, as `cv2.calibrateCamera`'s `(rms, K, dist, rvecs,
/// tvecs)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The RMS reprojection error in pixels.
    pub rms: f64,
    /// The intrinsics and distortion (R and t the identity and zero).
    pub camera: Camera,
    /// Each view's rotation (Rodrigues vector), board to camera.
    pub rvecs: Vec<[f64; 3]>,
    /// Each view's translation, board to camera, in the board's units.
    pub tvecs: Vec<[f64; 3]>,
    /// Each view's RMS reprojection error.
    pub view_errors: Vec<f64>,
}

/// The board's corners in its own plane (z = 0): row after row of `cols`, `square` apart,
/// as OpenCV's samples make the object points.
pub fn board_points((cols, rows): (u32, u32), square: f64) -> Vec<[f64; 3]> {
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| [f64::from(c) * square, f64::from(r) * square, 0.0]))
        .collect()
}

/// The rotation of a Rodrigues vector.
pub fn rodrigues(r: [f64; 3]) -> [[f64; 3]; 3] {
    let v = DVec3::from(r);
    let theta = v.length();
    let m = if theta < 1e-12 {
        // First order: I + [r]x.
        DMat3::from_cols(
            DVec3::new(1.0, v.z, -v.y),
            DVec3::new(-v.z, 1.0, v.x),
            DVec3::new(v.y, -v.x, 1.0),
        )
    } else {
        DMat3::from_axis_angle(v / theta, theta)
    };
    rows_of(&m)
}

/// The Rodrigues vector of a rotation.
pub fn rodrigues_vector(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let m = crate::geometry::mat3_of(r);
    let q = glam::DQuat::from_mat3(&m).normalize();
    let q = if q.w < 0.0 { -q } else { q };
    let (axis, angle) = q.to_axis_angle();
    (axis * angle).into()
}

/// The pixel of board point `p` seen from pose (r, t) through intrinsics `k` = [fx, fy, cx,
/// cy, k1, k2, p1, p2, k3].
fn project(k: &[f64], r: &[[f64; 3]; 3], t: [f64; 3], p: [f64; 3]) -> [f64; 2] {
    let x = r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + t[0];
    let y = r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + t[1];
    let z = r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + t[2];
    let d = Distortion {
        k1: k[4],
        k2: k[5],
        p1: k[6],
        p2: k[7],
        k3: k[8],
    };
    let (xd, yd) = d.apply(x / z, y / z);
    [k[0] * xd + k[2], k[1] * yd + k[3]]
}

/// OpenCV's `cvInitIntrinsicParams2D` (aspect ratio free): the principal point at the image
/// centre and the focal lengths by least squares from each homography's two orthogonality
/// constraints.
fn initial_focal(
    homographies: &[[[f64; 3]; 3]],
    (w, h): (u32, u32),
) -> Option<(f64, f64, f64, f64)> {
    let (cx, cy) = ((f64::from(w) - 1.0) * 0.5, (f64::from(h) - 1.0) * 0.5);
    let mut ata = [[0.0f64; 2]; 2];
    let mut atb = [0.0f64; 2];
    for hm in homographies {
        // H with the centre taken out: rows 0 and 1 minus c times row 2.
        let col =
            |j: usize| DVec3::new(hm[0][j] - cx * hm[2][j], hm[1][j] - cy * hm[2][j], hm[2][j]);
        let (h0, h1) = (col(0), col(1));
        let (d1, d2) = ((h0 + h1) * 0.5, (h0 - h1) * 0.5);
        for (a, b) in [(h0, h1), (d1, d2)] {
            let (a, b) = (a.normalize(), b.normalize());
            let row = [a.x * b.x, a.y * b.y];
            let rhs = -a.z * b.z;
            for i in 0..2 {
                for j in 0..2 {
                    ata[i][j] += row[i] * row[j];
                }
                atb[i] += row[i] * rhs;
            }
        }
    }
    let det = ata[0][0] * ata[1][1] - ata[0][1] * ata[1][0];
    if det.abs() <= 1e-12 * (ata[0][0] * ata[1][1]).abs() {
        return None;
    }
    let f0 = (atb[0] * ata[1][1] - atb[1] * ata[0][1]) / det;
    let f1 = (ata[0][0] * atb[1] - ata[1][0] * atb[0]) / det;
    // OpenCV takes the magnitudes (noisy views can give a negative estimate).
    (f0 != 0.0 && f1 != 0.0 && f0.is_finite() && f1.is_finite())
        .then(|| ((1.0 / f0.abs()).sqrt(), (1.0 / f1.abs()).sqrt(), cx, cy))
}

/// A view's pose from its homography and the intrinsics (no distortion).
fn initial_pose(hm: &[[f64; 3]; 3], fx: f64, fy: f64, cx: f64, cy: f64) -> ([f64; 3], [f64; 3]) {
    let kinv = |j: usize| {
        DVec3::new(
            (hm[0][j] - cx * hm[2][j]) / fx,
            (hm[1][j] - cy * hm[2][j]) / fy,
            hm[2][j],
        )
    };
    let (m1, m2, m3) = (kinv(0), kinv(1), kinv(2));
    let mut lambda = 2.0 / (m1.length() + m2.length());
    if m3.z * lambda < 0.0 {
        lambda = -lambda;
    }
    let r1 = (m1 * lambda).normalize();
    let r2 = (m2 * lambda - r1 * r1.dot(m2 * lambda)).normalize();
    let r3 = r1.cross(r2);
    let t = m3 * lambda;
    let r = [[r1.x, r2.x, r3.x], [r1.y, r2.y, r3.y], [r1.z, r2.z, r3.z]];
    (rodrigues_vector(&r), t.into())
}

/// `cv2.calibrateCamera(objectPoints, imagePoints, imageSize, None, None)` for planar targets
/// (z = 0, as chessboards): at least 3 views of at least 4 points each (the same count within a
/// view on both sides).
pub fn calibrate_camera(
    object: &[Vec<[f64; 3]>],
    image: &[Vec<[f64; 2]>],
    size: (u32, u32),
) -> Result<Calibration> {
    if object.len() != image.len() {
        return Err(Error::param(
            "views",
            format!(
                "{} views of object points, {} of image points",
                object.len(),
                image.len()
            ),
        ));
    }
    if object.len() < 3 {
        return Err(Error::param(
            "views",
            format!(
                "calibration needs at least 3 usable views, got {}",
                object.len()
            ),
        ));
    }
    for (i, (o, p)) in object.iter().zip(image).enumerate() {
        if o.len() != p.len() || o.len() < 4 {
            return Err(Error::param(
                "views",
                format!(
                    "view {i}: {} object points and {} image points (4 or more of each, as many)",
                    o.len(),
                    p.len()
                ),
            ));
        }
        if o.iter().any(|q| q[2] != 0.0) {
            return Err(Error::param(
                "object points",
                format!("view {i}: the target must be planar (z = 0), as a chessboard"),
            ));
        }
        if o.iter()
            .flatten()
            .chain(p.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Err(Error::param(
                "points",
                format!("view {i}: points must be finite"),
            ));
        }
    }
    if size.0 == 0 || size.1 == 0 {
        return Err(Error::param(
            "image size",
            "the image size must be positive",
        ));
    }
    let homographies: Vec<[[f64; 3]; 3]> = object
        .iter()
        .zip(image)
        .map(|(o, p)| {
            let plane: Vec<[f64; 2]> = o.iter().map(|q| [q[0], q[1]]).collect();
            find_homography(&plane, p)
        })
        .collect::<Result<_>>()?;
    let (fx, fy, cx, cy) = initial_focal(&homographies, size).ok_or_else(|| {
        Error::param(
            "views",
            "the views do not determine the focal length (all fronto-parallel?)",
        )
    })?;
    let mut x0 = vec![fx, fy, cx, cy, 0.0, 0.0, 0.0, 0.0, 0.0];
    for hm in &homographies {
        let (r, t) = initial_pose(hm, fx, fy, cx, cy);
        x0.extend_from_slice(&r);
        x0.extend_from_slice(&t);
    }
    let residuals = |x: &[f64]| -> Vec<f64> {
        let mut out = Vec::new();
        for (v, (o, p)) in object.iter().zip(image).enumerate() {
            let pose = &x[9 + 6 * v..9 + 6 * v + 6];
            let r = rodrigues([pose[0], pose[1], pose[2]]);
            let t = [pose[3], pose[4], pose[5]];
            for (q, seen) in o.iter().zip(p) {
                let e = project(&x[..9], &r, t, *q);
                out.push(e[0] - seen[0]);
                out.push(e[1] - seen[1]);
            }
        }
        out
    };
    let x = crate::geometry::levenberg_marquardt(x0.clone(), residuals, 200).unwrap_or(x0);
    let r = residuals(&x);
    let points: usize = object.iter().map(Vec::len).sum();
    let rms = (r.iter().map(|v| v * v).sum::<f64>() / points as f64).sqrt();
    if !rms.is_finite() {
        return Err(Error::param("views", "the calibration diverged"));
    }
    let mut at = 0;
    let view_errors = object
        .iter()
        .map(|o| {
            let n = o.len();
            let s: f64 = r[at..at + 2 * n].iter().map(|v| v * v).sum();
            at += 2 * n;
            (s / n as f64).sqrt()
        })
        .collect();
    let mut camera = Camera::new(x[0], x[1], x[2], x[3]);
    camera.dist = Distortion {
        k1: x[4],
        k2: x[5],
        p1: x[6],
        p2: x[7],
        k3: x[8],
    };
    let views = object.len();
    Ok(Calibration {
        rms,
        camera,
        rvecs: (0..views)
            .map(|v| [x[9 + 6 * v], x[10 + 6 * v], x[11 + 6 * v]])
            .collect(),
        tvecs: (0..views)
            .map(|v| [x[12 + 6 * v], x[13 + 6 * v], x[14 + 6 * v]])
            .collect(),
        view_errors,
    })
}

/// What [`stereo_calibrate`] returns, as `cv2.stereoCalibrate`'s `(rms, .., R, T, E, F)`.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoCalibration {
    /// The RMS reprojection error over both cameras' points, in pixels.
    pub rms: f64,
    /// The rotation from the left camera's frame to the right's (X_right = R X_left + T).
    pub r: [[f64; 3]; 3],
    /// The translation, in the board's units.
    pub t: [f64; 3],
    /// The essential matrix `[T]x R`.
    pub e: [[f64; 3]; 3],
    /// The fundamental matrix `K2^-T E K1^-1` (pixels of the right image against the left's).
    pub f: [[f64; 3]; 3],
}

/// A planar target's pose in one view seen by a calibrated camera (`cv2.solvePnP` for z = 0
/// targets): from the homography of the undistorted points, refined by Levenberg-Marquardt on
/// the reprojection error. Returns the Rodrigues vector and the translation.
pub fn planar_pose(
    object: &[[f64; 3]],
    points: &[[f64; 2]],
    camera: &Camera,
) -> Result<([f64; 3], [f64; 3])> {
    if object.len() != points.len() || object.len() < 4 {
        return Err(Error::param(
            "points",
            format!(
                "a pose needs 4 or more points on both sides, got {} and {}",
                object.len(),
                points.len()
            ),
        ));
    }
    let plane: Vec<[f64; 2]> = object.iter().map(|q| [q[0], q[1]]).collect();
    let ideal: Vec<[f64; 2]> = points.iter().map(|p| camera.undistort_point(*p)).collect();
    let hm = find_homography(&plane, &ideal)?;
    let k = camera.k;
    let (r, t) = initial_pose(&hm, k[0][0], k[1][1], k[0][2], k[1][2]);
    let d = camera.dist;
    let intr = [
        k[0][0], k[1][1], k[0][2], k[1][2], d.k1, d.k2, d.p1, d.p2, d.k3,
    ];
    let x0: Vec<f64> = r.iter().chain(&t).copied().collect();
    let residuals = |x: &[f64]| -> Vec<f64> {
        let rot = rodrigues([x[0], x[1], x[2]]);
        let mut out = Vec::with_capacity(2 * object.len());
        for (q, p) in object.iter().zip(points) {
            let e = project(&intr, &rot, [x[3], x[4], x[5]], *q);
            out.push(e[0] - p[0]);
            out.push(e[1] - p[1]);
        }
        out
    };
    let x = crate::geometry::levenberg_marquardt(x0.clone(), residuals, 100).unwrap_or(x0);
    Ok(([x[0], x[1], x[2]], [x[3], x[4], x[5]]))
}

/// `cv2.stereoCalibrate(objectPoints, imagePoints1, imagePoints2, K1, D1, K2, D2, size,
/// flags=CALIB_FIX_INTRINSIC)`: the pose of the right camera relative to the left, from
/// views of a planar target seen by both, each camera's intrinsics and lens kept fixed. Each
/// view's pose in each camera ([`planar_pose`]) gives a relative pose; their median (OpenCV's
/// start) and every view's left pose are then refined together by Levenberg-Marquardt on
/// both images' reprojection errors.
pub fn stereo_calibrate(
    object: &[Vec<[f64; 3]>],
    left_points: &[Vec<[f64; 2]>],
    right_points: &[Vec<[f64; 2]>],
    left_camera: &Camera,
    right_camera: &Camera,
) -> Result<StereoCalibration> {
    let views = object.len();
    if left_points.len() != views || right_points.len() != views {
        return Err(Error::param(
            "views",
            format!(
                "{views} views of object points, {} left and {} right",
                left_points.len(),
                right_points.len()
            ),
        ));
    }
    if views < 1 {
        return Err(Error::param("views", "stereo calibration needs a view"));
    }
    for v in 0..views {
        if left_points[v].len() != object[v].len() || right_points[v].len() != object[v].len() {
            return Err(Error::param(
                "views",
                format!(
                    "view {v}: the two images must see the target's {} points",
                    object[v].len()
                ),
            ));
        }
    }
    let intrinsics = |c: &Camera| {
        let (k, d) = (c.k, c.dist);
        [
            k[0][0], k[1][1], k[0][2], k[1][2], d.k1, d.k2, d.p1, d.p2, d.k3,
        ]
    };
    let (kl, kr) = (intrinsics(left_camera), intrinsics(right_camera));
    // Each view's relative pose, and their median.
    let mut rel_r: Vec<[f64; 3]> = Vec::new();
    let mut rel_t: Vec<[f64; 3]> = Vec::new();
    let mut left_poses = Vec::with_capacity(views);
    for v in 0..views {
        let (lr, lt) = planar_pose(&object[v], &left_points[v], left_camera)?;
        let (rr, rt) = planar_pose(&object[v], &right_points[v], right_camera)?;
        left_poses.push((lr, lt));
        let rl = crate::geometry::mat3_of(&rodrigues(lr));
        let rr = crate::geometry::mat3_of(&rodrigues(rr));
        let r = rr * rl.transpose();
        let t = DVec3::from(rt) - r * DVec3::from(lt);
        rel_r.push(rodrigues_vector(&rows_of(&r)));
        rel_t.push(t.into());
    }
    let median = |vals: &[[f64; 3]]| -> [f64; 3] {
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let mut c: Vec<f64> = vals.iter().map(|v| v[i]).collect();
            c.sort_by(f64::total_cmp);
            *o = c[c.len() / 2];
        }
        out
    };
    let mut x0: Vec<f64> = median(&rel_r).to_vec();
    x0.extend_from_slice(&median(&rel_t));
    for (r, t) in &left_poses {
        x0.extend_from_slice(r);
        x0.extend_from_slice(t);
    }
    let residuals = |x: &[f64]| -> Vec<f64> {
        let rel = crate::geometry::mat3_of(&rodrigues([x[0], x[1], x[2]]));
        let rel_t = DVec3::new(x[3], x[4], x[5]);
        let mut out = Vec::new();
        for v in 0..views {
            let pose = &x[6 + 6 * v..12 + 6 * v];
            let rl = rodrigues([pose[0], pose[1], pose[2]]);
            let tl = [pose[3], pose[4], pose[5]];
            let rr = rel * crate::geometry::mat3_of(&rl);
            let tr = rel * DVec3::from(tl) + rel_t;
            let rr = rows_of(&rr);
            for (k, q) in object[v].iter().enumerate() {
                let a = project(&kl, &rl, tl, *q);
                out.push(a[0] - left_points[v][k][0]);
                out.push(a[1] - left_points[v][k][1]);
                let b = project(&kr, &rr, tr.into(), *q);
                out.push(b[0] - right_points[v][k][0]);
                out.push(b[1] - right_points[v][k][1]);
            }
        }
        out
    };
    let x = crate::geometry::levenberg_marquardt(x0.clone(), residuals, 200).unwrap_or(x0);
    let res = residuals(&x);
    let points: usize = object.iter().map(Vec::len).sum();
    let rms = (res.iter().map(|v| v * v).sum::<f64>() / (2 * points) as f64).sqrt();
    if !rms.is_finite() {
        return Err(Error::param("views", "the stereo calibration diverged"));
    }
    let r = rodrigues([x[0], x[1], x[2]]);
    let t = [x[3], x[4], x[5]];
    let tx = DMat3::from_cols(
        DVec3::new(0.0, t[2], -t[1]),
        DVec3::new(-t[2], 0.0, t[0]),
        DVec3::new(t[1], -t[0], 0.0),
    );
    let e = tx * crate::geometry::mat3_of(&r);
    let k1 = crate::geometry::mat3_of(&left_camera.k);
    let k2 = crate::geometry::mat3_of(&right_camera.k);
    let f = k2.inverse().transpose() * e * k1.inverse();
    let f = if f.z_axis.z.abs() > 0.0 {
        f * (1.0 / f.z_axis.z)
    } else {
        f
    };
    Ok(StereoCalibration {
        rms,
        r,
        t,
        e: rows_of(&e),
        f: rows_of(&f),
    })
}

/// The family's kernels, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(crate::kernels::Kernel, crate::kernels::Spec)> {
    vec![(
        crate::kernels::Kernel::CornerSubPix,
        crate::kernels::Spec::plain(),
    )]
}
