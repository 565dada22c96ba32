//! Calibrated stereo rectification with `cv2.stereoRectify`'s semantics (its default
//! `CALIB_ZERO_DISPARITY`, alpha -1, the same output size): both cameras are turned half of
//! the relative rotation each, then together so that the baseline lies along x (or y for a
//! vertical rig); both get one focal length (the mean of the two fy, fx for vertical rigs) and
//! principal points that keep the image corners centred, shared so that points at infinity
//! have zero disparity.

use glam::{DMat3, DQuat, DVec3};

use super::{mat3, rows, Camera, View};
use crate::error::{Error, Result};

/// Two calibrated cameras: intrinsics and distortion of each, and the pose of the right one
/// relative to the left (X_right = R X_left + T, OpenCV's `stereoCalibrate` R and T).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoRig {
    /// Left camera (its `r` and `t` are ignored).
    pub left: Camera,
    /// Right camera (its `r` and `t` are ignored).
    pub right: Camera,
    /// Rotation from the left camera's frame to the right's, row-major.
    pub r: [[f64; 3]; 3],
    /// Translation from the left camera's frame to the right's.
    pub t: [f64; 3],
    /// Image size (both cameras).
    pub size: (u32, u32),
}

/// `cv2.stereoRectify`'s outputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectification {
    /// Rectifying rotation of the left camera (row-major).
    pub r1: [[f64; 3]; 3],
    /// Rectifying rotation of the right camera.
    pub r2: [[f64; 3]; 3],
    /// Left projection matrix in the rectified frame (3x4).
    pub p1: [[f64; 4]; 3],
    /// Right projection matrix; `p2[0][3]` (or `[1][3]` for vertical rigs) is f times the
    /// baseline.
    pub p2: [[f64; 4]; 3],
    /// Disparity-to-depth matrix (4x4), as `cv2.reprojectImageTo3D` takes it.
    pub q: [[f64; 4]; 4],
    /// Whether the rig is vertical (the baseline along y).
    pub vertical: bool,
}

impl Rectification {
    /// The rectified view of the left (0) or right (1) camera, for
    /// [`Recorder::undistort_rectify`](crate::Recorder::undistort_rectify).
    pub fn view(&self, camera: usize, size: (u32, u32)) -> View {
        let (r, p) = if camera == 0 {
            (self.r1, self.p1)
        } else {
            (self.r2, self.p2)
        };
        View {
            r,
            k: [
                [p[0][0], p[0][1], p[0][2]],
                [p[1][0], p[1][1], p[1][2]],
                [p[2][0], p[2][1], p[2][2]],
            ],
            size,
        }
    }

    /// Where a pixel of the left (0) or right (1) camera lands in its rectified image.
    pub fn rectify_point(&self, camera: &Camera, which: usize, pixel: [f64; 2]) -> [f64; 2] {
        let (x, y) = camera.normalize(pixel);
        let v = self.view(which, (0, 0));
        let ray = mat3(&v.k) * mat3(&v.r) * DVec3::new(x, y, 1.0);
        [ray.x / ray.z, ray.y / ray.z]
    }
}

fn rotation_vector(m: &DMat3) -> DVec3 {
    let (axis, angle) = DQuat::from_mat3(m).normalize().to_axis_angle();
    axis * angle
}

fn rotation(v: DVec3) -> DMat3 {
    DMat3::from_quat(DQuat::from_scaled_axis(v))
}

/// `cv2.stereoRectify(K1, D1, K2, D2, size, R, T)` with its defaults.
pub fn stereo_rectify(rig: &StereoRig) -> Result<Rectification> {
    let r = mat3(&rig.r);
    let t0 = DVec3::from(rig.t);
    let ortho = (r * r.transpose() - DMat3::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    // Hand-written files round R: within 1e-3 of orthonormal is taken (as its rotation vector).
    let rotation_ok = ortho < 1e-3 && r.determinant() > 0.0;
    if !rotation_ok {
        return Err(Error::param(
            "calibration",
            "R is not a rotation matrix (orthonormal, determinant 1)",
        ));
    }
    if !t0.is_finite() || t0.length() <= 0.0 {
        return Err(Error::param(
            "calibration",
            "the baseline T must be a non-zero vector",
        ));
    }
    let (nx, ny) = (f64::from(rig.size.0), f64::from(rig.size.1));
    if rig.size.0 == 0 || rig.size.1 == 0 {
        return Err(Error::param(
            "calibration",
            "the image size must be positive",
        ));
    }
    // Half the relative rotation for each camera.
    let r_r = rotation(rotation_vector(&r) * -0.5);
    let t = r_r * t0;
    let idx = if t.x.abs() > t.y.abs() { 0 } else { 1 };
    let c = t[idx];
    let nt = t.length();
    let mut uu = DVec3::ZERO;
    uu[idx] = if c > 0.0 { 1.0 } else { -1.0 };
    // The global rotation taking the baseline onto that axis.
    let mut ww = t.cross(uu);
    let nw = ww.length();
    if nw > 0.0 {
        ww *= (c.abs() / nt).acos() / nw;
    }
    let wr = rotation(ww);
    let r1 = wr * r_r.transpose();
    let r2 = wr * r_r;
    let t_new = r2 * t0;
    let ratio = 0.5;
    let f = |k: &[[f64; 3]; 3]| k[idx ^ 1][idx ^ 1];
    let fc = (f(&rig.left.k) + f(&rig.right.k)) * ratio;
    let mut cc = [[0.0f64; 2]; 2];
    for (k, (cam, rk)) in [(&rig.left, r1), (&rig.right, r2)].into_iter().enumerate() {
        let mut avg = [0.0; 2];
        for i in 0..4 {
            let j = if i < 2 { 0.0 } else { 1.0 };
            let px = [f64::from((i % 2) as u8) * (nx - 1.0), j * (ny - 1.0)];
            // As OpenCV: five undistortion steps, skew ignored, float32 storage.
            let kk = &cam.k;
            let (xd, yd) = ((px[0] - kk[0][2]) / kk[0][0], (px[1] - kk[1][2]) / kk[1][1]);
            let (x, y) = cam.dist.remove_steps(xd, yd, 5);
            let p = rk * DVec3::new(f64::from(x as f32), f64::from(y as f32), 1.0);
            avg[0] += fc * p.x / p.z / 4.0;
            avg[1] += fc * p.y / p.z / 4.0;
        }
        cc[k] = [(nx - 1.0) / 2.0 - avg[0], (ny - 1.0) / 2.0 - avg[1]];
    }
    // CALIB_ZERO_DISPARITY: one principal point for both.
    let shared = [(cc[0][0] + cc[1][0]) * 0.5, (cc[0][1] + cc[1][1]) * 0.5];
    let p1 = [
        [fc, 0.0, shared[0], 0.0],
        [0.0, fc, shared[1], 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ];
    let mut p2 = p1;
    p2[idx][3] = t_new[idx] * fc;
    let q = [
        [1.0, 0.0, 0.0, -shared[0]],
        [0.0, 1.0, 0.0, -shared[1]],
        [0.0, 0.0, 0.0, fc],
        [0.0, 0.0, -1.0 / t_new[idx], 0.0],
    ];
    Ok(Rectification {
        r1: rows(&r1),
        r2: rows(&r2),
        p1,
        p2,
        q,
        vertical: idx == 1,
    })
}
