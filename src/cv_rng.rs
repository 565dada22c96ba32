//! OpenCV's random generator (`cv::RNG`, a multiply-with-carry generator), for the host
//! algorithms whose results depend on its stream: cv2.HoughLinesP's point order and
//! cv2.kmeans's initial centres.

/// `cv::RNG` and the draws gpucv replays.
pub(crate) struct CvRng(pub(crate) u64);

impl CvRng {
    /// `cv::RNG(seed)`: 0 means OpenCV's default state.
    pub(crate) fn new(seed: u64) -> CvRng {
        CvRng(if seed == 0 { 0xffff_ffff } else { seed })
    }

    /// `(unsigned)rng`.
    pub(crate) fn next(&mut self) -> u32 {
        self.0 = u64::from(self.0 as u32) * 4_164_903_690 + (self.0 >> 32);
        self.0 as u32
    }

    /// `rng.uniform(0, n)` for n > 0.
    pub(crate) fn below(&mut self, n: u32) -> u32 {
        if n == 1 {
            return 0;
        }
        self.next() % n
    }

    /// OpenCV 5's `(double)rng`: two draws as the high and low halves of 64 bits, over 2^64.
    pub(crate) fn unit_f64(&mut self) -> f64 {
        let hi = u64::from(self.next());
        let lo = u64::from(self.next());
        ((hi << 32) | lo) as f64 / 18_446_744_073_709_551_616.0
    }

    /// `(float)rng`.
    pub(crate) fn unit_f32(&mut self) -> f32 {
        self.next() as f32 * 2.328_306_4e-10_f32
    }
}
