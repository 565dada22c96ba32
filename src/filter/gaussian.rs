//! Gaussian blur: the separable filter with OpenCV's `getGaussianKernel` taps.

use crate::border::Border;
use crate::error::{Error, Result};
use crate::image::{FloatPixel, GpuImage};
use crate::recording::Recorder;

use super::{check_ksize, MAX_KERNEL};

/// Kernel size OpenCV's `GaussianBlur` derives from sigma for float images when `ksize` is 0:
/// `round(8 sigma + 1) | 1` (the 8-bit path uses 6 sigma; gpucv works in float).
pub fn gaussian_ksize(sigma: f64) -> u32 {
    (((sigma * 8.0 + 1.0).round() as i64) | 1).max(1) as u32
}

/// The taps of `cv2.getGaussianKernel(ksize, sigma)` as f32: for sigma <= 0 and ksize <= 7
/// OpenCV's fixed binomial-like tables, otherwise `exp(-(i - (n-1)/2)^2 / (2 sigma^2))`
/// normalised to sum 1, with `sigma = 0.3 ((n-1)/2 - 1) + 0.8` when sigma <= 0.
pub fn gaussian_kernel(ksize: u32, sigma: f64) -> Vec<f32> {
    const SMALL: [&[f64]; 4] = [
        &[1.0],
        &[0.25, 0.5, 0.25],
        &[0.0625, 0.25, 0.375, 0.25, 0.0625],
        &[
            0.03125, 0.109375, 0.21875, 0.28125, 0.21875, 0.109375, 0.03125,
        ],
    ];
    let n = ksize as usize;
    if sigma <= 0.0 && n % 2 == 1 && n <= 7 {
        return SMALL[n / 2].iter().map(|&v| v as f32).collect();
    }
    let sigma = if sigma > 0.0 {
        sigma
    } else {
        ((n as f64 - 1.0) * 0.5 - 1.0) * 0.3 + 0.8
    };
    let scale = -0.5 / (sigma * sigma);
    let taps: Vec<f64> = (0..n)
        .map(|i| {
            let x = i as f64 - (n as f64 - 1.0) * 0.5;
            (scale * x * x).exp()
        })
        .collect();
    let sum: f64 = taps.iter().sum();
    taps.iter().map(|t| (t / sum) as f32).collect()
}

impl Recorder<'_> {
    /// Gaussian blur as `cv2.GaussianBlur(src, (ksize, ksize), sigma, borderType=border)`.
    /// `ksize = 0` derives the size from sigma ([`gaussian_ksize`]); `sigma <= 0` derives sigma
    /// from the size; one of the two must be given.
    pub fn gaussian_blur<P: FloatPixel>(
        &mut self,
        src: &GpuImage<P>,
        ksize: u32,
        sigma: f32,
        border: Border,
    ) -> Result<GpuImage<P>> {
        if !sigma.is_finite() {
            return Err(Error::param("sigma", "must be a finite number"));
        }
        let ksize = if ksize == 0 {
            if sigma <= 0.0 {
                return Err(Error::param(
                    "sigma",
                    format!("must be > 0 when no kernel size is given, got {sigma}"),
                ));
            }
            let k = gaussian_ksize(f64::from(sigma));
            if k > MAX_KERNEL {
                return Err(Error::param(
                    "sigma",
                    format!(
                        "sigma {sigma} needs a {k}-tap kernel; the largest is {MAX_KERNEL} taps (sigma <= 3.75)"
                    ),
                ));
            }
            k
        } else {
            check_ksize("ksize", ksize)?;
            ksize
        };
        let taps = gaussian_kernel(ksize, f64::from(sigma));
        self.separable("gaussian_blur", src, &taps, &taps, border)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_sums_to_one_and_is_symmetric() {
        for (k, s) in [(3, 0.0), (5, 1.0), (9, 2.0), (31, 3.75), (11, 0.0)] {
            let t = gaussian_kernel(k, s);
            assert_eq!(t.len(), k as usize);
            let sum: f32 = t.iter().sum();
            assert!((sum - 1.0).abs() < 1e-6, "{k} {s}: {sum}");
            for i in 0..t.len() {
                assert_eq!(t[i], t[t.len() - 1 - i]);
            }
        }
        assert_eq!(gaussian_ksize(1.0), 9);
        assert_eq!(gaussian_ksize(2.0), 17);
    }
}
