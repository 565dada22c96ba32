//! Canny edges with `cv2.Canny`'s semantics, all on the GPU: Sobel derivatives (aperture 3, 5
//! or 7, replicated border), the L1 or L2 magnitude, non-maximum suppression and the double
//! threshold in one pass; hysteresis as connected components of the candidate pixels
//! (a lock-free union-find over the image, Playne and Hawick 2018) in three more, so that it
//! is complete in a fixed number of dispatches with no readback.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::gpu::KernelShape;
use crate::image::{GpuImage, Gray};
use crate::kernels::{Kernel, Spec, SpecValue};
use crate::recording::Recorder;

/// Parameters of [`Recorder::canny`], as `cv2.Canny(img, low, high, apertureSize, L2gradient)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Canny {
    /// Lower threshold: candidates have a magnitude above it (8-bit scale, as OpenCV).
    pub low: f64,
    /// Upper threshold: edges start at pixels above it. Must not be below `low`.
    pub high: f64,
    /// Sobel aperture: 3, 5 or 7.
    pub aperture: u32,
    /// `sqrt(dx^2 + dy^2)` instead of `|dx| + |dy|`.
    pub l2: bool,
    /// Gaussian pre-blur of this sigma (pixels), rounded back to 8-bit levels; `None` (as
    /// cv2.Canny) for none.
    pub blur: Option<f32>,
}

impl Canny {
    /// Thresholds `low`, `high`; aperture 3, L1 magnitude, no blur (cv2.Canny's defaults).
    pub fn new(low: f64, high: f64) -> Canny {
        Canny {
            low,
            high,
            aperture: 3,
            l2: false,
            blur: None,
        }
    }

    /// The same with the L2 magnitude.
    pub fn l2(self, l2: bool) -> Canny {
        Canny { l2, ..self }
    }

    /// The same with another Sobel aperture.
    pub fn aperture(self, aperture: u32) -> Canny {
        Canny { aperture, ..self }
    }

    /// The same with a Gaussian pre-blur.
    pub fn blur(self, sigma: f32) -> Canny {
        Canny {
            blur: Some(sigma),
            ..self
        }
    }

    /// The integer thresholds on the kernel's magnitude scale, as OpenCV derives them:
    /// aperture 7 divides by 16 (its derivatives are scaled so); L2 clamps to 32767 and
    /// squares; both are floored.
    pub fn magnitude_thresholds(&self) -> Result<(i32, i32)> {
        if !(self.low.is_finite() && self.high.is_finite()) {
            return Err(Error::param(
                "thresholds",
                "Canny thresholds must be numbers",
            ));
        }
        if self.low > self.high {
            return Err(Error::param(
                "thresholds",
                format!(
                    "the low threshold ({}) is above the high one ({}); give low <= high",
                    self.low, self.high
                ),
            ));
        }
        if ![3, 5, 7].contains(&self.aperture) {
            return Err(Error::param(
                "aperture",
                format!(
                    "the Canny Sobel aperture must be 3, 5 or 7, got {}",
                    self.aperture
                ),
            ));
        }
        let scale = |t: f64| {
            let mut t = if self.aperture == 7 { t / 16.0 } else { t };
            if self.l2 {
                t = t.min(32767.0);
                if t > 0.0 {
                    t *= t;
                }
            }
            t.floor().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
        };
        Ok((scale(self.low), scale(self.high)))
    }
}

