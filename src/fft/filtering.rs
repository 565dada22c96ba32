//! Filtering in the frequency domain: FFT convolution (equal to the spatial `filter2d` with
//! the same border), Gaussian low-pass and high-pass, hybrid images, spectra for display and
//! the phase/magnitude swap. Grey images; colour images go channel by channel (the CLI does).

use crate::border::Border;
use crate::error::{Error, Result};
use crate::filter::{Kernel2d, MAX_KERNEL};
use crate::image::{Complex, GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

use super::plan::radices;

/// Kernels up to this many taps per side (with `width * height` at most
/// [`SPATIAL_MAX_TAPS`]) run in the spatial domain in [`Recorder::convolve`]; larger ones
/// through the FFT. Measured on lavapipe at 1920x1080 (docs/BENCHMARKS.md, `conv_*` rows of
/// `gpucv bench --suite fft`): the spatial kernel costs about 1.5 ms per tap there, the FFT
/// path 300-520 ms whatever the kernel's size; two runs crossed between 13x13 and 17x17.
pub const SPATIAL_MAX_TAPS: u32 = 15 * 15;

/// How a spectrum is shown by [`Recorder::spectrum_view`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumView {
    /// `log(1 + |F|)`.
    LogMagnitude,
    /// `arg F`, in radians in (-pi, pi].
    Phase,
    /// `|F|`.
    Magnitude,
}

/// Which part of the spectrum a Gaussian frequency filter keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// `G(f) = exp(-2 pi^2 sigma^2 |f|^2)`: a Gaussian blur of `sigma` pixels.
    Low,
    /// `1 - G(f)`: the detail a Gaussian blur removes.
    High,
}

/// A mask of `shaders/fft/spectrum_mask.wgsl`: (mode, sigma).
#[derive(Clone, Copy)]
struct Mask(u32, f32);

const MASK_OFF: Mask = Mask(0, 0.0);

impl Mask {
    fn new(pass: Pass, sigma: f64) -> Mask {
        Mask(if pass == Pass::Low { 2 } else { 3 }, sigma as f32)
    }
}

/// The smallest length >= n whose prime factors are 2, 3, 5 and 7 (the fast FFT lengths).
pub fn fast_length(n: u32) -> u32 {
    (n..=u32::MAX).find(|&m| radices(m).is_some()).unwrap_or(n)
}

fn check_sigma(name: &'static str, sigma: f64) -> Result<()> {
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(Error::param(
            name,
            format!("sigma must be a positive number of pixels, got {sigma}"),
        ));
    }
    Ok(())
}

