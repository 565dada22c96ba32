//! The per-pixel filters: `blur`, `conv`, `box`, `median`, `bilateral`, `sobel` and `gray`, and
//! the machinery they share with `resize`, `warp` and `undistort`: an `Op` recorded on grey
//! images or on each channel of colour ones by `run_filter`, in one submission.

use std::path::PathBuf;

use clap::Args;
use gpucv::io::{self, Depth, HostImage};
use gpucv::{
    Border, Error, FloatPixel, Gpu, GpuImage, Gray, Kernel2d, Luma, Recorder, Result, Rgba, Rgba8,
};

use crate::args::Io;
use crate::files::{check_output, is_pfm, parse_kernel, read_kernel};
use crate::{frequency, geometry};

#[derive(Args)]
pub struct BlurArgs {
    #[command(flatten)]
    io: Io,
    /// Standard deviation in pixels (> 0 unless --ksize is given).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    sigma: f32,
    /// Odd kernel side up to 31; 0 derives it from sigma (round(8 sigma + 1) | 1).
    #[arg(long, default_value_t = 0)]
    ksize: u32,
}

impl BlurArgs {
    pub fn run(self) -> Result<()> {
        run_filter(
            &self.io,
            &Op::Blur {
                ksize: self.ksize,
                sigma: self.sigma,
                border: self.io.border,
            },
        )
    }
}

#[derive(Args)]
pub struct ConvArgs {
    #[command(flatten)]
    io: Io,
    /// Kernel file: one row per line, numbers separated by spaces or commas.
    #[arg(long, conflicts_with = "weights")]
    kernel: Option<PathBuf>,
    /// Inline kernel: rows separated by ';', numbers by ',' (e.g. "0,-1,0;-1,5,-1;0,-1,0").
    #[arg(long, allow_hyphen_values = true)]
    weights: Option<String>,
}

impl ConvArgs {
    /// Small kernels run as a spatial filter, larger ones through the FFT.
    pub fn run(self) -> Result<()> {
        let kernel = match (&self.kernel, &self.weights) {
            (Some(path), None) => read_kernel(path)?,
            (None, Some(w)) => parse_kernel(w, ';')?,
            _ => {
                return Err(Error::InvalidParameter {
                    name: "kernel",
                    message: "give --kernel FILE or --weights ROWS".into(),
                })
            }
        };
        let spatial = kernel.width() <= gpucv::filter::MAX_KERNEL
            && kernel.height() <= gpucv::filter::MAX_KERNEL
            && kernel.width() * kernel.height() <= gpucv::fft::SPATIAL_MAX_TAPS;
        let io = &self.io;
        if spatial {
            run_filter(
                io,
                &Op::Conv {
                    kernel,
                    border: io.border,
                },
            )
        } else {
            frequency::convolve(&io.input, &io.output, &kernel, io.border)
        }
    }
}

#[derive(Args)]
pub struct BoxArgs {
    #[command(flatten)]
    io: Io,
    /// Odd window width (and height unless --height).
    #[arg(long, default_value_t = 3)]
    ksize: u32,
    /// Odd window height.
    #[arg(long)]
    height: Option<u32>,
    /// Sum instead of mean.
    #[arg(long)]
    sum: bool,
}

impl BoxArgs {
    pub fn run(self) -> Result<()> {
        run_filter(
            &self.io,
            &Op::Box {
                kw: self.ksize,
                kh: self.height.unwrap_or(self.ksize),
                normalize: !self.sum,
                border: self.io.border,
            },
        )
    }
}

#[derive(Args)]
pub struct MedianArgs {
    #[command(flatten)]
    io: Io,
    /// 3 or 5.
    #[arg(long, default_value_t = 3)]
    ksize: u32,
}

impl MedianArgs {
    pub fn run(self) -> Result<()> {
        run_filter(&self.io, &Op::Median { ksize: self.ksize })
    }
}

#[derive(Args)]
pub struct BilateralArgs {
    #[command(flatten)]
    io: Io,
    /// Window diameter; <= 0 derives it from sigma-space.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    d: i32,
    /// Colour sigma on the 0..255 scale.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    sigma_color: f32,
    /// Spatial sigma in pixels.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    sigma_space: f32,
}

