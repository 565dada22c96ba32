//! Template matching with `cv2.matchTemplate`'s semantics (TM_SQDIFF, TM_CCORR_NORMED,
//! TM_CCOEFF_NORMED): the cross term directly for small templates and through the FFT for
//! large ones, window statistics kept exact enough in f32 by shifting each window to one of
//! its own pixels, and OpenCV's rules for flat windows. [`best_matches`] picks the K best
//! positions with non-maximum suppression; [`Recorder::match_template_multiscale`] searches
//! the image's Gaussian pyramid.

pub mod descriptors;

use crate::border::Border;
use crate::error::{Error, Result};
use crate::fft::fast_length;
use crate::gpu::Gpu;
use crate::image::{Complex, GpuImage, Gray, Rgba};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::Recorder;

/// Templates up to this side (and [`DIRECT_MAX_AREA`] pixels) correlate directly; larger
/// ones through the FFT.
pub const DIRECT_MAX_SIDE: u32 = 32;
/// Largest template area correlated directly.
pub const DIRECT_MAX_AREA: u32 = 256;

/// The score of [`Recorder::match_template`], as OpenCV's `TM_*` methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatchMethod {
    /// `TM_SQDIFF`: sum of squared differences; best is lowest.
    SqDiff,
    /// `TM_CCORR_NORMED`: correlation over the product of the norms; best is highest.
    CcorrNormed,
    /// `TM_CCOEFF_NORMED`: normalised cross-correlation of the zero-mean window and
    /// template, in [-1, 1]; best is highest.
    CcoeffNormed,
}

impl MatchMethod {
    /// Whether a higher score is a better match.
    pub fn higher_is_better(self) -> bool {
        self != MatchMethod::SqDiff
    }

    fn code(self) -> u32 {
        match self {
            MatchMethod::SqDiff => 0,
            MatchMethod::CcorrNormed => 1,
            MatchMethod::CcoeffNormed => 2,
        }
    }
}

/// A template on the GPU with its statistics (computed once, in f64, on upload).
pub struct Template {
    raw: GpuImage<Gray>,
    centred: GpuImage<Gray>,
    mean: f64,
    sum2: f64,
    centred_sum: f64,
    centred_sum2: f64,
}

impl Template {
    /// Uploads a `width x height` template.
    pub fn from_slice(gpu: &Gpu, width: u32, height: u32, data: &[f32]) -> Result<Template> {
        if data.len() as u64 != u64::from(width) * u64::from(height) || data.is_empty() {
            return Err(Error::param(
                "template",
                format!(
                    "a {width}x{height} template needs {} values, got {}",
                    u64::from(width) * u64::from(height),
                    data.len()
                ),
            ));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(Error::param(
                "template",
                "the template has NaN or infinite values",
            ));
        }
        let n = data.len() as f64;
        let mean = data.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let sum2 = data
            .iter()
            .map(|&v| f64::from(v) * f64::from(v))
            .sum::<f64>();
        let centred: Vec<f32> = data.iter().map(|&v| (f64::from(v) - mean) as f32).collect();
        let centred_sum = centred.iter().map(|&v| f64::from(v)).sum::<f64>();
        let centred_sum2 = centred
            .iter()
            .map(|&v| f64::from(v) * f64::from(v))
            .sum::<f64>();
        Ok(Template {
            raw: GpuImage::from_slice(gpu, width, height, data)?,
            centred: GpuImage::from_slice(gpu, width, height, &centred)?,
            mean,
            sum2,
            centred_sum,
            centred_sum2,
        })
    }

    /// A template from a GPU image (read back once to compute its statistics).
    pub fn from_image(gpu: &Gpu, img: &GpuImage<Gray>) -> Result<Template> {
        Template::from_slice(gpu, img.width(), img.height(), &img.download(gpu)?)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.raw.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.raw.height()
    }
}

