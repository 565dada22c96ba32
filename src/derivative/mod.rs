//! Image derivatives with OpenCV's kernels: Sobel (`cv2.Sobel`, `cv2.getDerivKernels`),
//! Scharr, Laplacian, Laplacian of Gaussian, derivative of Gaussian, and the gradient's
//! magnitude and orientation. Derivatives run through the fused separable filter, so they take
//! the same borders (default reflect-101, as OpenCV) and work on grey and RGBA images.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::filter::{gaussian_kernel, gaussian_ksize, Kernel2d, MAX_KERNEL};
use crate::image::{FloatPixel, GpuImage, Gray};
use crate::kernels::{Kernel, Spec};
use crate::recording::Recorder;

/// `ksize` of [`Recorder::sobel`] that selects the Scharr kernel (OpenCV's `FILTER_SCHARR`).
pub const SCHARR: i32 = -1;

/// Taps of OpenCV's 1D Sobel kernel of derivative `order` and length `ksize` (odd): the
/// binomial smoothing kernel differenced `order` times. Correlation order (as filter2D).
fn sobel_1d(order: u32, ksize: u32) -> Vec<f32> {
    let mut k = vec![1.0f64];
    for _ in 0..ksize - order - 1 {
        k = convolve(&k, &[1.0, 1.0]);
    }
    for _ in 0..order {
        k = convolve(&k, &[-1.0, 1.0]);
    }
    k.into_iter().map(|v| v as f32).collect()
}

fn convolve(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// The separable kernels `(kx, ky)` of `cv2.getDerivKernels(dx, dy, ksize)`: `ksize` 1, 3, 5
/// or 7 (Sobel; 1 means no smoothing, and a 3-tap derivative where one is asked), or
/// [`SCHARR`] (3x3 Scharr, `dx + dy == 1`).
pub fn deriv_kernels(dx: u32, dy: u32, ksize: i32) -> Result<(Vec<f32>, Vec<f32>)> {
    if dx + dy == 0 {
        return Err(Error::param(
            "derivative order",
            "at least one of dx and dy must be positive",
        ));
    }
    if ksize == SCHARR {
        if dx + dy != 1 {
            return Err(Error::param(
                "derivative order",
                format!("the Scharr kernel takes dx + dy == 1, got dx {dx}, dy {dy}"),
            ));
        }
        let scharr = |order: u32| -> Vec<f32> {
            if order == 0 {
                vec![3.0, 10.0, 3.0]
            } else {
                vec![-1.0, 0.0, 1.0]
            }
        };
        return Ok((scharr(dx), scharr(dy)));
    }
    if ![1, 3, 5, 7].contains(&ksize) {
        return Err(Error::param(
            "ksize",
            format!("the Sobel aperture must be 1, 3, 5 or 7 (or -1 for Scharr), got {ksize}"),
        ));
    }
    let axis = |order: u32| -> Result<Vec<f32>> {
        let k = if ksize == 1 && order > 0 {
            3
        } else {
            ksize as u32
        };
        if order >= k {
            return Err(Error::param(
                "derivative order",
                format!(
                    "an aperture of {ksize} allows derivatives up to order {}, got {order}",
                    k - 1
                ),
            ));
        }
        Ok(sobel_1d(order, k))
    };
    Ok((axis(dx)?, axis(dy)?))
}

/// Norm of [`Recorder::gradient_magnitude`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Norm {
    /// `|dx| + |dy|`.
    L1,
    /// `sqrt(dx^2 + dy^2)`.
    L2,
}

