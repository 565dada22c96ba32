//! SIFT keypoints and descriptors with `cv2.SIFT_create`'s semantics and defaults (Lowe 2004 as
//! OpenCV implements it in `sift.dispatch.cpp` / `sift.simd.hpp`):
//!
//! 1. The grey image (0..255) is doubled by bilinear resizing and blurred to sigma 1.6 from an
//!    assumed camera blur of 0.5 (`sqrt(1.6^2 - 4 * 0.5^2)` on the doubled image).
//! 2. `round(log2(min side of the doubled image) - 2) + 1` octaves of `layers + 3` Gaussian
//!    images, each blurred from the one before to `sigma 2^(i / layers)`; an octave starts
//!    from every second pixel of the previous octave's image `layers`. Kernels are OpenCV's
//!    float Gaussians (`round(8 sigma + 1) | 1` taps, reflect-101 borders).
//! 3. Differences of successive Gaussians; extrema over 26 neighbours in DoG layers
//!    `1..=layers`, refined by up to 5 Newton steps, filtered by contrast and by the ratio of
//!    principal curvatures (`shaders/features/sift_extrema.wgsl`).
//! 4. For each survivor a 36-bin orientation histogram, a keypoint per peak within 80% of the
//!    highest, and its 128-value descriptor (`shaders/shared/sift_samples.wgsl`), in one of
//!    two shapes chosen by adapter: on GPUs a workgroup a candidate, its invocations adding
//!    into workgroup memory (`features/sift_describe`); on CPU adapters (lavapipe) an
//!    invocation a candidate, then an invocation a keypoint (`features/sift_orient_lane`,
//!    `features/sift_descriptor_lane`, after `features/sift_layer_index` lists the candidates
//!    of each layer apart), each histogram in the invocation's own memory, which lavapipe
//!    runs without barriers or atomics.
//!
//! Everything runs in one submission; each octave's points are appended to lists on the GPU
//! through atomic counters. The host then only reads the lists back, converts them to
//! `cv2.KeyPoint` fields (positions and sizes in input pixels, `octave` packed as OpenCV packs
//! it), drops exact duplicates as `KeyPointsFilter::removeDuplicatedSorted` does, and keeps
//! the `nfeatures` strongest when asked. Keypoints come sorted by x, then y, then decreasing
//! size, as OpenCV sorts them before `retainBest`.
//!
//! Descriptors are rounded to integers 0..255 exactly as OpenCV's (float) descriptors are.
//! The CPU shape sums each histogram in OpenCV's order; the GPU shape sums in fixed point
//! (WGSL has no float atomics) in any order, so that a value may differ from cv2's by one
//! where its unrounded value lies near a half.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::filter::{gaussian_ksize, MAX_KERNEL};
use crate::geometry::Interp;
use crate::gpu::{Gpu, KernelShape};
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::matching::descriptors::Descriptors;
use crate::recording::{OpTiming, Recorder};

use super::KeyPoint;

/// Floats per SIFT descriptor.
pub const SIFT_DIMS: usize = 128;
/// Most layers per octave: the extrema kernel binds the `layers + 2` DoG images separately.
pub const MAX_LAYERS: u32 = 5;
/// OpenCV's SIFT_IMG_BORDER: no extremum closer to an octave's edge.
const IMG_BORDER: u32 = 5;
/// Words per candidate of `features/sift_extrema`, per keypoint of `features/sift_describe`.
const CANDIDATE_WORDS: u32 = 8;
const KEYPOINT_WORDS: u32 = 8 + SIFT_DIMS as u32;
/// Most workgroups of `features/sift_describe` (a grid-stride loop covers the rest).
const DESCRIBE_GROUPS: u32 = 4096;
/// Most workgroups of the CPU shape's description kernels (grid-stride loops; on lavapipe
/// each workgroup launched costs time, and a few a core keep the cores busy).
const LANE_GROUPS: u32 = 64;
/// Layers `features/sift_layer_index` lists apart (every Gaussian image of an octave with
/// MAX_LAYERS layers), and the words before its segments.
const LAYER_SEGMENTS: u32 = MAX_LAYERS + 3;