/// One match: the template's top-left corner in the image and its score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// Column of the template's top-left corner (in level-0 pixels for multi-scale search).
    pub x: f32,
    /// Row of the top-left corner.
    pub y: f32,
    /// The method's score.
    pub score: f32,
    /// Pyramid level it was found at (0: the image itself).
    pub level: u32,
}

impl Recorder<'_> {
    /// `cv2.matchTemplate(img, templ, method)`: a `(W - w + 1) x (H - h + 1)` map of scores
    /// of the template at each top-left position.
    pub fn match_template(
        &mut self,
        img: &GpuImage<Gray>,
        templ: &Template,
        method: MatchMethod,
    ) -> Result<GpuImage<Gray>> {
        let (w, h) = (img.width(), img.height());
        let (tw, th) = (templ.width(), templ.height());
        if tw > w || th > h {
            return Err(Error::param(
                "template",
                format!("the {tw}x{th} template is larger than the {w}x{h} image"),
            ));
        }
        let limit = self.gpu.binding_limit();
        if img.byte_len() * 2 > limit {
            return Err(Error::TooLarge {
                width: w,
                height: h,
                bytes: img.byte_len() * 2,
                limit_name: "max_storage_buffer_binding_size (template matching keeps its window sums in one binding)",
                limit,
            });
        }
        self.input(img, "match_template")?;
        self.input(&templ.raw, "match_template")?;
        self.input(&templ.centred, "match_template")?;
        let (ow, oh) = (w - tw + 1, h - th + 1);
        let centred = method == MatchMethod::CcoeffNormed;
        let t = if centred { &templ.centred } else { &templ.raw };
        // Centring the image by the template's mean keeps the cross term's rounding small; a
        // zero-mean template makes it free.
        let bias = if centred { templ.mean as f32 } else { 0.0 };
        let direct = tw <= DIRECT_MAX_SIDE && th <= DIRECT_MAX_SIDE && tw * th <= DIRECT_MAX_AREA;
        let (cc, cc_stride) = if direct {
            (self.correlate_direct(img, t, (ow, oh), bias)?, ow)
        } else {
            let (fw, fh) = (fast_length(w), fast_length(h));
            let ipad = self.fft_pad_biased(
                img,
                (fw, fh, fh),
                (0, 0),
                (0, 0),
                Border::Constant(0.0),
                bias,
            )?;
            let fi = self.rfft2(&ipad)?;
            let ft = self.padded_spectrum(t, (fw, fh))?;
            let prod = self.spectrum_mul(&fi, &ft, true)?;
            (self.irfft2(&prod, fw)?, fw)
        };
        // Each row in blocks of eight pixels, (sum, sum of squares, shift, pixels) as an RGBA
        // image of ceil(w / 8) x h; then the row segments of the template's width from them.
        let bw = w.div_ceil(8);
        let row_blocks = self.output::<Rgba>(bw, h)?;
        let row_blocks_pipeline = self.gpu.pipeline(Kernel::MatchRowBlocks, &Spec::plain())?;
        let row_blocks_uniform = self.uniform(bytemuck::cast_slice(&[w, h, bw, 0]));
        let row_blocks_bind = self.bind_group(
            &row_blocks_pipeline,
            &[
                row_blocks_uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                row_blocks.binding(),
            ],
        );
        let rows = self.output::<Complex>(ow, h)?;
        // Templates of 8 pixels or more: eight segments an invocation (see row_sums_group).
        let (row_kernel, row_spec, row_groups) = if tw >= 8 {
            let spec = Spec::plain().with("R", SpecValue::U32(tw % 8));
            let groups = [ow.div_ceil(8).div_ceil(64), h, 1];
            (Kernel::MatchRowSumsGroup, spec, groups)
        } else {
            (
                Kernel::MatchRowSums,
                Spec::plain(),
                [ow.div_ceil(64), h.div_ceil(4), 1],
            )
        };
        let pipeline = self.gpu.pipeline(row_kernel, &row_spec)?;
        let uniform = self.uniform(bytemuck::cast_slice(&[w, h, ow, tw, bw, 0, 0, 0]));
        let bind = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                rows.binding(),
                row_blocks.binding(),
            ],
        );
        // The segments eight rows at a time: (sum, sum of squares, shift, rows) as an RGBA
        // image of ow x ceil(h / 8).
        let blocks = self.output::<Rgba>(ow, h.div_ceil(8))?;
        let col_blocks = self.gpu.pipeline(Kernel::MatchColBlocks, &Spec::plain())?;
        // col_blocks reads the first four words of row_sums' parameters (w, h, ow, tw).
        let blocks_bind = self.bind_group(
            &col_blocks,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                rows.binding(),
                blocks.binding(),
            ],
        );
        let dst = self.output::<Gray>(ow, oh)?;
        let t_norm = match method {
            MatchMethod::SqDiff => templ.sum2,
            MatchMethod::CcorrNormed => templ.sum2.sqrt(),
            MatchMethod::CcoeffNormed => templ.centred_sum2.sqrt(),
        } as f32;
        let flat = centred && templ.centred_sum2 / f64::from(tw * th) < f64::EPSILON;
        let params: [u32; 12] = [
            w,
            ow,
            oh,
            tw,
            th,
            cc_stride,
            method.code(),
            u32::from(flat),
            t_norm.to_bits(),
            bias.to_bits(),
            (if centred { templ.centred_sum } else { 0.0 } as f32).to_bits(),
            0,
        ];
        // Templates of 8 rows or more: eight outputs an invocation (see score_group).
        let (score_kernel, score_spec, score_groups) = if th >= 8 {
            let spec = Spec::plain().with("R", SpecValue::U32(th % 8));
            (
                Kernel::MatchScoreGroup,
                spec,
                [ow.div_ceil(64), oh.div_ceil(8), 1],
            )
        } else {
            (
                Kernel::MatchScore,
                Spec::plain(),
                [ow.div_ceil(64), oh.div_ceil(4), 1],
            )
        };
        let score = self.gpu.pipeline(score_kernel, &score_spec)?;
        let score_uniform = self.uniform(bytemuck::cast_slice(&params));
        let score_bind = self.bind_group(
            &score,
            &[
                score_uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                rows.binding(),
                cc.binding(),
                dst.binding(),
                blocks.binding(),
            ],
        );
        // One operation per step, so that the bench times each.
        self.run(
            "match_row_blocks",
            &[(
                row_blocks_pipeline,
                row_blocks_bind,
                [bw.div_ceil(64), h.div_ceil(4), 1],
            )],
        );
        self.run("match_row_sums", &[(pipeline, bind, row_groups)]);
        self.run(
            "match_col_blocks",
            &[(
                col_blocks,
                blocks_bind,
                [ow.div_ceil(64), h.div_ceil(8).div_ceil(4), 1],
            )],
        );
        self.run("match_score", &[(score, score_bind, score_groups)]);
        Ok(dst)
    }

    fn correlate_direct(
        &mut self,
        img: &GpuImage<Gray>,
        t: &GpuImage<Gray>,
        (ow, oh): (u32, u32),
        bias: f32,
    ) -> Result<GpuImage<Gray>> {
        let dst = self.output::<Gray>(ow, oh)?;
        let pipeline = self.gpu.pipeline(Kernel::MatchCorrelate, &Spec::plain())?;
        let params: [u32; 8] = [
            img.width(),
            img.height(),
            ow,
            oh,
            t.width(),
            t.height(),
            bias.to_bits(),
            0,
        ];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                img.binding(),
                t.binding(),
                dst.binding(),
            ],
        );
        self.run(
            "match_correlate",
            &[(pipeline, bind, [ow.div_ceil(16), oh.div_ceil(16), 1])],
        );
        Ok(dst)
    }

    /// [`Recorder::match_template`] at every level of the image's Gaussian pyramid where the
    /// template fits (at most `levels`): the template stays as given and the image shrinks,
    /// so level `l` finds the object at `2^l` times the template's size.
    pub fn match_template_multiscale(
        &mut self,
        img: &GpuImage<Gray>,
        templ: &Template,
        method: MatchMethod,
        levels: u32,
    ) -> Result<Vec<GpuImage<Gray>>> {
        let mut fit = 0;
        let (mut w, mut h) = (img.width(), img.height());
        while fit < levels.max(1) && w >= templ.width() && h >= templ.height() {
            fit += 1;
            w = w.div_ceil(2);
            h = h.div_ceil(2);
        }
        if fit == 0 {
            return Err(Error::param(
                "template",
                format!(
                    "the {}x{} template is larger than the {}x{} image",
                    templ.width(),
                    templ.height(),
                    img.width(),
                    img.height()
                ),
            ));
        }
        let pyramid = self.gaussian_pyramid(img, fit, Border::Reflect101)?;
        pyramid
            .iter()
            .map(|level| self.match_template(level, templ, method))
            .collect()
    }
}