impl Recorder<'_> {
    /// `cv2.Sobel(src, cv2.CV_32F, dx, dy, ksize, scale, borderType=border)`; `ksize` 1, 3, 5,
    /// 7 or [`SCHARR`].
    pub fn sobel<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        dx: u32,
        dy: u32,
        ksize: i32,
        scale: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        let (kx, ky) = deriv_kernels(dx, dy, ksize)?;
        let kx: Vec<f32> = kx.iter().map(|v| v * scale).collect();
        self.separable("sobel", src, &kx, &ky, border)
    }

    /// `cv2.Scharr(src, cv2.CV_32F, dx, dy, scale, borderType=border)`, `dx + dy == 1`.
    pub fn scharr<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        dx: u32,
        dy: u32,
        scale: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        self.sobel(src, dx, dy, SCHARR, scale, border)
    }

    /// `cv2.Laplacian(src, cv2.CV_32F, ksize=ksize, scale=scale, borderType=border)`: `ksize`
    /// 1 uses the 3x3 kernel `[0 1 0; 1 -4 1; 0 1 0]`, 3 uses `[2 0 2; 0 -8 0; 2 0 2]`, 5 and
    /// 7 the sum of the second Sobel derivatives in x and y.
    pub fn laplacian<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        ksize: u32,
        scale: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        let k = match ksize {
            1 => vec![0.0, 1.0, 0.0, 1.0, -4.0, 1.0, 0.0, 1.0, 0.0],
            3 => vec![2.0, 0.0, 2.0, 0.0, -8.0, 0.0, 2.0, 0.0, 2.0],
            5 | 7 => {
                let (d2, s) = (sobel_1d(2, ksize), sobel_1d(0, ksize));
                let n = ksize as usize;
                (0..n * n)
                    .map(|i| d2[i % n] * s[i / n] + s[i % n] * d2[i / n])
                    .collect()
            }
            _ => {
                return Err(Error::param(
                    "ksize",
                    format!("the Laplacian aperture must be 1, 3, 5 or 7, got {ksize}"),
                ))
            }
        };
        let side = if ksize == 1 { 3 } else { ksize };
        let k: Vec<f32> = k.iter().map(|v| v * scale).collect();
        self.filter2d(src, &Kernel2d::new(side, side, k)?, border)
    }

    /// Laplacian of Gaussian: a Gaussian blur of `sigma` pixels (kernel side
    /// `round(8 sigma + 1) | 1`, as OpenCV), then the 3x3 Laplacian (`ksize` 1), as
    /// `cv2.Laplacian(cv2.GaussianBlur(src, (0, 0), sigma), cv2.CV_32F)`.
    pub fn laplacian_of_gaussian<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        sigma: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        let blurred = self.gaussian_blur(src, 0, sigma, border)?;
        self.laplacian(&blurred, 1, 1.0, border)
    }

    /// Derivative of Gaussian: the image convolved with the `dx`-th x derivative and the
    /// `dy`-th y derivative (orders 0 to 2) of a sampled Gaussian of `sigma` pixels (side
    /// `round(8 sigma + 1) | 1`, at most 31 taps). First-order taps are scaled so that the
    /// derivative of a linear ramp of slope 1 is exactly 1.
    pub fn gaussian_derivative<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        sigma: f32,
        dx: u32,
        dy: u32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(Error::param(
                "sigma",
                format!("sigma must be a positive number of pixels, got {sigma}"),
            ));
        }
        if dx > 2 || dy > 2 || dx + dy == 0 {
            return Err(Error::param(
                "derivative order",
                format!("orders 0 to 2 with dx + dy > 0, got dx {dx}, dy {dy}"),
            ));
        }
        let n = gaussian_ksize(f64::from(sigma));
        if n > MAX_KERNEL {
            return Err(Error::param(
                "sigma",
                format!("a sigma of {sigma} needs {n} taps; the separable filter takes up to {MAX_KERNEL} (sigma <= 3.75)"),
            ));
        }
        let kx = gaussian_derivative_taps(n, f64::from(sigma), dx);
        let ky = gaussian_derivative_taps(n, f64::from(sigma), dy);
        self.separable("gaussian_derivative", src, &kx, &ky, border)
    }

    /// The gradient's magnitude from the x and y derivatives (as `cv2.magnitude` for
    /// [`Norm::L2`]).
    pub fn gradient_magnitude(
        &mut self,
        dx: &GpuImage<Gray>,
        dy: &GpuImage<Gray>,
        norm: Norm,
    ) -> Result<GpuImage<Gray>> {
        self.polar(
            dx,
            dy,
            if norm == Norm::L2 { 0 } else { 1 },
            "gradient_magnitude",
        )
    }

    /// The gradient's orientation `atan2(dy, dx)` in [0, 2 pi) radians, or [0, 360) degrees
    /// (the range of `cv2.phase`).
    pub fn gradient_orientation(
        &mut self,
        dx: &GpuImage<Gray>,
        dy: &GpuImage<Gray>,
        degrees: bool,
    ) -> Result<GpuImage<Gray>> {
        self.polar(dx, dy, if degrees { 3 } else { 2 }, "gradient_orientation")
    }

    fn polar(
        &mut self,
        dx: &GpuImage<Gray>,
        dy: &GpuImage<Gray>,
        mode: u32,
        label: &str,
    ) -> Result<GpuImage<Gray>> {
        dx.same_size(dy, label)?;
        let limit = self.gpu.binding_limit();
        if dx.byte_len() > limit {
            return Err(Error::TooLarge {
                width: dx.width(),
                height: dx.height(),
                bytes: dx.byte_len(),
                limit_name: "max_storage_buffer_binding_size",
                limit,
            });
        }
        self.input(dx, label)?;
        self.input(dy, label)?;
        let (w, h) = (dx.width(), dx.height());
        let dst = self.output::<Gray>(w, h)?;
        let pipeline = self.gpu.pipeline(Kernel::GradientPolar, &Spec::plain())?;
        let uniform = self.uniform(bytemuck::cast_slice(&[w * h, w, mode, 0]));
        let bind_group = self.bind_group(
            &pipeline,
            &[
                uniform.buffer().as_entire_buffer_binding(),
                dx.binding(),
                dy.binding(),
                dst.binding(),
            ],
        );
        self.run(label, &[(pipeline, bind_group, [w.div_ceil(256), h, 1])]);
        Ok(dst)
    }
}

