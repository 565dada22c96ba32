//! The frequency-domain commands: `fft`, `fftconv`, `hybrid`, `swap-phase` (and `conv` with
//! kernels too large for the spatial filter). They work on float planes: grey images have
//! one, colour images three (R, G, B, each filtered alone; alpha is carried over).

use std::path::Path;

use gpucv::fft::SpectrumView;
use gpucv::io::{self, Depth, HostImage};
use gpucv::{Border, Error, Gpu, GpuImage, Gray, Kernel2d, Luma, Recorder, Result};

/// An image as separate float planes.
pub struct Planes {
    pub width: u32,
    pub height: u32,
    pub planes: Vec<Vec<f32>>,
    pub alpha: Option<Vec<f32>>,
    /// The precision the samples came with; outputs are written at it where the format can.
    pub depth: Depth,
}

impl Planes {
    pub fn read(path: &Path) -> Result<Planes> {
        let (img, depth) = io::read_image_with_depth(path)?;
        Ok(match img {
            HostImage::Gray {
                width,
                height,
                data,
            } => Planes {
                width,
                height,
                planes: vec![data],
                alpha: None,
                depth,
            },
            HostImage::Rgba {
                width,
                height,
                data,
            } => Planes {
                width,
                height,
                planes: (0..3)
                    .map(|c| data.iter().map(|p| p[c]).collect())
                    .collect(),
                alpha: Some(data.iter().map(|p| p[3]).collect()),
                depth,
            },
        })
    }

    /// Rec. 601 grey of a colour image, as cv2.cvtColor(COLOR_RGB2GRAY) on the file's own
    /// samples (OpenCV's fixed-point integers for 8-bit files); the plane itself of a grey one.
    pub fn luma(&self) -> Vec<f32> {
        match self.planes.as_slice() {
            [r, g, b] => r
                .iter()
                .zip(g)
                .zip(b)
                .map(|((&r, &g), &b)| match self.depth {
                    Depth::U8 => f32::from(Luma::Rec601.gray8(r as u8, g as u8, b as u8)),
                    _ => Luma::Rec601.gray_f32(r, g, b),
                })
                .collect(),
            p => p[0].clone(),
        }
    }

    /// Three planes, repeating a grey one, for mixing with a colour image.
    pub fn as_colour(&self) -> Vec<Vec<f32>> {
        if self.planes.len() == 3 {
            self.planes.clone()
        } else {
            vec![self.planes[0].clone(); 3]
        }
    }

    pub fn same_size(&self, other: &Planes, what: &str) -> Result<()> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(Error::SizeMismatch(format!(
                "{what} needs two images of the same size, got {}x{} and {}x{}",
                self.width, self.height, other.width, other.height
            )));
        }
        Ok(())
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        let img = match self.planes.as_slice() {
            [g] => HostImage::Gray {
                width: self.width,
                height: self.height,
                data: g.clone(),
            },
            [r, g, b] => HostImage::Rgba {
                width: self.width,
                height: self.height,
                data: (0..r.len())
                    .map(|i| {
                        let a = self.alpha.as_ref().map_or(255.0, |a| a[i]);
                        [r[i], g[i], b[i], a]
                    })
                    .collect(),
            },
            _ => unreachable!("one or three planes"),
        };
        io::write_image_as(path, &img, self.depth)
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

pub fn is_pfm(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// `gpucv fft`: the centred log(1 + |F|) spectrum, and optionally the phase.
pub fn spectrum(input: &Path, output: &Path, phase: Option<&Path>) -> Result<()> {
    super::check_output(input, output)?;
    if let Some(p) = phase {
        super::check_output(input, p)?;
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
    super::check_output(input, output)?;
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
pub fn gaussian_2d(sigma: f64) -> Result<Kernel2d> {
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
    super::check_output(a, output)?;
    super::check_output(b, output)?;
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
pub fn hybrid(a: &Path, b: &Path, output: &Path, low: f64, high: f64) -> Result<()> {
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
pub fn swap_phase(a: &Path, b: &Path, output: &Path) -> Result<()> {
    two_images(a, b, output, "a phase swap", |rec, x, y| {
        rec.swap_phase(x, y)
    })
}