impl Recorder<'_> {
    fn elementwise(
        &mut self,
        label: &str,
        kernel: Kernel,
        params: &[u8],
        inputs: &[&GpuImage<Complex>],
        groups: [u32; 3],
    ) -> Result<GpuImage<Complex>> {
        let (w, h) = (inputs[0].width(), inputs[0].height());
        for i in inputs {
            inputs[0].same_size(*i, label)?;
            self.input(*i, label)?;
        }
        let dst = self.output::<Complex>(w, h)?;
        let pipeline = self.gpu.pipeline(kernel, &Spec::plain())?;
        let uniform = self.uniform(params);
        let mut bindings = vec![uniform.buffer().as_entire_buffer_binding()];
        bindings.extend(inputs.iter().map(|i| i.binding()));
        bindings.push(dst.binding());
        let bind_group = self.bind_group(&pipeline, &bindings);
        self.run(label, &[(pipeline, bind_group, groups)]);
        Ok(dst)
    }

    /// Pointwise product of two spectra of the same size; with `conjugate`, `a * conj(b)`.
    pub fn spectrum_mul(
        &mut self,
        a: &GpuImage<Complex>,
        b: &GpuImage<Complex>,
        conjugate: bool,
    ) -> Result<GpuImage<Complex>> {
        let (w, h) = (a.width(), a.height());
        let params = [w * h, u32::from(conjugate), w, 0];
        self.elementwise(
            "spectrum_mul",
            Kernel::FftSpectrumMul,
            bytemuck::cast_slice(&params),
            &[a, b],
            [w.div_ceil(256), h, 1],
        )
    }

    fn spectrum_mask(
        &mut self,
        label: &str,
        width: u32,
        a: &GpuImage<Complex>,
        b: &GpuImage<Complex>,
        ma: Mask,
        mb: Mask,
    ) -> Result<GpuImage<Complex>> {
        let (half, h) = (a.width(), a.height());
        let params: [u32; 8] = [
            width,
            h,
            half,
            ma.0,
            mb.0,
            ma.1.to_bits(),
            mb.1.to_bits(),
            0,
        ];
        self.elementwise(
            label,
            Kernel::FftSpectrumMask,
            bytemuck::cast_slice(&params),
            &[a, b],
            [half.div_ceil(16), h.div_ceil(16), 1],
        )
    }

    /// A viewable image of the half spectrum of a `width`-wide image ([`Recorder::rfft2`]'s
    /// output), centred as `numpy.fft.fftshift` puts it.
    pub fn spectrum_view(
        &mut self,
        spectrum: &GpuImage<Complex>,
        width: u32,
        view: SpectrumView,
    ) -> Result<GpuImage<Gray>> {
        let (half, h) = (spectrum.width(), spectrum.height());
        if width == 0 || width / 2 + 1 != half {
            return Err(Error::param(
                "width",
                format!(
                    "a half spectrum of {half} columns does not belong to a {width}-wide image"
                ),
            ));
        }
        self.input(spectrum, "spectrum_view")?;
        let dst = self.output::<Gray>(width, h)?;
        let mode = match view {
            SpectrumView::LogMagnitude => 0u32,
            SpectrumView::Phase => 1,
            SpectrumView::Magnitude => 2,
        };
        let pipeline = self.gpu.pipeline(Kernel::FftSpectrumView, &Spec::plain())?;
        let uniform = self.uniform(bytemuck::cast_slice(&[width, h, half, mode]));
        let bind_group = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                spectrum.binding(),
                dst.binding(),
            ],
        );
        self.run(
            "spectrum_view",
            &[(
                pipeline,
                bind_group,
                [width.div_ceil(16), h.div_ceil(16), 1],
            )],
        );
        Ok(dst)
    }

    /// The centred log-magnitude spectrum `log(1 + |fftshift(fft2(src))|)`.
    pub fn log_spectrum(&mut self, src: &GpuImage<Gray>) -> Result<GpuImage<Gray>> {
        let s = self.rfft2(src)?;
        self.spectrum_view(&s, src.width(), SpectrumView::LogMagnitude)
    }

    /// The centred phase spectrum `angle(fftshift(fft2(src)))`, radians.
    pub fn phase_spectrum(&mut self, src: &GpuImage<Gray>) -> Result<GpuImage<Gray>> {
        let s = self.rfft2(src)?;
        self.spectrum_view(&s, src.width(), SpectrumView::Phase)
    }

    /// Copies `src` into a `dst_w` x `dst_h` canvas at offset (ox, oy), extending it by the
    /// border mode up to (bx, by) pixels outside, zero beyond.
    fn fft_pad(
        &mut self,
        src: &GpuImage<Gray>,
        dst_w: u32,
        dst_h: u32,
        offset: (i32, i32),
        reach: (i32, i32),
        border: Border,
    ) -> Result<GpuImage<Gray>> {
        self.fft_pad_biased(src, (dst_w, dst_h, dst_h), offset, reach, border, 0.0)
    }

    /// The half spectrum of `k` zero-padded to `fw x fh` at the origin (a kernel's or a
    /// template's, for a product with an image's spectrum): only the rows that hold `k`, in
    /// whole pairs, are padded and go through the row transforms, the rest of the canvas being
    /// zero (the row transforms of a 64-row template padded to 1080 rows, a sixteenth).
    pub(crate) fn padded_spectrum(
        &mut self,
        k: &GpuImage<Gray>,
        (fw, fh): (u32, u32),
    ) -> Result<GpuImage<Complex>> {
        let rows = k.height().next_multiple_of(2).min(fh);
        let pad = self.fft_pad_biased(
            k,
            (fw, fh, rows),
            (0, 0),
            (0, 0),
            Border::Constant(0.0),
            0.0,
        )?;
        self.rfft2_top(&pad, rows)
    }

    /// [`Recorder::fft_pad`] with `bias` subtracted from the image's pixels, writing the first
    /// `rows` rows of the `dst_w x dst_h` canvas only (the others are left as the pool gave
    /// them).
    pub(crate) fn fft_pad_biased(
        &mut self,
        src: &GpuImage<Gray>,
        (dst_w, dst_h, rows): (u32, u32, u32),
        offset: (i32, i32),
        reach: (i32, i32),
        border: Border,
        bias: f32,
    ) -> Result<GpuImage<Gray>> {
        let rows = rows.min(dst_h);
        self.input(src, "fft_pad")?;
        let dst = self.output::<Gray>(dst_w, dst_h)?;
        let pipeline = self.gpu.pipeline(Kernel::FftPad, &Spec::plain())?;
        let params: [u32; 12] = [
            src.width(),
            src.height(),
            dst_w,
            rows,
            offset.0 as u32,
            offset.1 as u32,
            reach.0 as u32,
            reach.1 as u32,
            border.code(),
            border.value()[0].to_bits(),
            bias.to_bits(),
            0,
        ];
        let uniform = self.uniform(bytemuck::cast_slice(&params));
        let bind_group = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                src.binding(),
                dst.binding(),
            ],
        );
        self.run(
            "fft_pad",
            &[(
                pipeline,
                bind_group,
                [dst_w.div_ceil(16), rows.div_ceil(16), 1],
            )],
        );
        Ok(dst)
    }

    /// 2D correlation with `kernel` through the FFT, equal to
    /// `cv2.filter2D(src, -1, kernel, borderType=border)` (and to [`Recorder::filter2d`]):
    /// the image is extended by the border mode by the kernel's radius, zero-padded to a fast
    /// transform size so that nothing wraps around, multiplied by the kernel's spectrum, and
    /// cropped. Any odd kernel size up to [`super::MAX_FFT_KERNEL`].
    pub fn fft_convolve(
        &mut self,
        src: &GpuImage<Gray>,
        kernel: &Kernel2d,
        border: Border,
    ) -> Result<GpuImage<Gray>> {
        let (w, h) = (src.width(), src.height());
        let (kw, kh) = (kernel.width(), kernel.height());
        let (rx, ry) = (kw / 2, kh / 2);
        let (fw, fh) = (fast_length(w + kw - 1), fast_length(h + kh - 1));
        let k = GpuImage::<Gray>::from_slice(self.gpu, kw, kh, kernel.weights())?;
        self.keep(&k.lease);
        let padded = self.fft_pad(
            src,
            fw,
            fh,
            (rx as i32, ry as i32),
            (rx as i32, ry as i32),
            border,
        )?;
        let fs = self.rfft2(&padded)?;
        let fk = self.padded_spectrum(&k, (fw, fh))?;
        // Correlation, as filter2D: the kernel's spectrum conjugated.
        let prod = self.spectrum_mul(&fs, &fk, true)?;
        let full = self.irfft2(&prod, fw)?;
        self.fft_pad(&full, w, h, (0, 0), (0, 0), Border::Constant(0.0))
    }

    /// 2D correlation as `cv2.filter2D`, in the spatial domain for small kernels (up to
    /// [`SPATIAL_MAX_TAPS`] taps, sides up to 31) and through the FFT for larger ones; both
    /// give the same result within float rounding.
    pub fn convolve(
        &mut self,
        src: &GpuImage<Gray>,
        kernel: &Kernel2d,
        border: Border,
    ) -> Result<GpuImage<Gray>> {
        let spatial = kernel.width() <= MAX_KERNEL
            && kernel.height() <= MAX_KERNEL
            && kernel.width() * kernel.height() <= SPATIAL_MAX_TAPS;
        if spatial {
            self.filter2d(src, kernel, border)
        } else {
            self.fft_convolve(src, kernel, border)
        }
    }

    /// A Gaussian low-pass or high-pass filter in the frequency domain (circular: the image is
    /// treated as periodic). `Pass::Low` is a Gaussian blur of `sigma` pixels with a wrap
    /// border; `Pass::High` is the image minus that blur.
    pub fn fft_gaussian(
        &mut self,
        src: &GpuImage<Gray>,
        sigma: f64,
        pass: Pass,
    ) -> Result<GpuImage<Gray>> {
        check_sigma("sigma", sigma)?;
        let s = self.rfft2(src)?;
        let f = self.spectrum_mask(
            "fft_gaussian",
            src.width(),
            &s,
            &s,
            Mask::new(pass, sigma),
            MASK_OFF,
        )?;
        self.irfft2(&f, src.width())
    }

    /// A hybrid image (Oliva, Torralba and Schyns, 2006): `a` low-passed with a Gaussian of
    /// `low_sigma` pixels plus `b` high-passed with one of `high_sigma`, summed in the
    /// frequency domain. Up close `b`'s detail dominates; from afar, `a`.
    pub fn hybrid_image(
        &mut self,
        a: &GpuImage<Gray>,
        b: &GpuImage<Gray>,
        low_sigma: f64,
        high_sigma: f64,
    ) -> Result<GpuImage<Gray>> {
        check_sigma("low sigma", low_sigma)?;
        check_sigma("high sigma", high_sigma)?;
        a.same_size(b, "hybrid image (the two images must have the same size)")?;
        let fa = self.rfft2(a)?;
        let fb = self.rfft2(b)?;
        let f = self.spectrum_mask(
            "hybrid",
            a.width(),
            &fa,
            &fb,
            Mask::new(Pass::Low, low_sigma),
            Mask::new(Pass::High, high_sigma),
        )?;
        self.irfft2(&f, a.width())
    }

    /// The image with the phase of `phase_of` and the magnitude of `magnitude_of`'s spectrum:
    /// `irfft2(|F_b| exp(i arg F_a))`. It looks like `phase_of`: the phase carries the
    /// structure (Oppenheim and Lim, 1981).
    pub fn swap_phase(
        &mut self,
        phase_of: &GpuImage<Gray>,
        magnitude_of: &GpuImage<Gray>,
    ) -> Result<GpuImage<Gray>> {
        phase_of.same_size(
            magnitude_of,
            "phase swap (the two images must have the same size)",
        )?;
        let fa = self.rfft2(phase_of)?;
        let fb = self.rfft2(magnitude_of)?;
        let (half, h) = (fa.width(), fa.height());
        let params = [half * h, half, 0, 0];
        let f = self.elementwise(
            "phase_swap",
            Kernel::FftPhaseSwap,
            bytemuck::cast_slice(&params),
            &[&fa, &fb],
            [half.div_ceil(256), h, 1],
        )?;
        self.irfft2(&f, phase_of.width())
    }
}