impl BilateralArgs {
    pub fn run(self) -> Result<()> {
        run_filter(
            &self.io,
            &Op::Bilateral {
                d: self.d,
                sigma_color: self.sigma_color,
                sigma_space: self.sigma_space,
                border: self.io.border,
            },
        )
    }
}

#[derive(Args)]
pub struct SobelArgs {
    #[command(flatten)]
    io: Io,
    /// x derivative order.
    #[arg(long, default_value_t = 1)]
    dx: u32,
    /// y derivative order.
    #[arg(long, default_value_t = 0)]
    dy: u32,
    /// Aperture: 1, 3, 5, 7, or -1 for Scharr.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    ksize: i32,
    /// Scale of the result.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    scale: f32,
    /// Write sqrt(dx^2 + dy^2) of the first derivatives instead.
    #[arg(long, conflicts_with_all = ["dx", "dy"])]
    magnitude: bool,
}

impl SobelArgs {
    pub fn run(self) -> Result<()> {
        let (ksize, scale, border) = (self.ksize, self.scale, self.io.border);
        run_filter(
            &self.io,
            &if self.magnitude {
                Op::Magnitude {
                    ksize,
                    scale,
                    border,
                }
            } else {
                Op::Sobel {
                    dx: self.dx,
                    dy: self.dy,
                    ksize,
                    scale,
                    border,
                }
            },
        )
    }
}

#[derive(Args)]
pub struct GrayArgs {
    #[command(flatten)]
    io: Io,
    /// Rec. 709 weights.
    #[arg(long)]
    rec709: bool,
}

impl GrayArgs {
    pub fn run(self) -> Result<()> {
        run_filter(
            &self.io,
            &Op::Gray {
                luma: if self.rec709 {
                    Luma::Rec709
                } else {
                    Luma::Rec601
                },
            },
        )
    }
}

/// One filter of the command line; runs on grey images or on each channel of colour ones.
pub enum Op {
    Resize {
        size: geometry::Size,
        interp: gpucv::geometry::Interp,
    },
    Warp {
        matrix: geometry::Matrix,
        size: Option<(u32, u32)>,
        inverse: bool,
        interp: gpucv::geometry::Interp,
        border: Border,
    },
    Undistort {
        camera: gpucv::geometry::Camera,
        interp: gpucv::geometry::Interp,
    },
    Blur {
        ksize: u32,
        sigma: f32,
        border: Border,
    },
    Conv {
        kernel: Kernel2d,
        border: Border,
    },
    Box {
        kw: u32,
        kh: u32,
        normalize: bool,
        border: Border,
    },
    Median {
        ksize: u32,
    },
    Bilateral {
        d: i32,
        sigma_color: f32,
        sigma_space: f32,
        border: Border,
    },
    Gray {
        luma: Luma,
    },
    Sobel {
        dx: u32,
        dy: u32,
        ksize: i32,
        scale: f32,
        border: Border,
    },
    Magnitude {
        ksize: i32,
        scale: f32,
        border: Border,
    },
}

impl Op {
    fn apply<P: FloatPixel>(
        &self,
        rec: &mut Recorder<'_>,
        img: &GpuImage<P>,
    ) -> Result<GpuImage<P>> {
        match self {
            Op::Blur {
                ksize,
                sigma,
                border,
            } => rec.gaussian_blur(img, *ksize, *sigma, *border),
            Op::Conv { kernel, border } => rec.filter2d(img, kernel, *border),
            Op::Box {
                kw,
                kh,
                normalize,
                border,
            } => rec.box_filter(img, *kw, *kh, *normalize, *border),
            Op::Median { ksize } => rec.median_blur(img, *ksize),
            Op::Bilateral {
                d,
                sigma_color,
                sigma_space,
                border,
            } => rec.bilateral_filter(img, *d, *sigma_color, *sigma_space, *border),
            Op::Sobel {
                dx,
                dy,
                ksize,
                scale,
                border,
            } => rec.sobel(img, *dx, *dy, *ksize, *scale, *border),
            Op::Resize { size, interp } => {
                let (w, h) = size.pixels(img.width(), img.height())?;
                rec.resize(img, w, h, *interp)
            }
            Op::Warp {
                matrix,
                size,
                inverse,
                interp,
                border,
            } => {
                let size = size.unwrap_or((img.width(), img.height()));
                match matrix {
                    geometry::Matrix::Affine(m) => {
                        rec.warp_affine(img, m, size, *interp, *border, *inverse)
                    }
                    geometry::Matrix::Homography(h) => {
                        rec.warp_perspective(img, h, size, *interp, *border, *inverse)
                    }
                }
            }
            Op::Undistort { camera, interp } => rec.undistort(img, camera, *interp),
            Op::Gray { .. } | Op::Magnitude { .. } => {
                unreachable!("these change the pixel type")
            }
        }
    }