/// Parameters of [`Gpu::sift`], as `cv2.SIFT_create`'s (same names, same defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sift {
    /// Keep the strongest this many keypoints (and those tied with the last); 0 keeps all.
    pub nfeatures: usize,
    /// Layers per octave in which extrema are sought (3 to 5 with sigma 1.6).
    pub n_octave_layers: u32,
    /// Extrema whose interpolated DoG contrast (0..1 scale) times the layers is below this
    /// are dropped.
    pub contrast_threshold: f32,
    /// Extrema whose principal-curvature ratio `tr^2 / det` reaches `(e + 1)^2 / e` are
    /// dropped as edges.
    pub edge_threshold: f32,
    /// The blur of each octave's first image.
    pub sigma: f32,
    /// RootSIFT (Arandjelovic and Zisserman 2012): each descriptor divided by its sum and
    /// square-rooted, so that L2 distances compare as the Hellinger kernel. Not in OpenCV.
    pub root_sift: bool,
}

impl Default for Sift {
    fn default() -> Self {
        Sift {
            nfeatures: 0,
            n_octave_layers: 3,
            contrast_threshold: 0.04,
            edge_threshold: 10.0,
            sigma: 1.6,
            root_sift: false,
        }
    }
}

/// Keypoints and their descriptors, one row of [`SIFT_DIMS`] floats per keypoint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SiftFeatures {
    /// The keypoints, as `cv2.KeyPoint`.
    pub keypoints: Vec<KeyPoint>,
    /// Row-major descriptors, `keypoints.len() x 128`.
    pub descriptors: Vec<f32>,
}

impl SiftFeatures {
    /// Descriptor `i`.
    pub fn descriptor(&self, i: usize) -> &[f32] {
        &self.descriptors[i * SIFT_DIMS..(i + 1) * SIFT_DIMS]
    }

    /// The descriptors uploaded for [`Gpu::knn_match`] / [`Gpu::match_descriptors`].
    pub fn upload(&self, gpu: &Gpu) -> Result<Descriptors> {
        Descriptors::from_f32(gpu, self.keypoints.len(), SIFT_DIMS, &self.descriptors)
    }
}

/// The lists one octave's kernels append to: the point list (shared/sift_points.wgsl:
/// extrema, then candidates) and the keypoints with their descriptors.
pub(crate) struct OctaveLists {
    octave: u32,
    points: GpuImage<Gray>,
    keypoints: GpuImage<Gray>,
    /// Room for extrema, candidates and keypoints.
    capacity: [u32; 3],
}

/// Where `features/sift_describe` reads an octave's candidates and appends its keypoints.
struct DescribeLists<'a> {
    candidates: wgpu::BufferBinding<'a>,
    cand_offset: u32,
    cand_capacity: u32,
    keypoints: &'a GpuImage<Gray>,
    kp_capacity: u32,
}

/// The 16 words of the description kernels' `Params` (shared/sift_samples.wgsl) for one
/// layer of an octave of `size`; `stride` the grid-stride step, `seg` the layer lists' room.
fn describe_params(
    p: &Sift,
    size: (u32, u32),
    at: &DescribeLists<'_>,
    layer: u32,
    given: bool,
    stride: u32,
    seg: u32,
) -> [u32; 16] {
    let mut w = [0u32; 16];
    w[..11].copy_from_slice(&[
        size.0,
        size.1,
        p.sigma.to_bits(),
        at.kp_capacity,
        stride,
        u32::from(p.root_sift),
        layer,
        at.cand_capacity,
        at.cand_offset,
        u32::from(given),
        seg,
    ]);
    w
}

/// Blur of Gaussian image `i` over image `i - 1` of an octave (index 0: the octave's first
/// image), as buildGaussianPyramid computes it in double precision.
fn layer_sigmas(sigma: f64, layers: u32) -> Vec<f64> {
    let k = 2f64.powf(1.0 / f64::from(layers));
    let mut sig = vec![sigma];
    for i in 1..layers + 3 {
        let prev = k.powi(i as i32 - 1) * sigma;
        let total = prev * k;
        sig.push((total * total - prev * prev).sqrt());
    }
    sig
}

fn check_params(p: &Sift) -> Result<()> {
    if !(1..=MAX_LAYERS).contains(&p.n_octave_layers) {
        return Err(Error::param(
            "nOctaveLayers",
            format!(
                "SIFT takes 1 to {MAX_LAYERS} layers per octave, got {}",
                p.n_octave_layers
            ),
        ));
    }
    for (name, v) in [
        ("contrastThreshold", p.contrast_threshold),
        ("edgeThreshold", p.edge_threshold),
        ("sigma", p.sigma),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::param(
                name,
                format!("must be a number above 0, got {v}"),
            ));
        }
    }
    let sigmas = layer_sigmas(f64::from(p.sigma), p.n_octave_layers);
    let widest = sigmas.iter().copied().fold(0.0, f64::max);
    if gaussian_ksize(widest) > MAX_KERNEL {
        return Err(Error::param(
            "sigma",
            format!(
                "sigma {} with {} layers blurs by up to {widest:.2} between layers, which needs \
                 a {}-tap kernel; gpucv's Gaussians have at most {MAX_KERNEL} taps (use a \
                 smaller sigma or more layers)",
                p.sigma,
                p.n_octave_layers,
                gaussian_ksize(widest)
            ),
        ));
    }
    Ok(())
}

