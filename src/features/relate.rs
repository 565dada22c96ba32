//! The homography between two views from their features, as the usual OpenCV recipe computes
//! it: SIFT keypoints and descriptors of both images, each of A's descriptors matched to its
//! two nearest in B (L2), Lowe's ratio test, then `findHomography(RANSAC)` on the surviving
//! pairs. Detection and matching run on the GPU; RANSAC solves and scores its hypotheses on
//! the GPU too ([`Gpu::find_homography_ransac`]).

use crate::error::{Error, Result};
use crate::geometry::Ransac;
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::matching::descriptors::Norm;

use super::{KeyPoint, Sift, SiftFeatures};

/// Parameters of [`Gpu::relate_views`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relate {
    /// The detector's parameters (both images).
    pub sift: Sift,
    /// Lowe's ratio: a match is kept when its distance is below this times the second
    /// nearest's.
    pub ratio: f32,
    /// RANSAC's settings; `threshold` is the reprojection error in B's pixels.
    pub ransac: Ransac,
    /// Fewer inliers than this and the views are taken as unrelated.
    pub min_inliers: usize,
}

impl Default for Relate {
    fn default() -> Self {
        Relate {
            sift: Sift::default(),
            ratio: 0.75,
            ransac: Ransac::default(),
            min_inliers: 10,
        }
    }
}

/// What [`Gpu::relate_views`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Relation {
    /// H (row-major, H[2][2] = 1) mapping A's pixels onto B's: `b ~ H a`.
    pub h: [[f64; 3]; 3],
    /// Matches that passed the ratio test, as (A's keypoint, B's keypoint) indices.
    pub matches: Vec<(usize, usize)>,
    /// Which of `matches` are RANSAC's inliers.
    pub inliers: Vec<bool>,
    /// Both views' keypoints.
    pub keypoints: (Vec<KeyPoint>, Vec<KeyPoint>),
}

impl Relation {
    /// Number of inliers.
    pub fn inlier_count(&self) -> usize {
        self.inliers.iter().filter(|&&i| i).count()
    }
}

impl Gpu {
    /// The homography mapping `a` onto `b` from SIFT matches (see the module's doc). Views
    /// that share too few features give a typed error saying which stage came short.
    pub fn relate_views(
        &self,
        a: &GpuImage<Gray>,
        b: &GpuImage<Gray>,
        params: &Relate,
    ) -> Result<Relation> {
        if !(params.ratio > 0.0 && params.ratio <= 1.0) {
            return Err(Error::param(
                "ratio",
                format!("Lowe's ratio must be in (0, 1], got {}", params.ratio),
            ));
        }
        let fa = self.sift(a, &params.sift)?;
        let fb = self.sift(b, &params.sift)?;
        self.relate_features(&fa, &fb, params)
    }

    /// [`Gpu::relate_views`] from features already detected (`params.sift` unused): what
    /// stitching runs for each pair of its views.
    pub fn relate_features(
        &self,
        fa: &SiftFeatures,
        fb: &SiftFeatures,
        params: &Relate,
    ) -> Result<Relation> {
        if !(params.ratio > 0.0 && params.ratio <= 1.0) {
            return Err(Error::param(
                "ratio",
                format!("Lowe's ratio must be in (0, 1], got {}", params.ratio),
            ));
        }
        for (f, name) in [(fa, "the first image"), (fb, "the second image")] {
            if f.keypoints.len() < 4 {
                return Err(Error::param(
                    "images",
                    format!(
                        "{name} has {} SIFT keypoints; relating two views needs at least 4 in each",
                        f.keypoints.len()
                    ),
                ));
            }
        }
        let matches = ratio_matches(self, fa, fb, params.ratio)?;
        let needed = params.min_inliers.max(4);
        if matches.len() < needed {
            return Err(Error::param(
                "images",
                format!(
                    "the views share {} distinctive matches (ratio test {}); at least {needed} \
                     are needed, so they do not seem to overlap",
                    matches.len(),
                    params.ratio
                ),
            ));
        }
        let pt = |k: &KeyPoint| [f64::from(k.x), f64::from(k.y)];
        let src: Vec<[f64; 2]> = matches.iter().map(|&(i, _)| pt(&fa.keypoints[i])).collect();
        let dst: Vec<[f64; 2]> = matches.iter().map(|&(_, j)| pt(&fb.keypoints[j])).collect();
        let (h, inliers) = self.find_homography_ransac(&src, &dst, &params.ransac)?;
        let relation = Relation {
            h,
            matches,
            inliers,
            keypoints: (fa.keypoints.clone(), fb.keypoints.clone()),
        };
        if relation.inlier_count() < needed {
            return Err(Error::param(
                "images",
                format!(
                    "the best homography explains {} of {} matches; at least {needed} are \
                     needed, so the views do not seem to overlap",
                    relation.inlier_count(),
                    relation.matches.len()
                ),
            ));
        }
        Ok(relation)
    }
}

/// A's matches in B that pass Lowe's ratio test (2 nearest under L2 on the GPU).
fn ratio_matches(
    gpu: &Gpu,
    a: &SiftFeatures,
    b: &SiftFeatures,
    ratio: f32,
) -> Result<Vec<(usize, usize)>> {
    let (qa, tb) = (a.upload(gpu)?, b.upload(gpu)?);
    let knn = gpu.knn_match(&qa, &tb, 2, Norm::L2, None)?;
    Ok(knn
        .iter()
        .filter_map(|m| match m.as_slice() {
            [best, second] if best.distance < ratio * second.distance => {
                Some((best.query as usize, best.train as usize))
            }
            _ => None,
        })
        .collect())
}