/// The `k` best positions of a score map (`width x height`, row-major), each at least
/// `min_distance` pixels (Chebyshev) from every better one: greedy non-maximum suppression.
/// For [`MatchMethod::SqDiff`] lower scores are better.
pub fn best_matches(
    scores: &[f32],
    width: u32,
    height: u32,
    k: usize,
    min_distance: u32,
    method: MatchMethod,
) -> Vec<Match> {
    let w = width as usize;
    let better = |a: f32, b: f32| {
        if method.higher_is_better() {
            a > b
        } else {
            a < b
        }
    };
    // Candidates: local extrema in their 3x3 neighbourhood, best first.
    let mut cand: Vec<Match> = Vec::new();
    for y in 0..height as usize {
        for x in 0..w {
            let v = scores[y * w + x];
            if !v.is_finite() {
                continue;
            }
            let mut peak = true;
            'n: for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if (dx, dy) == (0, 0)
                        || nx < 0
                        || ny < 0
                        || nx >= w as i64
                        || ny >= i64::from(height)
                    {
                        continue;
                    }
                    if better(scores[ny as usize * w + nx as usize], v) {
                        peak = false;
                        break 'n;
                    }
                }
            }
            if peak {
                cand.push(Match {
                    x: x as f32,
                    y: y as f32,
                    score: v,
                    level: 0,
                });
            }
        }
    }
    suppress(cand, k, min_distance, method)
}