    /// The luma weights, for an operation that works on the grey levels of a colour image.
    fn gray_input(&self) -> Option<Luma> {
        match self {
            Op::Gray { luma } => Some(*luma),
            Op::Magnitude { .. } => Some(Luma::Rec601),
            _ => None,
        }
    }

    fn record(&self, rec: &mut Recorder<'_>, img: Img) -> Result<Img> {
        Ok(match (self, img) {
            (Op::Gray { .. }, Img::Gray(g)) => Img::Gray(g),
            (Op::Gray { luma }, Img::Rgba(c)) => Img::Gray(rec.to_gray(&c, *luma)?),
            (
                Op::Magnitude {
                    ksize,
                    scale,
                    border,
                },
                img,
            ) => {
                let g = match img {
                    Img::Gray(g) => g,
                    Img::Rgba(c) => rec.to_gray(&c, Luma::Rec601)?,
                };
                let dx = rec.sobel(&g, 1, 0, *ksize, *scale, *border)?;
                let dy = rec.sobel(&g, 0, 1, *ksize, *scale, *border)?;
                Img::Gray(rec.gradient_magnitude(&dx, &dy, gpucv::derivative::Norm::L2)?)
            }
            (_, Img::Gray(g)) => Img::Gray(self.apply(rec, &g)?),
            (_, Img::Rgba(c)) => Img::Rgba(self.apply(rec, &c)?),
        })
    }
}

/// The image an `Op` works on: grey, or colour as four float channels.
enum Img {
    Gray(GpuImage<Gray>),
    Rgba(GpuImage<Rgba>),
}

/// Reads the input, records the filter (one submission), writes the output atomically.
pub fn run_filter(args: &Io, op: &Op) -> Result<()> {
    check_output(&args.input, &args.output)?;
    let (host, depth) = io::read_image_with_depth(&args.input)?;
    let gpu = Gpu::new()?;
    let mut rec = gpu.recorder();
    let input = match &host {
        HostImage::Gray {
            width,
            height,
            data,
        } => Img::Gray(GpuImage::<Gray>::from_slice(&gpu, *width, *height, data)?),
        // 8-bit colour travels packed (4 bytes a pixel); it is unpacked on the GPU, or turned
        // to grey there with OpenCV's fixed-point weights when the operation takes grey.
        HostImage::Rgba {
            width,
            height,
            data,
        } if depth == Depth::U8 => {
            let px: Vec<[u8; 4]> = data.iter().map(|p| p.map(|v| v as u8)).collect();
            let packed = GpuImage::<Rgba8>::from_slice(&gpu, *width, *height, &px)?;
            match op.gray_input() {
                Some(luma) => Img::Gray(rec.to_gray8(&packed, luma)?),
                None => Img::Rgba(rec.unpack_rgba8(&packed)?),
            }
        }
        HostImage::Rgba {
            width,
            height,
            data,
        } => Img::Rgba(GpuImage::<Rgba>::from_slice(&gpu, *width, *height, data)?),
    };
    let result = match op.record(&mut rec, input)? {
        Img::Gray(g) => {
            rec.submit()?;
            HostImage::Gray {
                width: g.width(),
                height: g.height(),
                data: g.download(&gpu)?,
            }
        }
        // Float and 16-bit outputs download the floats; 8-bit ones are packed on the GPU.
        Img::Rgba(c) if is_pfm(&args.output) || depth != Depth::U8 => {
            rec.submit()?;
            HostImage::Rgba {
                width: c.width(),
                height: c.height(),
                data: c.download(&gpu)?,
            }
        }
        Img::Rgba(c) => {
            let packed = rec.pack_rgba8(&c)?;
            rec.submit()?;
            HostImage::Rgba {
                width: c.width(),
                height: c.height(),
                data: packed
                    .download(&gpu)?
                    .into_iter()
                    .map(|p| p.map(f32::from))
                    .collect(),
            }
        }
    };
    io::write_image_as(&args.output, &result, depth)
}