/// Room for the extrema, candidates and keypoints of an octave of `w x h` pixels: one
/// extremum in 64 pixels, one candidate in 256 and 1.5 keypoints a candidate (real images
/// give about one candidate in 1,000 pixels at the doubled octave); a list that overflows is
/// rerun with room.
fn initial_capacity(w: u32, h: u32) -> [u32; 3] {
    let cand = (w * h / 256).max(256);
    [4 * cand, cand, cand + cand / 2]
}

impl Recorder<'_> {
    /// The first image of the first octave: the input doubled (OpenCV's firstOctave -1) or
    /// not (0, where `compute` is given no keypoint of the doubled octave), blurred to sigma
    /// from the assumed camera blur of 0.5 input pixels.
    fn sift_base(
        &mut self,
        img: &GpuImage<Gray>,
        p: &Sift,
        double: bool,
    ) -> Result<GpuImage<Gray>> {
        let sigma = f64::from(p.sigma);
        let (w, h) = (img.width(), img.height());
        let up = if double {
            Some(self.resize(img, 2 * w, 2 * h, Interp::Bilinear)?)
        } else {
            None
        };
        let init = if double { 4.0 * 0.25 } else { 0.25 };
        let sig_diff = (sigma * sigma - init).max(0.01).sqrt();
        self.gaussian_blur(
            up.as_ref().unwrap_or(img),
            gaussian_ksize(sig_diff),
            sig_diff as f32,
            Border::Reflect101,
        )
    }

    /// An octave's `layers + 3` Gaussian images from its first.
    fn sift_gaussians(
        &mut self,
        first: GpuImage<Gray>,
        sigmas: &[f64],
    ) -> Result<Vec<GpuImage<Gray>>> {
        let mut gauss = vec![first];
        for (i, &s) in sigmas.iter().enumerate().skip(1) {
            let g = self.gaussian_blur(
                &gauss[i - 1],
                gaussian_ksize(s),
                s as f32,
                Border::Reflect101,
            )?;
            gauss.push(g);
        }
        Ok(gauss)
    }

    /// Orientations (unless `given`) and descriptors of an octave's candidates, one dispatch
    /// per Gaussian layer in `layers`, each binding its image.
    fn sift_describe(
        &mut self,
        p: &Sift,
        gauss: &[GpuImage<Gray>],
        at: &DescribeLists<'_>,
        layers: std::ops::RangeInclusive<u32>,
        given: bool,
    ) -> Result<()> {
        if self.gpu().shape() == KernelShape::Cpu {
            return self.sift_describe_lanes(p, gauss, at, layers, given);
        }
        let spec = Spec::plain().with("LAYERS", SpecValue::I32(p.n_octave_layers as i32));
        let describe_pipe = self.gpu().pipeline(Kernel::SiftDescribe, &spec)?;
        let (ow, oh) = (gauss[0].width(), gauss[0].height());
        let groups = DESCRIBE_GROUPS;
        let mut dispatches = Vec::new();
        for layer in layers {
            let words = describe_params(p, (ow, oh), at, layer, given, groups, 0);
            let uniform = self.uniform(bytemuck::cast_slice(&words));
            let bind = self.bind_group(
                &describe_pipe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    gauss[layer as usize].binding(),
                    at.candidates.clone(),
                    at.keypoints.binding(),
                ],
            );
            dispatches.push((describe_pipe.clone(), bind, [groups, 1, 1]));
        }
        self.run("sift_describe", &dispatches);
        Ok(())
    }

    /// [`Recorder::sift_describe`]'s CPU shape: the candidates listed by layer, then per layer
    /// an invocation a candidate for its orientations (appending keypoints) and an invocation
    /// a keypoint for its descriptor, each histogram in the invocation's own memory.
    fn sift_describe_lanes(
        &mut self,
        p: &Sift,
        gauss: &[GpuImage<Gray>],
        at: &DescribeLists<'_>,
        layers: std::ops::RangeInclusive<u32>,
        given: bool,
    ) -> Result<()> {
        let spec = Spec::plain().with("LAYERS", SpecValue::I32(p.n_octave_layers as i32));
        let index_pipe = self
            .gpu()
            .pipeline(Kernel::SiftLayerIndex, &Spec::plain())?;
        let orient_pipe = self.gpu().pipeline(Kernel::SiftOrientLane, &spec)?;
        let descriptor_pipe = self.gpu().pipeline(Kernel::SiftDescriptorLane, &spec)?;
        let seg = at.cand_capacity;
        let index = self.list(LAYER_SEGMENTS + LAYER_SEGMENTS * seg)?;
        self.encoder()
            .clear_buffer(index.buffer(), 0, Some(4 * u64::from(LAYER_SEGMENTS)));
        // Grid-stride loops over lists whose counts the GPU holds: enough workgroups for a
        // full list, at most LANE_GROUPS.
        let groups = |n: u32| n.div_ceil(64).clamp(1, LANE_GROUPS);
        let cand_groups = groups(at.cand_capacity);
        let uniform = self.uniform(bytemuck::cast_slice(&[
            at.cand_offset,
            at.cand_capacity,
            seg,
            64 * cand_groups,
        ]));
        let bind = self.bind_group(
            &index_pipe,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                at.candidates.clone(),
                index.binding(),
            ],
        );
        self.run("sift_orient", &[(index_pipe, bind, [cand_groups, 1, 1])]);
        // The keypoint count before each layer's orientations: where its keypoints start.
        let marks = self.output::<Gray>(LAYER_SEGMENTS, 1)?;
        let kp_groups = groups(at.kp_capacity);
        for layer in layers {
            let size = (gauss[0].width(), gauss[0].height());
            let words = |stride| describe_params(p, size, at, layer, given, stride, seg);
            self.encoder().copy_buffer_to_buffer(
                at.keypoints.buffer(),
                0,
                marks.buffer(),
                4 * u64::from(layer),
                4,
            );
            let uniform = self.uniform(bytemuck::cast_slice(&words(64 * cand_groups)));
            let bind = self.bind_group(
                &orient_pipe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    gauss[layer as usize].binding(),
                    at.candidates.clone(),
                    index.binding(),
                    at.keypoints.binding(),
                ],
            );
            self.run(
                "sift_orient",
                &[(orient_pipe.clone(), bind, [cand_groups, 1, 1])],
            );
            let uniform = self.uniform(bytemuck::cast_slice(&words(64 * kp_groups)));
            let bind = self.bind_group(
                &descriptor_pipe,
                &[
                    uniform.buffer().as_entire_buffer_binding(),
                    gauss[layer as usize].binding(),
                    marks.binding(),
                    at.keypoints.binding(),
                ],
            );
            self.run(
                "sift_describe",
                &[(descriptor_pipe.clone(), bind, [kp_groups, 1, 1])],
            );
        }
        Ok(())
    }
    /// The scale space, points and keypoints of every octave of `img`, recorded; `caps` holds
    /// each octave's capacities where a run before overflowed.
    pub(crate) fn sift_octaves(
        &mut self,
        img: &GpuImage<Gray>,
        p: &Sift,
        caps: &[[u32; 3]],
    ) -> Result<Vec<OctaveLists>> {
        let layers = p.n_octave_layers;
        let (w, h) = (img.width(), img.height());
        let sigma = f64::from(p.sigma);
        let base = self.sift_base(img, p, true)?;
        let octaves = octave_count(w, h);
        let sigmas = layer_sigmas(sigma, layers);
        let threshold = (0.5 * f64::from(p.contrast_threshold) / f64::from(layers) * 255.0).floor();
        let spec = Spec::plain().with("LAYERS", SpecValue::I32(layers as i32));
        let dog_pipe = self.gpu().pipeline(Kernel::SiftDog, &Spec::plain())?;
        let extrema_pipe = self.gpu().pipeline(Kernel::SiftExtrema, &spec)?;
        let refine_pipe = self.gpu().pipeline(Kernel::SiftRefine, &spec)?;
        let mut lists = Vec::new();
        let mut first = base;
        for o in 0..octaves {
            let (ow, oh) = (first.width(), first.height());
            let gauss = self.sift_gaussians(first, &sigmas)?;
            // Differences of successive Gaussians, layers + 2 of them.
            let quads = (u64::from(ow) * u64::from(oh)).div_ceil(4) as u32;
            let mut dogs = Vec::new();
            for i in 0..layers as usize + 2 {
                let d = self.output::<Gray>(ow, oh)?;
                let uniform = self.uniform(bytemuck::cast_slice(&[quads, 0, 0, 0]));
                let bind = self.bind_group(
                    &dog_pipe,
                    &[
                        uniform.buffer().as_entire_buffer_binding(),
                        gauss[i].binding(),
                        gauss[i + 1].binding(),
                        d.binding(),
                    ],
                );
                let groups = quads.div_ceil(256);
                let (gx, gy) = (groups.min(65535), groups.div_ceil(65535));
                self.run("sift_dog", &[(dog_pipe.clone(), bind, [gx, gy, 1])]);
                dogs.push(d);
            }
            let capacity = caps
                .get(o as usize)
                .copied()
                .unwrap_or(initial_capacity(ow, oh));
            let [raw_cap, cand_cap, kp_cap] = capacity;
            let cand_offset = 4 + 2 * raw_cap;
            let points = self.list(cand_offset + CANDIDATE_WORDS * cand_cap)?;
            let uniform = self.uniform(bytemuck::cast_slice(&[
                ow,
                oh,
                (threshold as f32).to_bits(),
                p.contrast_threshold.to_bits(),
                p.edge_threshold.to_bits(),
                raw_cap,
                cand_cap,
                cand_offset,
            ]));
            let mut entries = vec![uniform.buffer().as_entire_buffer_binding()];
            for i in 0..MAX_LAYERS as usize + 2 {
                entries.push(dogs[i.min(dogs.len() - 1)].binding());
            }
            entries.push(points.binding());
            let extrema_bind = self.bind_group(&extrema_pipe, &entries);
            let refine_bind = self.bind_group(&refine_pipe, &entries);
            let refine_groups = raw_cap.div_ceil(64).min(DESCRIBE_GROUPS);
            self.run(
                "sift_extrema",
                &[(
                    extrema_pipe.clone(),
                    extrema_bind,
                    [ow.div_ceil(4).div_ceil(16), oh.div_ceil(32).div_ceil(4), 1],
                )],
            );
            self.run(
                "sift_refine",
                &[(refine_pipe.clone(), refine_bind, [refine_groups, 1, 1])],
            );
            let keypoints = self.list(1 + KEYPOINT_WORDS * kp_cap)?;
            let lists_at = DescribeLists {
                candidates: points.binding(),
                cand_offset,
                cand_capacity: cand_cap,
                keypoints: &keypoints,
                kp_capacity: kp_cap,
            };
            self.sift_describe(p, &gauss, &lists_at, 1..=layers, false)?;
            lists.push(OctaveLists {
                octave: o,
                points,
                keypoints,
                capacity,
            });
            if o + 1 == octaves {
                break;
            }
            let src = &gauss[layers as usize];
            first = self.resize(src, src.width() / 2, src.height() / 2, Interp::Nearest)?;
        }
        Ok(lists)
    }
}

