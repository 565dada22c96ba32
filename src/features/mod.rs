//! Features to track: the Shi-Tomasi (minimum eigenvalue) and Harris corner responses, as
//! `cv2.cornerMinEigenVal` / `cv2.cornerHarris` on float images, and
//! [`Gpu::good_features_to_track`] with `cv2.goodFeaturesToTrack`'s semantics (quality level
//! relative to the strongest response, 3x3 non-maximum suppression, minimum distance, the N
//! best). Responses, the maximum and the candidate list are computed on the GPU; sorting the
//! candidates and the greedy minimum-distance pass run on the host, as in OpenCV.

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::{OpTiming, Recorder};

mod orb;
mod relate;
mod sift;
pub use orb::{Orb, OrbFeatures, ORB_BYTES};
pub use relate::{Detector, EpipolarRelation, Relate, Relation, ViewFeatures};
pub use sift::{Sift, SiftFeatures, MAX_LAYERS, SIFT_DIMS};

/// A scale-space keypoint, as `cv2.KeyPoint`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyPoint {
    /// Column, input pixels (pixel centres at integers, as OpenCV).
    pub x: f32,
    /// Row, input pixels.
    pub y: f32,
    /// Diameter of the meaningful neighbourhood, input pixels.
    pub size: f32,
    /// Orientation in degrees, [0, 360), as OpenCV's: from the x axis towards the y axis
    /// (clockwise on screen, where y points down), as `cv2.drawKeypoints` draws it.
    pub angle: f32,
    /// Strength (SIFT: the absolute interpolated DoG contrast).
    pub response: f32,
    /// OpenCV's packed octave: the octave in the low byte (-1 for the doubled image), the
    /// layer in the next, the sub-layer offset in the third.
    pub octave: i32,
}

/// The corner measure of [`Recorder::corner_response`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Response {
    /// Shi and Tomasi: the structure tensor's smaller eigenvalue.
    MinEigen,
    /// Harris and Stephens: `det - k trace^2`.
    Harris {
        /// OpenCV's `k` (0.04 is usual).
        k: f32,
    },
}

/// Parameters of [`Gpu::good_features_to_track`], as `cv2.goodFeaturesToTrack`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoodFeatures {
    /// At most this many corners (0: no limit).
    pub max_corners: usize,
    /// Corners weaker than `quality_level` times the strongest are dropped.
    pub quality_level: f32,
    /// Smallest Euclidean distance between two corners, pixels.
    pub min_distance: f32,
    /// Side of the window the structure tensor is summed over (odd, 3 to 7).
    pub block_size: u32,
    /// The response: Shi-Tomasi (OpenCV's default) or Harris.
    pub response: Response,
}

impl Default for GoodFeatures {
    fn default() -> Self {
        GoodFeatures {
            max_corners: 1000,
            quality_level: 0.01,
            min_distance: 10.0,
            block_size: 3,
            response: Response::MinEigen,
        }
    }
}

/// A corner: position and response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Column.
    pub x: f32,
    /// Row.
    pub y: f32,
    /// The corner response there.
    pub response: f32,
}

impl Recorder<'_> {
    /// The corner response of every pixel: `cv2.cornerMinEigenVal(img, block, 3)` or
    /// `cv2.cornerHarris(img, block, 3, k)` on a float image (Sobel 3x3 scaled by
    /// `1 / (4 block)`, reflect-101 borders); `block` odd, 3 to 7.
    pub fn corner_response(
        &mut self,
        img: &GpuImage<Gray>,
        block: u32,
        response: Response,
    ) -> Result<GpuImage<Gray>> {
        Ok(self.corner_response_max(img, block, response)?.0)
    }

    /// The response and a one-element image holding the order key of its maximum.
    fn corner_response_max(
        &mut self,
        img: &GpuImage<Gray>,
        block: u32,
        response: Response,
    ) -> Result<(GpuImage<Gray>, GpuImage<Gray>)> {
        if !(3..=7).contains(&block) || block.is_multiple_of(2) {
            return Err(Error::param(
                "block size",
                format!("the corner window must be odd, 3 to 7 pixels, got {block}"),
            ));
        }
        let (w, h) = (img.width(), img.height());
        if w < 2 || h < 2 {
            return Err(Error::param(
                "image",
                format!("corners need an image of at least 2x2 pixels, got {w}x{h}"),
            ));
        }
        let limit = self.gpu.binding_limit();
        if img.byte_len() > limit {
            return Err(Error::TooLarge {
                width: w,
                height: h,
                bytes: img.byte_len(),
                limit_name: "max_storage_buffer_binding_size",
                limit,
            });
        }
        self.input(img, "corner_response")?;
        let dst = self.output::<Gray>(w, h)?;
        // Key 0 is below every response's key.
        let max_key = self.output::<Gray>(1, 1)?;
        self.encoder().clear_buffer(max_key.buffer(), 0, None);
        let (mode, k) = match response {
            Response::MinEigen => (0u32, 0.0f32),
            Response::Harris { k } => (1, k),
        };
        let scale = 1.0 / (4.0 * block as f32);
        let params: [u32; 8] = [w, h, block / 2, mode, k.to_bits(), scale.to_bits(), 0, 0];
        let pipe = self.gpu.pipeline(Kernel::CornerResponse, &Spec::plain())?;
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind = self.bind_group(
            &pipe,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                dst.binding(),
                max_key.binding(),
            ],
        );
        self.run(
            "corner_response",
            &[(pipe, bind, [w.div_ceil(16), h.div_ceil(16), 1])],
        );
        Ok((dst, max_key))
    }
}