/// Sampled Gaussian derivative taps of order 0, 1 or 2 (correlation order: the first tap is
/// at x = -(n - 1) / 2).
fn gaussian_derivative_taps(n: u32, sigma: f64, order: u32) -> Vec<f32> {
    if order == 0 {
        return gaussian_kernel(n, sigma);
    }
    let r = (n as f64 - 1.0) / 2.0;
    let xs: Vec<f64> = (0..n).map(|i| i as f64 - r).collect();
    let g: Vec<f64> = xs
        .iter()
        .map(|x| (-x * x / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = g.iter().sum();
    let g: Vec<f64> = g.iter().map(|v| v / sum).collect();
    let taps: Vec<f64> = if order == 1 {
        // d/dx G = -x / sigma^2 G; correlation with a ramp must give +1, so taps are +x G
        // normalised by sum(x^2 G).
        let m2: f64 = xs.iter().zip(&g).map(|(x, g)| x * x * g).sum();
        xs.iter().zip(&g).map(|(x, g)| x * g / m2).collect()
    } else {
        // d2/dx2 G = (x^2 - sigma^2) / sigma^4 G, with the mean removed so that a constant
        // gives 0 and scaled so that x^2 / 2 gives 1.
        let raw: Vec<f64> = xs
            .iter()
            .zip(&g)
            .map(|(x, g)| (x * x - sigma * sigma) * g)
            .collect();
        let mean = raw.iter().sum::<f64>() / n as f64;
        let raw: Vec<f64> = raw.iter().map(|v| v - mean).collect();
        let s: f64 = xs.iter().zip(&raw).map(|(x, v)| 0.5 * x * x * v).sum();
        raw.iter().map(|v| v / s).collect()
    };
    taps.into_iter().map(|v| v as f32).collect()
}

/// Every specialisation of the derivative kernels that gpucv may compile, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [Kernel::GradientPolar]
        .into_iter()
        .map(|k| (k, Spec::plain()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_are_opencvs() {
        assert_eq!(
            deriv_kernels(1, 0, 3).unwrap(),
            (vec![-1.0, 0.0, 1.0], vec![1.0, 2.0, 1.0])
        );
        assert_eq!(
            deriv_kernels(2, 1, 5).unwrap(),
            (
                vec![1.0, 0.0, -2.0, 0.0, 1.0],
                vec![-1.0, -2.0, 0.0, 2.0, 1.0]
            )
        );
        assert_eq!(
            deriv_kernels(1, 0, 1).unwrap(),
            (vec![-1.0, 0.0, 1.0], vec![1.0])
        );
        assert_eq!(
            deriv_kernels(0, 1, SCHARR).unwrap(),
            (vec![3.0, 10.0, 3.0], vec![-1.0, 0.0, 1.0])
        );
        assert!(deriv_kernels(3, 0, 3).is_err());
        assert!(deriv_kernels(0, 0, 3).is_err());
        assert!(deriv_kernels(1, 1, SCHARR).is_err());
        assert!(deriv_kernels(1, 0, 9).is_err());
    }

    #[test]
    fn gaussian_derivative_taps_differentiate_polynomials() {
        for order in [1u32, 2] {
            let t = gaussian_derivative_taps(13, 1.5, order);
            let r = 6.0f64;
            let apply = |f: &dyn Fn(f64) -> f64| -> f64 {
                t.iter()
                    .enumerate()
                    .map(|(i, w)| f64::from(*w) * f(i as f64 - r))
                    .sum()
            };
            assert!(apply(&|_| 1.0).abs() < 1e-6);
            if order == 1 {
                assert!((apply(&|x| x) - 1.0).abs() < 1e-6);
            } else {
                assert!((apply(&|x| 0.5 * x * x) - 1.0).abs() < 1e-6);
            }
        }
    }
}