/// Octaves searched for an input of `w x h`: OpenCV's count from the doubled image, less the
/// small octaves at whose size no pixel lies SIFT_IMG_BORDER from every edge.
fn octave_count(w: u32, h: u32) -> u32 {
    let min_side = f64::from(2 * w.min(h));
    let opencv = ((min_side.log2() - 2.0).round() as i64 + 1).max(0) as u32;
    let mut usable = 0;
    let (mut ow, mut oh) = (2 * w, 2 * h);
    while usable < opencv && ow > 2 * IMG_BORDER && oh > 2 * IMG_BORDER {
        usable += 1;
        ow /= 2;
        oh /= 2;
    }
    usable
}

impl Gpu {
    /// `cv2.SIFT_create(...).detectAndCompute(img, None)` on a grey image of 0..255 values:
    /// keypoints sorted by position, and their descriptors. Records, submits once and reads
    /// back (a second time, with room, in the rare case that a list overflowed).
    pub fn sift(&self, img: &GpuImage<Gray>, params: &Sift) -> Result<SiftFeatures> {
        self.sift_timed(img, params, &mut Vec::new())
    }

    /// [`Gpu::sift`] with cv2's detection mask: `mask` holds a byte per pixel (row-major,
    /// the image's size), and keypoints whose rounded position falls on a zero are dropped
    /// after the `nfeatures` selection, as `KeyPointsFilter::runByPixelsMask` drops them.
    pub fn sift_masked(
        &self,
        img: &GpuImage<Gray>,
        params: &Sift,
        mask: &[u8],
    ) -> Result<SiftFeatures> {
        super::check_mask(mask, img)?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        let all = self.sift(img, params)?;
        let mut out = SiftFeatures::default();
        for (i, k) in all.keypoints.iter().enumerate() {
            // OpenCV's MaskPredicate: (int)(y + 0.5), (int)(x + 0.5).
            let (x, y) = ((k.x + 0.5) as usize, (k.y + 0.5) as usize);
            if x < w && y < h && mask[y * w + x] != 0 {
                out.keypoints.push(*k);
                out.descriptors.extend_from_slice(all.descriptor(i));
            }
        }
        Ok(out)
    }

