//! Fast Fourier transforms on the GPU, and filtering in the frequency domain.
//!
//! * [`Recorder::fft_rows`], [`Recorder::fft_cols`]: batched 1D complex transforms.
//! * [`Recorder::fft2`]: 2D complex transform; [`Recorder::rfft2`] / [`Recorder::irfft2`]:
//!   real input and its half spectrum (`width / 2 + 1` columns), as `numpy.fft.rfft2`.
//! * Every length from 1 up works without padding: lengths whose prime factors are 2, 3, 5
//!   and 7 use mixed-radix stages, others Bluestein's chirp-z algorithm. Transforms that fit
//!   one workgroup's memory (4,096 complex values on lavapipe) run in one pass over memory per
//!   axis, longer ones in two or three ([`plan`] says how).
//!
//! **Scaling** is numpy's: the forward transform is unnormalised, the inverse divides by the
//! number of values (`ifft(fft(x)) == x`). The forward transform uses `exp(-2 pi i k n / N)`.
//! Element `(x, y)` of a spectrum is frequency `(x, y)`, zero frequency at `(0, 0)`; see
//! [`Recorder::spectrum_view`] for the centred (fftshift) display.

pub mod filtering;
mod pass;
pub mod plan;

use crate::error::{Error, Result};
use crate::image::{Complex, GpuImage, Gray, Pixel};
use crate::recording::Recorder;

use pass::{AxisJob, Mode, Side};

pub use filtering::{fast_length, Pass, SpectrumView, SPATIAL_MAX_TAPS};

/// Largest kernel side of the FFT convolution, in taps.
pub const MAX_FFT_KERNEL: u32 = 1025;

/// Direction of a transform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// `X[k] = sum_n x[n] exp(-2 pi i k n / N)`, unnormalised.
    Forward,
    /// `x[n] = (1 / N) sum_k X[k] exp(2 pi i k n / N)`.
    Inverse,
}

fn side<P: Pixel>(img: &GpuImage<P>, st: u32, sn: u32, mode: Mode) -> Side<'_> {
    Side {
        buffer: img.buffer(),
        bytes: img.byte_len(),
        off: 0,
        st,
        sn,
        mode,
    }
}

fn scale(dir: Direction, n: u32) -> f32 {
    match dir {
        Direction::Forward => 1.0,
        Direction::Inverse => (1.0 / f64::from(n)) as f32,
    }
}

