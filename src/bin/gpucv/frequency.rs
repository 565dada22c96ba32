//! The frequency-domain commands: `fft`, `fftconv`, `hybrid`, `swap-phase` (and `conv` with
//! kernels too large for the spatial filter). They work on float planes: grey images have
//! one, colour images three (R, G, B, each filtered alone; alpha is carried over).

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::fft::SpectrumView;
use gpucv::io::Depth;
use gpucv::{Border, Error, Gpu, GpuImage, Gray, Kernel2d, Recorder, Result};

use crate::args::Io;
use crate::files::{check_output, is_pfm, read_kernel, Planes};

#[derive(Args)]
pub struct FftArgs {
    /// Input image (colour is converted to grey with Rec. 601 weights).
    input: PathBuf,
    /// Output spectrum.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the centred phase (radians in PFM; -pi..pi stretched to 0..255 in PNG).
    #[arg(long)]
    phase: Option<PathBuf>,
}

impl FftArgs {
    pub fn run(self) -> Result<()> {
        spectrum(&self.input, &self.output, self.phase.as_deref())
    }
}

#[derive(Args)]
pub struct FftconvArgs {
    #[command(flatten)]
    io: Io,
    /// Kernel file: one row per line, numbers separated by spaces or commas.
    #[arg(long, conflicts_with = "sigma")]
    kernel: Option<PathBuf>,
    /// Gaussian standard deviation in pixels (kernel side round(8 sigma + 1) | 1).
    #[arg(long, allow_negative_numbers = true)]
    sigma: Option<f64>,
}

impl FftconvArgs {
    pub fn run(self) -> Result<()> {
        let kernel = match (&self.kernel, self.sigma) {
            (Some(path), None) => read_kernel(path)?,
            (None, Some(s)) => gaussian_2d(s)?,
            _ => {
                return Err(Error::InvalidParameter {
                    name: "kernel",
                    message: "give --kernel FILE or --sigma S".into(),
                })
            }
        };
        convolve(&self.io.input, &self.io.output, &kernel, self.io.border)
    }
}

#[derive(Args)]
pub struct HybridArgs {
    /// Image seen from afar (low frequencies).
    a: PathBuf,
    /// Image seen up close (high frequencies).
    b: PathBuf,
    /// Output image.
    #[arg(short, long)]
    output: PathBuf,
    /// Gaussian low-pass of A, in pixels.
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
    low_sigma: f64,
    /// Gaussian high-pass of B (B minus its blur), in pixels.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    high_sigma: f64,
}

impl HybridArgs {
    pub fn run(self) -> Result<()> {
        hybrid(
            &self.a,
            &self.b,
            &self.output,
            self.low_sigma,
            self.high_sigma,
        )
    }
}

#[derive(Args)]
pub struct SwapPhaseArgs {
    /// Image giving the phase (the result looks like it).
    a: PathBuf,
    /// Image giving the magnitude.
    b: PathBuf,
    /// Output image.
    #[arg(short, long)]
    output: PathBuf,
}

impl SwapPhaseArgs {
    pub fn run(self) -> Result<()> {
        swap_phase(&self.a, &self.b, &self.output)
    }
}

/// Uploads each plane, records `f` on each in one submission, downloads the results.
fn per_plane(
    gpu: &Gpu,
    width: u32,
    height: u32,
    inputs: &[Vec<Vec<f32>>],
    f: impl Fn(&mut Recorder<'_>, &[GpuImage<Gray>]) -> Result<GpuImage<Gray>>,
) -> Result<Vec<Vec<f32>>> {
    let mut rec = gpu.recorder();
    let mut outs = Vec::new();
    for c in 0..inputs[0].len() {
        let imgs = inputs
            .iter()
            .map(|planes| GpuImage::<Gray>::from_slice(gpu, width, height, &planes[c]))
            .collect::<Result<Vec<_>>>()?;
        outs.push(f(&mut rec, &imgs)?);
    }
    rec.submit()?;
    outs.iter().map(|o| o.download(gpu)).collect()
}

/// Stretches values to 0..255 (for PNG output of spectra).
fn normalised(v: &[f32], lo: Option<f32>, hi: Option<f32>) -> Vec<f32> {
    let lo = lo.unwrap_or_else(|| v.iter().copied().fold(f32::INFINITY, f32::min));
    let hi = hi.unwrap_or_else(|| v.iter().copied().fold(f32::NEG_INFINITY, f32::max));
    let scale = if hi > lo { 255.0 / (hi - lo) } else { 0.0 };
    v.iter().map(|x| (x - lo) * scale).collect()
}

/// `gpucv fft`: the centred log(1 + |F|) spectrum, and optionally the phase.
fn spectrum(input: &Path, output: &Path, phase: Option<&Path>) -> Result<()> {
    check_output(input, output)?;
    if let Some(p) = phase {
        check_output(input, p)?;
    }
    let img = Planes::read(input)?;
    let (w, h) = (img.width, img.height);
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, w, h, &img.luma())?;
    let mut rec = gpu.recorder();
    let s = rec.rfft2(&g)?;
    let log = rec.spectrum_view(&s, w, SpectrumView::LogMagnitude)?;
    let phase_img = match phase {
        Some(_) => Some(rec.spectrum_view(&s, w, SpectrumView::Phase)?),
        None => None,
    };
    rec.submit()?;
    let log = log.download(&gpu)?;
    let write = |path: &Path, data: Vec<f32>, lo: Option<f32>, hi: Option<f32>| {
        let data = if is_pfm(path) {
            data
        } else {
            normalised(&data, lo, hi)
        };
        Planes {
            width: w,
            height: h,
            planes: vec![data],
            alpha: None,
            depth: Depth::U8,
        }
        .write(path)
    };
    write(output, log, Some(0.0), None)?;
    if let (Some(p), Some(ph)) = (phase, phase_img) {
        let pi = std::f32::consts::PI;
        write(p, ph.download(&gpu)?, Some(-pi), Some(pi))?;
    }
    Ok(())
}