    /// `cv2.SIFT_create(...).compute(img, keypoints)`: the 128-value descriptors of given
    /// keypoints (a row per keypoint, in their order), each at its own position, size and
    /// angle in the Gaussian image its packed `octave` names, as OpenCV unpacks it (the octave
    /// in the low byte, -1 for the doubled image; the layer, 0 to layers + 2, in the next).
    /// As OpenCV, the scale space starts from the doubled image only where some keypoint
    /// lies in octave -1, and reaches the largest octave asked for. Keypoints of any detector
    /// can be described this way (an ORB keypoint's octave is its pyramid level, layer 0).
    /// One submission.
    pub fn sift_compute(
        &self,
        img: &GpuImage<Gray>,
        keypoints: &[KeyPoint],
        params: &Sift,
    ) -> Result<Vec<f32>> {
        check_params(params)?;
        if keypoints.is_empty() {
            return Ok(Vec::new());
        }
        let layers = params.n_octave_layers;
        // OpenCV's unpackOctave.
        let mut unpacked = Vec::with_capacity(keypoints.len());
        for (i, k) in keypoints.iter().enumerate() {
            let mut o = k.octave & 255;
            if o >= 128 {
                o |= -128;
            }
            let layer = ((k.octave >> 8) & 255) as u32;
            if !(-1..=16).contains(&o) {
                return Err(Error::param(
                    "keypoints",
                    format!(
                        "keypoint {i}'s octave {o} is outside SIFT's pyramid (-1, the doubled image, to 16)"
                    ),
                ));
            }
            if layer > layers + 2 {
                return Err(Error::param(
                    "keypoints",
                    format!(
                        "keypoint {i}'s layer {layer} is past the {} Gaussian images of an octave with {layers} layers",
                        layers + 3
                    ),
                ));
            }
            if !(k.x.is_finite() && k.y.is_finite() && k.size.is_finite() && k.angle.is_finite()) {
                return Err(Error::param(
                    "keypoints",
                    format!("keypoint {i} has a position, size or angle that is not a number"),
                ));
            }
            let scale = if o >= 0 {
                1.0 / (1u32 << o) as f32
            } else {
                (1u32 << -o) as f32
            };
            unpacked.push((o, layer, scale));
        }
        let first = unpacked.iter().map(|u| u.0).min().unwrap_or(0).min(0);
        let last = unpacked.iter().map(|u| u.0).max().unwrap_or(0);
        let octaves = (last - first + 1) as u32;
        let (w, h) = (img.width(), img.height());
        let (bw, bh) = if first < 0 { (2 * w, 2 * h) } else { (w, h) };
        if (bw >> (octaves - 1)) < 2 || (bh >> (octaves - 1)) < 2 {
            return Err(Error::param(
                "keypoints",
                format!(
                    "a keypoint's octave {last} is past the pyramid of this {w}x{h} image (its octave images would be under 2 pixels)"
                ),
            ));
        }
        // Per octave, the candidates' words (flow/sift_describe with `given`).
        let mut per_octave: Vec<Vec<u32>> = vec![Vec::new(); octaves as usize];
        for (i, (k, &(o, layer, scale))) in keypoints.iter().zip(&unpacked).enumerate() {
            per_octave[(o - first) as usize].extend_from_slice(&[
                0,
                0,
                layer,
                (k.x * scale).to_bits(),
                (k.y * scale).to_bits(),
                (k.size * scale * 0.5).to_bits(),
                i as u32,
                k.angle.to_bits(),
            ]);
        }
        let sigmas = layer_sigmas(f64::from(params.sigma), layers);
        let mut rec = self.recorder();
        let mut first_image = rec.sift_base(img, params, first < 0)?;
        let mut lists = Vec::new();
        for (o, words) in per_octave.iter().enumerate() {
            let gauss = rec.sift_gaussians(first_image, &sigmas)?;
            if !words.is_empty() {
                let n = (words.len() / 8) as u32;
                let mut list = vec![0u32, n];
                list.extend_from_slice(words);
                let candidates = rec.storage_data(bytemuck::cast_slice(&list));
                let out = rec.list(1 + KEYPOINT_WORDS * n)?;
                let at = DescribeLists {
                    candidates: candidates.buffer().as_entire_buffer_binding(),
                    cand_offset: 2,
                    cand_capacity: n,
                    keypoints: &out,
                    kp_capacity: n,
                };
                rec.sift_describe(params, &gauss, &at, 0..=layers + 2, true)?;
                lists.push((out, n));
            }
            if o + 1 == per_octave.len() {
                break;
            }
            let src = &gauss[layers as usize];
            first_image = rec.resize(src, src.width() / 2, src.height() / 2, Interp::Nearest)?;
        }
        rec.submit()?;
        let mut descriptors = vec![0.0f32; keypoints.len() * SIFT_DIMS];
        for (out, n) in lists {
            let words = out.download_prefix(self, 1 + u64::from(n * KEYPOINT_WORDS))?;
            if words[0].to_bits() != n {
                return Err(Error::Gpu(format!(
                    "SIFT compute described {} of {n} keypoints",
                    words[0].to_bits()
                )));
            }
            for k in 0..n as usize {
                let at = 1 + k * KEYPOINT_WORDS as usize;
                let index = words[at + 6].to_bits() as usize;
                descriptors[index * SIFT_DIMS..(index + 1) * SIFT_DIMS]
                    .copy_from_slice(&words[at + 8..at + 8 + SIFT_DIMS]);
            }
        }
        Ok(descriptors)
    }