impl Recorder<'_> {
    /// Canny edges of a grey image on the 8-bit scale (values are rounded and saturated to
    /// 0..255, as cv2 converts to 8-bit): 255 on edges, 0 elsewhere, as `cv2.Canny`.
    pub fn canny(&mut self, src: &GpuImage<Gray>, params: &Canny) -> Result<GpuImage<Gray>> {
        let (low, high) = params.magnitude_thresholds()?;
        let blurred;
        let src = match params.blur {
            Some(sigma) => {
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(Error::param(
                        "blur",
                        format!(
                            "the pre-blur sigma must be a positive number of pixels, got {sigma}"
                        ),
                    ));
                }
                blurred = self.gaussian_blur(src, 0, sigma, Border::Reflect101)?;
                &blurred
            }
            None => src,
        };
        let (w, h) = (src.width(), src.height());
        let limit = self.gpu.binding_limit();
        if src.byte_len() > limit {
            return Err(Error::TooLarge {
                width: w,
                height: h,
                bytes: src.byte_len(),
                limit_name:
                    "max_storage_buffer_binding_size (Canny keeps the image in one binding)",
                limit,
            });
        }
        self.input(src, "canny")?;
        // Scratch: a state byte per pixel, four to a word (`words` a row), and the union-find
        // parent of each pixel id (y * 4 words + x); then the output.
        let words = w.div_ceil(4);
        let state = self.output::<Gray>(words, h)?;
        let parent = self.output::<Gray>(4 * words, h)?;
        let dst = self.output::<Gray>(w, h)?;
        let r = (params.aperture / 2) as i32;
        // Rows of pixels an invocation of canny_nms owns: more on a CPU adapter, where the
        // rows of the window read twice cost most; fewer on GPUs, for more invocations.
        let block_rows = nms_block_rows(self.gpu.shape());
        let nms = self.gpu.pipeline(
            Kernel::CannyNms,
            &Spec::plain()
                .with("R", SpecValue::I32(r))
                .with("BH", SpecValue::U32(block_rows)),
        )?;
        let nms_params: [u32; 8] = [
            w,
            h,
            low as u32,
            high as u32,
            u32::from(params.l2),
            words,
            0,
            0,
        ];
        let nms_uniform = self.uniform(bytemuck::cast_slice(&nms_params));
        let size_uniform = self.uniform(bytemuck::cast_slice(&[
            w,
            h,
            words,
            4 * words,
            block_rows,
            0,
            0,
            0,
        ]));
        // canny_nms: a 16 x 4 workgroup of invocations that own 4 x BH pixels each; the
        // hysteresis passes: 64 invocations along a row, one state word each.
        let nms_groups = [words.div_ceil(16), h.div_ceil(4 * block_rows), 1];
        let groups = [words.div_ceil(64), h, 1];
        let nms_bind = self.bind_group(
            &nms,
            &[
                nms_uniform.buffer().as_entire_buffer_binding(),
                src.binding(),
                state.binding(),
                parent.binding(),
            ],
        );
        // One operation per pass, so that the bench times each.
        self.run("canny_nms", &[(nms, nms_bind, nms_groups)]);
        for (label, kernel, with_dst) in [
            ("canny_link", Kernel::CannyLink, false),
            ("canny_mark", Kernel::CannyMark, false),
            ("canny_output", Kernel::CannyOutput, true),
        ] {
            let pipeline = self.gpu.pipeline(kernel, &Spec::plain())?;
            let mut bindings = vec![
                size_uniform.buffer().as_entire_buffer_binding(),
                state.binding(),
                parent.binding(),
            ];
            if with_dst {
                bindings.push(dst.binding());
            }
            let bind = self.bind_group(&pipeline, &bindings);
            self.run(label, &[(pipeline, bind, groups)]);
        }
        Ok(dst)
    }
}

/// Rows of pixels a `canny_nms` invocation owns (four columns each), by kernel shape.
fn nms_block_rows(shape: KernelShape) -> u32 {
    match shape {
        KernelShape::Cpu => 16,
        KernelShape::Subgroup | KernelShape::Workgroup => 2,
    }
}

/// Every specialisation of the Canny kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    let shapes = [KernelShape::Cpu, KernelShape::Subgroup];
    let mut specs: Vec<(Kernel, Spec)> = (1..=3)
        .flat_map(|r| {
            shapes.map(|shape| {
                (
                    Kernel::CannyNms,
                    Spec::plain()
                        .with("R", SpecValue::I32(r))
                        .with("BH", SpecValue::U32(nms_block_rows(shape))),
                )
            })
        })
        .collect();
    specs.extend(
        [Kernel::CannyLink, Kernel::CannyMark, Kernel::CannyOutput].map(|k| (k, Spec::plain())),
    );
    specs
}