impl Recorder<'_> {
    /// 1D transform of every row: `height` transforms of length `width`.
    pub fn fft_rows(
        &mut self,
        src: &GpuImage<Complex>,
        dir: Direction,
    ) -> Result<GpuImage<Complex>> {
        self.input(src, "fft_rows")?;
        let (w, h) = (src.width(), src.height());
        let dst = self.output::<Complex>(w, h)?;
        let plan = self.gpu.fft_plan(w)?;
        self.fft_axis(
            "fft_rows",
            &plan,
            &AxisJob {
                src: side(src, w, 1, Mode::Complex),
                dst: side(&dst, w, 1, Mode::Complex),
                batch: h,
                dir,
                scale: scale(dir, w),
                pair_rows: 0,
                pair_width: 0,
            },
        )?;
        Ok(dst)
    }

    /// 1D transform of every column: `width` transforms of length `height`.
    pub fn fft_cols(
        &mut self,
        src: &GpuImage<Complex>,
        dir: Direction,
    ) -> Result<GpuImage<Complex>> {
        self.input(src, "fft_cols")?;
        let (w, h) = (src.width(), src.height());
        let dst = self.output::<Complex>(w, h)?;
        let plan = self.gpu.fft_plan(h)?;
        self.fft_axis(
            "fft_cols",
            &plan,
            &AxisJob {
                src: side(src, 1, w, Mode::Complex),
                dst: side(&dst, 1, w, Mode::Complex),
                batch: w,
                dir,
                scale: scale(dir, h),
                pair_rows: 0,
                pair_width: 0,
            },
        )?;
        Ok(dst)
    }

    /// 2D complex transform (rows, then columns), as `numpy.fft.fft2` / `ifft2`.
    pub fn fft2(&mut self, src: &GpuImage<Complex>, dir: Direction) -> Result<GpuImage<Complex>> {
        let rows = self.fft_rows(src, dir)?;
        self.fft_cols(&rows, dir)
    }

    /// 2D forward transform of a real image, the full spectrum (as `numpy.fft.fft2` of a real
    /// array). [`Recorder::rfft2`] computes the half that carries all information, faster.
    pub fn fft2_real(&mut self, src: &GpuImage<Gray>) -> Result<GpuImage<Complex>> {
        self.input(src, "fft2_real")?;
        let (w, h) = (src.width(), src.height());
        let rows_out = self.output::<Complex>(w, h)?;
        let plan = self.gpu.fft_plan(w)?;
        self.fft_axis(
            "fft2_real_rows",
            &plan,
            &AxisJob {
                src: side(src, w, 1, Mode::Real),
                dst: side(&rows_out, w, 1, Mode::Complex),
                batch: h,
                dir: Direction::Forward,
                scale: 1.0,
                pair_rows: 0,
                pair_width: 0,
            },
        )?;
        self.fft_cols(&rows_out, Direction::Forward)
    }

    /// 2D transform of a real image: the half spectrum, `height` rows of `width / 2 + 1`
    /// frequencies, as `numpy.fft.rfft2` (the other half is its conjugate mirror).
    pub fn rfft2(&mut self, src: &GpuImage<Gray>) -> Result<GpuImage<Complex>> {
        self.input(src, "rfft2")?;
        self.rfft2_top(src, src.height())
    }

    /// [`Recorder::rfft2`] of an image whose rows from `rows` down are zero (whatever `src`
    /// holds there): the row transforms run over the first `rows` only.
    pub(crate) fn rfft2_top(
        &mut self,
        src: &GpuImage<Gray>,
        rows: u32,
    ) -> Result<GpuImage<Complex>> {
        let (w, h) = (src.width(), src.height());
        let half = w / 2 + 1;
        // Rows 2t and 2t + 1 go through one complex transform as real and imaginary parts;
        // the column pass separates their spectra as it reads them.
        let packed = self.output::<Complex>(w, h.div_ceil(2))?;
        let pairs = rows.min(h).div_ceil(2);
        if pairs < h.div_ceil(2) {
            // The pairs of zero rows transform to zero.
            let offset = u64::from(pairs) * u64::from(w) * u64::from(Complex::BYTES);
            self.encoder().clear_buffer(packed.buffer(), offset, None);
        }
        let dst = self.output::<Complex>(half, h)?;
        let rows = self.gpu.fft_plan(w)?;
        let cols = self.gpu.fft_plan(h)?;
        self.fft_axis(
            "rfft2_rows",
            &rows,
            &AxisJob {
                src: side(src, w, 1, Mode::RealPair),
                dst: side(&packed, w, 1, Mode::Complex),
                batch: pairs,
                dir: Direction::Forward,
                scale: 1.0,
                pair_rows: h,
                pair_width: w,
            },
        )?;
        self.fft_axis(
            "rfft2_cols",
            &cols,
            &AxisJob {
                src: side(&packed, w, 1, Mode::SplitPair),
                dst: side(&dst, 1, half, Mode::Complex),
                batch: half,
                dir: Direction::Forward,
                scale: 1.0,
                pair_rows: h,
                pair_width: w,
            },
        )?;
        Ok(dst)
    }

    /// Inverse of [`Recorder::rfft2`]: a real `width` x `height` image from its half spectrum
    /// (`width / 2 + 1` columns), as `numpy.fft.irfft2(s, (height, width))`.
    pub fn irfft2(&mut self, spectrum: &GpuImage<Complex>, width: u32) -> Result<GpuImage<Gray>> {
        self.input(spectrum, "irfft2")?;
        let (half, h) = (spectrum.width(), spectrum.height());
        if width == 0 || width / 2 + 1 != half {
            return Err(Error::param(
                "width",
                format!(
                    "a half spectrum of {half} columns belongs to an image {} or {} wide, not {width}",
                    2 * (half.max(1) - 1),
                    2 * half.max(1) - 1
                ),
            ));
        }
        let cols_out = self.output::<Complex>(half, h)?;
        let dst = self.output::<Gray>(width, h)?;
        let cols = self.gpu.fft_plan(h)?;
        let rows = self.gpu.fft_plan(width)?;
        self.fft_axis(
            "irfft2_cols",
            &cols,
            &AxisJob {
                src: side(spectrum, 1, half, Mode::Complex),
                dst: side(&cols_out, 1, half, Mode::Complex),
                batch: half,
                dir: Direction::Inverse,
                scale: scale(Direction::Inverse, h),
                pair_rows: h,
                pair_width: width,
            },
        )?;
        self.fft_axis(
            "irfft2_rows",
            &rows,
            &AxisJob {
                src: side(&cols_out, half, 1, Mode::MergePair),
                dst: side(&dst, width, 1, Mode::RealPair),
                batch: h.div_ceil(2),
                dir: Direction::Inverse,
                scale: scale(Direction::Inverse, width),
                pair_rows: h,
                pair_width: width,
            },
        )?;
        Ok(dst)
    }
}

/// Number of passes over memory gpucv's plan for length `n` makes on `gpu`, and the inner
/// transform length (n itself, or Bluestein's padded length).
pub fn plan_summary(gpu: &crate::Gpu, n: u32) -> Result<(usize, u32)> {
    let p = gpu.fft_plan(n)?;
    Ok((p.passes(), p.m))
}

/// Every specialisation of the FFT kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(crate::kernels::Kernel, crate::kernels::Spec)> {
    use crate::kernels::{Kernel, Spec};
    let mut specs: Vec<(Kernel, Spec)> = plan::validation_specs()
        .into_iter()
        .map(|s| (Kernel::FftAxisPass, s))
        .collect();
    specs.extend(
        [
            Kernel::FftPad,
            Kernel::FftSpectrumMul,
            Kernel::FftSpectrumMask,
            Kernel::FftSpectrumView,
            Kernel::FftPhaseSwap,
        ]
        .map(|k| (k, Spec::plain())),
    );
    specs
}