    /// As [`Gpu::sift`], adding the GPU time of each recorded operation (the blurs, the
    /// differences, the extrema, their refinement, the descriptions) to `timings`: for
    /// profiling (`examples/stages.rs`) and `gpucv bench`.
    pub fn sift_timed(
        &self,
        img: &GpuImage<Gray>,
        params: &Sift,
        timings: &mut Vec<OpTiming>,
    ) -> Result<SiftFeatures> {
        check_params(params)?;
        let (w, h) = (img.width(), img.height());
        if octave_count(w, h) == 0 {
            return Ok(SiftFeatures::default());
        }
        let mut caps: Vec<[u32; 3]> = Vec::new();
        loop {
            let mut rec = self.recorder();
            let lists = rec.sift_octaves(img, params, &caps)?;
            // The lists' counters (extrema, candidates, keypoints) into one small buffer, read
            // first.
            let counts = rec.output::<Gray>(4 * lists.len() as u32, 1)?;
            for (i, l) in lists.iter().enumerate() {
                let at = 16 * i as u64;
                let enc = rec.encoder();
                enc.copy_buffer_to_buffer(l.points.buffer(), 0, counts.buffer(), at, 8);
                enc.copy_buffer_to_buffer(l.keypoints.buffer(), 0, counts.buffer(), at + 8, 4);
            }
            timings.extend(rec.submit()?.ops);
            let words: Vec<u32> = counts
                .download(self)?
                .into_iter()
                .map(f32::to_bits)
                .collect();
            let found: Vec<[u32; 3]> = words.chunks(4).map(|c| [c[0], c[1], c[2]]).collect();
            let overflowed = lists
                .iter()
                .zip(&found)
                .any(|(l, f)| (0..3).any(|k| f[k] > l.capacity[k]));
            if overflowed {
                // Room for what was found and a quarter more; a candidate list that
                // overflowed also starved the keypoints, which get 1.5 a candidate.
                caps = lists
                    .iter()
                    .zip(&found)
                    .map(|(l, f)| {
                        let room = |k: usize| l.capacity[k].max(f[k] + f[k] / 4);
                        let cand = room(1);
                        [room(0), cand, room(2).max(cand + cand / 2)]
                    })
                    .collect();
                continue;
            }
            let mut raw = Vec::new();
            for (i, l) in lists.iter().enumerate() {
                let n = found[i][2];
                if n == 0 {
                    continue;
                }
                let words = l
                    .keypoints
                    .download_prefix(self, 1 + u64::from(n * KEYPOINT_WORDS))?;
                for k in 0..n as usize {
                    let at = 1 + k * KEYPOINT_WORDS as usize;
                    raw.push((l.octave, words[at..at + KEYPOINT_WORDS as usize].to_vec()));
                }
            }
            return Ok(finish(raw, params));
        }
    }
}

