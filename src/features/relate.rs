//! The homography between two views from their features, as the usual OpenCV recipe computes
//! it: SIFT (or ORB) keypoints and descriptors of both images, each of A's descriptors matched
//! to its two nearest in B (L2, or Hamming for ORB), Lowe's ratio test, then
//! `findHomography(RANSAC)` on the surviving pairs. Detection and matching run on the GPU;
//! RANSAC solves and scores its hypotheses on the GPU too ([`Gpu::find_homography_ransac`]).
//! [`Gpu::relate_views_epipolar`] ends in `findFundamentalMat(FM_RANSAC)` instead
//! ([`Gpu::find_fundamental_ransac`]), for views of a scene with depth.

use crate::error::{Error, Result};
use crate::geometry::{Fundamental, Ransac};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::matching::descriptors::{Descriptors, Norm};

use super::{KeyPoint, Orb, Sift};

/// The features views are related by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Detector {
    /// SIFT, matched under L2.
    Sift(Sift),
    /// ORB, matched under Hamming distance.
    Orb(Orb),
}

/// A view's keypoints and their descriptors on the GPU, ready for matching.
pub struct ViewFeatures {
    /// The keypoints.
    pub keypoints: Vec<KeyPoint>,
    descriptors: Descriptors,
    norm: Norm,
}

/// Parameters of [`Gpu::relate_views`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relate {
    /// The detector and its parameters (both images).
    pub detector: Detector,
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
            detector: Detector::Sift(Sift::default()),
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

/// What [`Gpu::relate_views_epipolar`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct EpipolarRelation {
    /// F (row-major) with `b^T F a = 0` for A's point a and B's point b.
    pub f: Fundamental,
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
    /// The detector's keypoints and descriptors of one view, for [`Gpu::relate_features`].
    pub fn view_features(&self, img: &GpuImage<Gray>, detector: &Detector) -> Result<ViewFeatures> {
        self.view_features_timed(img, detector, &mut Vec::new())
    }

    pub(crate) fn view_features_timed(
        &self,
        img: &GpuImage<Gray>,
        detector: &Detector,
        timings: &mut Vec<crate::recording::OpTiming>,
    ) -> Result<ViewFeatures> {
        Ok(match detector {
            Detector::Sift(p) => {
                let f = self.sift_timed(img, p, timings)?;
                ViewFeatures {
                    descriptors: f.upload(self)?,
                    keypoints: f.keypoints,
                    norm: Norm::L2,
                }
            }
            Detector::Orb(p) => {
                let f = self.orb_timed(img, p, None, timings)?;
                ViewFeatures {
                    descriptors: f.upload(self)?,
                    keypoints: f.keypoints,
                    norm: Norm::Hamming,
                }
            }
        })
    }

    /// The homography mapping `a` onto `b` from feature matches (see the module's doc).
    /// Views that share too few features give a typed error saying which stage came short.
    pub fn relate_views(
        &self,
        a: &GpuImage<Gray>,
        b: &GpuImage<Gray>,
        params: &Relate,
    ) -> Result<Relation> {
        check_ratio(params.ratio)?;
        let fa = self.view_features(a, &params.detector)?;
        let fb = self.view_features(b, &params.detector)?;
        self.relate_features(&fa, &fb, params)
    }

    /// [`Gpu::relate_views`] from features already detected (`params.detector` unused): what
    /// stitching runs for each pair of its views. Both views' features must come from one
    /// detector.
    pub fn relate_features(
        &self,
        fa: &ViewFeatures,
        fb: &ViewFeatures,
        params: &Relate,
    ) -> Result<Relation> {
        let needed = params.min_inliers.max(4);
        let (matches, src, dst) = self.matched_points(fa, fb, params, needed)?;
        let (h, inliers) = self.find_homography_ransac(&src, &dst, &params.ransac)?;
        let relation = Relation {
            h,
            matches,
            inliers,
            keypoints: (fa.keypoints.clone(), fb.keypoints.clone()),
        };
        check_explained(
            relation.inlier_count(),
            relation.matches.len(),
            needed,
            "homography",
        )?;
        Ok(relation)
    }

    /// The fundamental matrix of two views from feature matches, as
    /// [`Gpu::relate_views`] relates them by a homography: detection, 2-NN matching and the
    /// ratio test on the GPU, then [`Gpu::find_fundamental_ransac`] with `params.ransac`
    /// ([`Ransac::fundamental`] has cv2.findFundamentalMat's defaults). For views of a scene
    /// with depth, seen from two places; `p2^T F p1 = 0` for A's point p1 and B's p2.
    pub fn relate_views_epipolar(
        &self,
        a: &GpuImage<Gray>,
        b: &GpuImage<Gray>,
        params: &Relate,
    ) -> Result<EpipolarRelation> {
        check_ratio(params.ratio)?;
        let fa = self.view_features(a, &params.detector)?;
        let fb = self.view_features(b, &params.detector)?;
        let needed = params.min_inliers.max(8);
        let (matches, src, dst) = self.matched_points(&fa, &fb, params, needed)?;
        let (f, inliers) = self.find_fundamental_ransac(&src, &dst, &params.ransac)?;
        let relation = EpipolarRelation {
            f,
            matches,
            inliers,
            keypoints: (fa.keypoints, fb.keypoints),
        };
        let n = relation.inliers.iter().filter(|&&i| i).count();
        check_explained(n, relation.matches.len(), needed, "fundamental matrix")?;
        Ok(relation)
    }

    /// The ratio-test matches of two views and their points (A's, B's), or the error that
    /// says which stage came short of `needed`.
    fn matched_points(
        &self,
        fa: &ViewFeatures,
        fb: &ViewFeatures,
        params: &Relate,
        needed: usize,
    ) -> Result<MatchedPoints> {
        check_ratio(params.ratio)?;
        for (f, name) in [(fa, "the first image"), (fb, "the second image")] {
            if f.keypoints.len() < 4 {
                return Err(Error::param(
                    "images",
                    format!(
                        "{name} has {} keypoints; relating two views needs at least 4 in each",
                        f.keypoints.len()
                    ),
                ));
            }
        }
        let matches = ratio_matches(self, fa, fb, params.ratio)?;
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
        Ok((matches, src, dst))
    }
}

/// Matches with A's and B's points.
type MatchedPoints = (Vec<(usize, usize)>, Vec<[f64; 2]>, Vec<[f64; 2]>);

fn check_ratio(ratio: f32) -> Result<()> {
    if ratio > 0.0 && ratio <= 1.0 {
        Ok(())
    } else {
        Err(Error::param(
            "ratio",
            format!("Lowe's ratio must be in (0, 1], got {ratio}"),
        ))
    }
}

/// The error when the best model explains too few matches.
fn check_explained(inliers: usize, matches: usize, needed: usize, model: &str) -> Result<()> {
    if inliers >= needed {
        return Ok(());
    }
    Err(Error::param(
        "images",
        format!(
            "the best {model} explains {inliers} of {matches} matches; at least {needed} are \
             needed, so the views do not seem to overlap"
        ),
    ))
}

/// A's matches in B that pass Lowe's ratio test (2 nearest on the GPU).
fn ratio_matches(
    gpu: &Gpu,
    a: &ViewFeatures,
    b: &ViewFeatures,
    ratio: f32,
) -> Result<Vec<(usize, usize)>> {
    if a.norm != b.norm {
        return Err(Error::param(
            "descriptors",
            "the two views' features come from different detectors",
        ));
    }
    let knn = gpu.knn_match(&a.descriptors, &b.descriptors, 2, a.norm, None)?;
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
