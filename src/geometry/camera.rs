//! The pinhole camera with Brown-Conrady lens distortion, as OpenCV's calib3d models it:
//! a world point P goes to the camera frame as R P + t, to normalised coordinates
//! (x, y) = (X / Z, Y / Z), through the lens (radial k1, k2, k3; tangential p1, p2) and to
//! pixels by K.

use glam::{DMat3, DVec3};

use super::{mat3, rows};

/// Lens distortion coefficients in OpenCV's order (k1, k2, p1, p2, k3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distortion {
    /// Radial, r^2 term.
    pub k1: f64,
    /// Radial, r^4 term.
    pub k2: f64,
    /// Tangential.
    pub p1: f64,
    /// Tangential.
    pub p2: f64,
    /// Radial, r^6 term.
    pub k3: f64,
}

impl Distortion {
    /// From OpenCV's coefficient vector: 4 or 5 values (k1, k2, p1, p2[, k3]); None for other
    /// lengths (the rational and thin-prism models are not supported).
    pub fn from_slice(d: &[f64]) -> Option<Distortion> {
        match d.len() {
            0 => Some(Distortion::default()),
            4 | 5 => Some(Distortion {
                k1: d[0],
                k2: d[1],
                p1: d[2],
                p2: d[3],
                k3: d.get(4).copied().unwrap_or(0.0),
            }),
            _ => None,
        }
    }

    /// Normalised coordinates through the lens.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xy = x * y;
        (
            x * radial + 2.0 * self.p1 * xy + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * xy,
        )
    }

    /// The inverse of [`Distortion::apply`] by fixed-point iteration (as cv2.undistortPoints,
    /// run to convergence: at most 100 steps, until a step is below 1e-14).
    pub fn remove(&self, xd: f64, yd: f64) -> (f64, f64) {
        self.remove_steps(xd, yd, 100)
    }

    /// [`Distortion::remove`] with at most `steps` iterations (OpenCV's C API default is 5).
    pub fn remove_steps(&self, xd: f64, yd: f64, steps: u32) -> (f64, f64) {
        let (mut x, mut y) = (xd, yd);
        for _ in 0..steps {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let dx = 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
            let dy = self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            let step = (nx - x).abs().max((ny - y).abs());
            x = nx;
            y = ny;
            if step.is_nan() || step <= 1e-14 {
                break;
            }
        }
        (x, y)
    }
}

/// A calibrated camera: intrinsics K (row-major 3x3: fx, skew, cx / 0, fy, cy / 0, 0, 1), lens
/// distortion, and the pose taking world points into the camera frame, X_cam = R X + t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Intrinsic matrix, row-major.
    pub k: [[f64; 3]; 3],
    /// Lens distortion.
    pub dist: Distortion,
    /// World-to-camera rotation, row-major.
    pub r: [[f64; 3]; 3],
    /// World-to-camera translation.
    pub t: [f64; 3],
}

impl Camera {
    /// A camera at the world origin looking down +Z: K from focal lengths and principal point.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Camera {
        Camera {
            k: [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]],
            dist: Distortion::default(),
            r: rows(&DMat3::IDENTITY),
            t: [0.0; 3],
        }
    }

    /// The 3x4 projection matrix K [R | t] (without the lens), row-major.
    pub fn projection_matrix(&self) -> [[f64; 4]; 3] {
        let kr = mat3(&self.k) * mat3(&self.r);
        let kt = mat3(&self.k) * DVec3::from(self.t);
        let mut p = [[0.0; 4]; 3];
        for (i, row) in p.iter_mut().enumerate() {
            let r = kr.row(i);
            *row = [r.x, r.y, r.z, kt[i]];
        }
        p
    }

    /// The pixel of a world point (`cv2.projectPoints`), or None behind the camera (Z <= 0).
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        let c = mat3(&self.r) * DVec3::from(p) + DVec3::from(self.t);
        if c.z.is_nan() || c.z <= 0.0 {
            return None;
        }
        let (x, y) = self.dist.apply(c.x / c.z, c.y / c.z);
        Some(self.pixel_of(x, y))
    }

    /// The world point seen at `pixel` at camera-frame depth `depth` (its Z in the camera).
    pub fn back_project(&self, pixel: [f64; 2], depth: f64) -> [f64; 3] {
        let (x, y) = self.normalize(pixel);
        let c = DVec3::new(x * depth, y * depth, depth);
        (mat3(&self.r).transpose() * (c - DVec3::from(self.t))).to_array()
    }

    /// Normalised, distortion-free coordinates of a pixel (`cv2.undistortPoints(p, K, dist)`).
    pub fn normalize(&self, pixel: [f64; 2]) -> (f64, f64) {
        let k = &self.k;
        let yd = (pixel[1] - k[1][2]) / k[1][1];
        let xd = (pixel[0] - k[0][2] - k[0][1] * yd) / k[0][0];
        self.dist.remove(xd, yd)
    }

    /// The pixel where a distortion-free camera with the same K sees what this one sees at
    /// `pixel` (`cv2.undistortPoints(p, K, dist, P=K)`).
    pub fn undistort_point(&self, pixel: [f64; 2]) -> [f64; 2] {
        let (x, y) = self.normalize(pixel);
        self.pixel_of(x, y)
    }

    fn pixel_of(&self, x: f64, y: f64) -> [f64; 2] {
        let k = &self.k;
        [k[0][0] * x + k[0][1] * y + k[0][2], k[1][1] * y + k[1][2]]
    }
}