/// One keypoint of octave `o` from its words: OpenCV's field formulas, then its scaling from
/// the doubled image (firstOctave = -1) to input pixels.
fn keypoint_of(o: u32, words: &[f32], p: &Sift) -> KeyPoint {
    let bits = |i: usize| words[i].to_bits();
    let (c, r, layer) = (bits(0) as i32, bits(1) as i32, bits(2) as i32);
    let (xc, xr, xi) = (words[3], words[4], words[5]);
    let scale = (1u32 << o) as f32;
    let layers = p.n_octave_layers as f32;
    let packed = o as i32 + (layer << 8) + ((((xi + 0.5) * 255.0).round_ties_even() as i32) << 16);
    let size = p.sigma * 2f32.powf((layer as f32 + xi) / layers) * scale * 2.0;
    KeyPoint {
        x: (c as f32 + xc) * scale * 0.5,
        y: (r as f32 + xr) * scale * 0.5,
        size: size * 0.5,
        angle: words[7],
        response: words[6],
        octave: (packed & !255) | ((packed - 1) & 255),
    }
}

/// cv2's KeyPoint_LessThan: x, y, then larger size, angle, larger response, larger octave.
fn opencv_order(a: &KeyPoint, b: &KeyPoint) -> std::cmp::Ordering {
    a.x.total_cmp(&b.x)
        .then(a.y.total_cmp(&b.y))
        .then(b.size.total_cmp(&a.size))
        .then(a.angle.total_cmp(&b.angle))
        .then(b.response.total_cmp(&a.response))
        .then(b.octave.cmp(&a.octave))
}