/// `gpucv fftconv` and large-kernel `gpucv conv`: correlation through the FFT.
pub fn convolve(input: &Path, output: &Path, kernel: &Kernel2d, border: Border) -> Result<()> {
    check_output(input, output)?;
    let img = Planes::read(input)?;
    let gpu = Gpu::new()?;
    let planes = per_plane(
        &gpu,
        img.width,
        img.height,
        std::slice::from_ref(&img.planes),
        |rec, i| rec.fft_convolve(&i[0], kernel, border),
    )?;
    Planes { planes, ..img }.write(output)
}

/// The Gaussian kernel of `sigma` (size round(8 sigma + 1) | 1, as OpenCV) as a 2D kernel.
fn gaussian_2d(sigma: f64) -> Result<Kernel2d> {
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(Error::InvalidParameter {
            name: "--sigma",
            message: format!("sigma must be a positive number of pixels, got {sigma}"),
        });
    }
    let k = gpucv::filter::gaussian_ksize(sigma);
    if k > gpucv::fft::MAX_FFT_KERNEL {
        return Err(Error::InvalidParameter {
            name: "--sigma",
            message: format!(
                "a sigma of {sigma} needs a {k}-tap kernel; the FFT convolution takes up to {}",
                gpucv::fft::MAX_FFT_KERNEL
            ),
        });
    }
    let g = gpucv::filter::gaussian_kernel(k, sigma);
    let w: Vec<f32> = g
        .iter()
        .flat_map(|a| g.iter().map(move |b| a * b))
        .collect();
    Kernel2d::new(k, k, w)
}

/// Runs `f` on each plane of two images of the same size (both as colour if either is) and
/// writes the result: the body of `hybrid` and `swap-phase`.
fn two_images(
    a: &Path,
    b: &Path,
    output: &Path,
    what: &str,
    f: impl Fn(&mut Recorder<'_>, &GpuImage<Gray>, &GpuImage<Gray>) -> Result<GpuImage<Gray>>,
) -> Result<()> {
    check_output(a, output)?;
    check_output(b, output)?;
    let (ia, ib) = (Planes::read(a)?, Planes::read(b)?);
    ia.same_size(&ib, what)?;
    let (pa, pb) = if ia.planes.len() == ib.planes.len() {
        (ia.planes.clone(), ib.planes.clone())
    } else {
        (ia.as_colour(), ib.as_colour())
    };
    let gpu = Gpu::new()?;
    let planes = per_plane(&gpu, ia.width, ia.height, &[pa, pb], |rec, i| {
        f(rec, &i[0], &i[1])
    })?;
    Planes {
        width: ia.width,
        height: ia.height,
        planes,
        alpha: None,
        depth: Depth::U8,
    }
    .write(output)
}

/// `gpucv hybrid`: low-passed A plus high-passed B.
fn hybrid(a: &Path, b: &Path, output: &Path, low: f64, high: f64) -> Result<()> {
    for (name, s) in [("--low-sigma", low), ("--high-sigma", high)] {
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::InvalidParameter {
                name,
                message: format!("sigma must be a positive number of pixels, got {s}"),
            });
        }
    }
    two_images(a, b, output, "a hybrid image", |rec, x, y| {
        rec.hybrid_image(x, y, low, high)
    })
}

/// `gpucv swap-phase`: the phase of A with the magnitude of B.
fn swap_phase(a: &Path, b: &Path, output: &Path) -> Result<()> {
    two_images(a, b, output, "a phase swap", |rec, x, y| {
        rec.swap_phase(x, y)
    })
}