/// Greedy non-maximum suppression of matches (any levels, positions in one frame): best first
/// (ties in the given order), each kept when at least `min_distance` pixels (Chebyshev) from
/// every better one kept, `k` at most.
pub fn suppress(
    mut matches: Vec<Match>,
    k: usize,
    min_distance: u32,
    method: MatchMethod,
) -> Vec<Match> {
    matches.sort_by(|a, b| {
        let o = a.score.total_cmp(&b.score);
        if method.higher_is_better() {
            o.reverse()
        } else {
            o
        }
    });
    let mut out: Vec<Match> = Vec::new();
    for m in matches {
        if out.len() == k {
            break;
        }
        let far = out
            .iter()
            .all(|o| (o.x - m.x).abs().max((o.y - m.y).abs()) >= min_distance as f32);
        if far {
            out.push(m);
        }
    }
    out
}

/// Every specialisation of the template matching kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let mut specs: Vec<(Kernel, Spec)> = [
        Kernel::MatchCorrelate,
        Kernel::MatchRowBlocks,
        Kernel::MatchRowSums,
        Kernel::MatchColBlocks,
        Kernel::MatchScore,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect();
    for r in 0..8 {
        for k in [Kernel::MatchRowSumsGroup, Kernel::MatchScoreGroup] {
            specs.push((k, Spec::plain().with("R", SpecValue::U32(r))));
        }
    }
    specs.extend(descriptors::kernel_specs());
    specs
}