/// Sorting, duplicate removal and `nfeatures`, as detectAndCompute does after detection.
fn finish(raw: Vec<(u32, Vec<f32>)>, p: &Sift) -> SiftFeatures {
    let mut items: Vec<(KeyPoint, &[f32])> = raw
        .iter()
        .map(|(o, w)| (keypoint_of(*o, w, p), &w[8..]))
        .collect();
    items.sort_by(|a, b| opencv_order(&a.0, &b.0));
    items.dedup_by(|b, a| {
        a.0.x == b.0.x && a.0.y == b.0.y && a.0.size == b.0.size && a.0.angle == b.0.angle
    });
    if p.nfeatures > 0 && items.len() > p.nfeatures {
        let mut responses: Vec<f32> = items.iter().map(|i| i.0.response).collect();
        responses.sort_by(|a, b| b.total_cmp(a));
        let cut = responses[p.nfeatures - 1];
        items.retain(|i| i.0.response >= cut);
    }
    let mut out = SiftFeatures {
        keypoints: Vec::with_capacity(items.len()),
        descriptors: Vec::with_capacity(items.len() * SIFT_DIMS),
    };
    for (k, d) in items {
        out.keypoints.push(k);
        out.descriptors.extend_from_slice(d);
    }
    out
}

/// Every specialisation of the SIFT kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs = vec![
        (Kernel::SiftDog, Spec::plain()),
        (Kernel::SiftLayerIndex, Spec::plain()),
    ];
    for layers in 1..=MAX_LAYERS {
        let spec = Spec::plain().with("LAYERS", SpecValue::I32(layers as i32));
        for k in [
            Kernel::SiftExtrema,
            Kernel::SiftRefine,
            Kernel::SiftDescribe,
            Kernel::SiftOrientLane,
            Kernel::SiftDescriptorLane,
        ] {
            specs.push((k, spec.clone()));
        }
    }
    specs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigmas_follow_opencv() {
        let s = layer_sigmas(1.6, 3);
        assert_eq!(s.len(), 6);
        // sqrt((1.6 k^i)^2 - (1.6 k^(i-1))^2) with k = 2^(1/3).
        assert!((s[1] - 1.2262735).abs() < 1e-6, "{s:?}");
        assert!((s[5] - 3.0900156).abs() < 1e-6, "{s:?}");
    }

    #[test]
    fn octaves_as_opencv_less_tiny_ones() {
        // 1920x1080: doubled min side 2160, round(log2(2160) - 2) + 1 = 10; from 2160 rows the
        // 9th octave has 8 rows, too few for a 5-pixel border on both sides.
        assert_eq!(octave_count(1920, 1080), 8);
        assert_eq!(octave_count(256, 256), 6);
        assert_eq!(octave_count(5, 5), 0);
    }
}