impl Gpu {
    /// `cv2.goodFeaturesToTrack(img, max_corners, quality_level, min_distance,
    /// blockSize=block_size, useHarrisDetector=...)`: the strongest corners, best first, each
    /// at least `min_distance` from every stronger one. Records, submits and reads back.
    pub fn good_features_to_track(
        &self,
        img: &GpuImage<Gray>,
        params: &GoodFeatures,
    ) -> Result<Vec<Corner>> {
        self.good_features_timed(img, params, &mut Vec::new())
    }

    /// As [`Gpu::good_features_to_track`], adding the GPU time of its operations to `timings`.
    pub(crate) fn good_features_timed(
        &self,
        img: &GpuImage<Gray>,
        params: &GoodFeatures,
        timings: &mut Vec<OpTiming>,
    ) -> Result<Vec<Corner>> {
        if !(params.quality_level > 0.0 && params.quality_level < 1.0) {
            return Err(Error::param(
                "quality level",
                format!(
                    "the quality level must be in (0, 1), got {}",
                    params.quality_level
                ),
            ));
        }
        if !(params.min_distance >= 0.0 && params.min_distance.is_finite()) {
            return Err(Error::param(
                "minimum distance",
                format!("must be >= 0 pixels, got {}", params.min_distance),
            ));
        }
        let (w, h) = (img.width(), img.height());
        // Local maxima are at most one in four pixels unless responses tie; the counter says
        // when the list overflowed, and then it runs again with room for all of them.
        let mut capacity = (w * h / 4).max(16);
        loop {
            let mut rec = self.recorder();
            let (resp, max_key) =
                rec.corner_response_max(img, params.block_size, params.response)?;
            let slots = 1 + 3 * capacity;
            // Only the counter needs a start value: the kernel writes the slots it counts.
            let list = rec.output::<Gray>(slots, 1)?;
            rec.encoder().clear_buffer(list.buffer(), 0, Some(16));
            let pipe = self.pipeline(Kernel::CornerCandidates, &Spec::plain())?;
            let uniform = rec.uniform(bytemuck::cast_slice(&[
                w,
                h,
                params.quality_level.to_bits(),
                capacity,
            ]));
            let bind = rec.bind_group(
                &pipe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    resp.binding(),
                    max_key.binding(),
                    list.binding(),
                ],
            );
            rec.run(
                "corner_candidates",
                &[(pipe, bind, [w.div_ceil(16), h.div_ceil(16), 1])],
            );
            timings.extend(rec.submit()?.ops);
            let words: Vec<u32> = list.download(self)?.into_iter().map(f32::to_bits).collect();
            let found = words[0];
            if found > capacity {
                capacity = found;
                continue;
            }
            let mut cand: Vec<Corner> = words[1..1 + 3 * found as usize]
                .chunks(3)
                .map(|c| Corner {
                    x: c[0] as f32,
                    y: c[1] as f32,
                    response: f32::from_bits(c[2]),
                })
                .collect();
            return Ok(select_corners(&mut cand, w, params));
        }
    }
}

/// OpenCV's selection: strongest first (ties: the later pixel in raster order first), then
/// greedily those at least `min_distance` from every corner already taken.
fn select_corners(cand: &mut [Corner], width: u32, params: &GoodFeatures) -> Vec<Corner> {
    let index = |c: &Corner| c.y as u64 * u64::from(width) + c.x as u64;
    cand.sort_by(|a, b| {
        b.response
            .total_cmp(&a.response)
            .then(index(b).cmp(&index(a)))
    });
    let d2 = params.min_distance * params.min_distance;
    let mut out: Vec<Corner> = Vec::new();
    for c in cand.iter() {
        if params.max_corners > 0 && out.len() == params.max_corners {
            break;
        }
        let far = out.iter().all(|o| {
            let (dx, dy) = (o.x - c.x, o.y - c.y);
            dx * dx + dy * dy >= d2
        });
        if far {
            out.push(*c);
        }
    }
    out
}

/// Every specialisation of the corner kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [Kernel::CornerResponse, Kernel::CornerCandidates]
        .into_iter()
        .map(|k| (k, Spec::plain()))
        .chain(sift::kernel_specs())
        .chain(orb::kernel_specs())
        .collect()
}

/// A detector's mask must hold one value per pixel of its image.
pub(crate) fn check_mask(
    mask: &[u8],
    img: &crate::image::GpuImage<crate::image::Gray>,
) -> crate::error::Result<()> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    if mask.len() == w * h {
        return Ok(());
    }
    Err(crate::error::Error::param(
        "mask",
        format!(
            "the mask has {} values, the {w}x{h} image {} pixels",
            mask.len(),
            w * h
        ),
    ))
}
