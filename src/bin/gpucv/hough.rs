//! `gpucv lines`: Hough lines (cv2.HoughLines) or segments (cv2.HoughLinesP) of an edge map;
//! `gpucv circles`: circles of an image (cv2.HoughCircles, HOUGH_GRADIENT).

use std::fmt::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::hough::{Circle, HoughCircles, HoughLines, HoughLinesP, Line, Segment};
use gpucv::io::Depth;
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::files::{check_output, Planes};

#[derive(Args)]
pub struct LinesArgs {
    /// Edge map (non-zero pixels are edges, as cv2.HoughLines takes it; colour is taken as
    /// Rec. 601 grey), e.g. the output of `gpucv canny`.
    edges: PathBuf,
    /// Votes a line needs: more than this (lines), at least this (--segments).
    #[arg(long)]
    threshold: u32,
    /// Distance resolution, pixels.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    rho: f64,
    /// Angle resolution, degrees.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    theta_deg: f64,
    /// Smallest angle of a line's normal, degrees (lines only).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    min_theta_deg: f64,
    /// Largest angle of a line's normal, degrees (lines only).
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    max_theta_deg: f64,
    /// Segments (cv2.HoughLinesP) instead of lines: prints `x1 y1 x2 y2`.
    #[arg(long)]
    segments: bool,
    /// Shortest segment kept, pixels (--segments).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    min_length: f64,
    /// Longest gap a segment bridges, pixels (--segments).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    max_gap: f64,
    /// Also draw the detections in red over the edge map into this image.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

impl LinesArgs {
    pub fn run(self) -> Result<()> {
        if let Some(out) = &self.output {
            check_output(&self.edges, out)?;
        }
        if !self.segments && (self.min_length != 0.0 || self.max_gap != 0.0) {
            return Err(Error::InvalidParameter {
                name: "--min-length/--max-gap",
                message: "--min-length and --max-gap apply to --segments only".into(),
            });
        }
        let img = Planes::read(&self.edges)?;
        let map = img.luma();
        if map.iter().all(|&v| v == 0.0) {
            return Err(Error::InvalidParameter {
                name: "edge map",
                message: format!(
                    "{} has no edge pixels (every pixel is 0): give an edge map, e.g. from \
                     `gpucv canny`",
                    self.edges.display()
                ),
            });
        }
        let gpu = Gpu::new()?;
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &map)?;
        let theta = self.theta_deg.to_radians();
        // Printed once everything is found (a failure prints nothing).
        let mut text = String::new();
        let mut overlay = Overlay::new(&img, &map);
        if self.segments {
            let p = HoughLinesP {
                rho: self.rho,
                theta,
                threshold: self.threshold,
                min_line_length: self.min_length,
                max_line_gap: self.max_gap,
            };
            let segs = gpu.hough_lines_p(&g, &p)?;
            for s in &segs {
                writeln!(text, "{} {} {} {}", s.x1, s.y1, s.x2, s.y2).expect("a String");
                overlay.segment(s);
            }
        } else {
            let p = HoughLines {
                min_theta: self.min_theta_deg.to_radians(),
                max_theta: self.max_theta_deg.to_radians(),
                ..HoughLines::new(self.rho, theta, self.threshold)
            };
            let lines = gpu.hough_lines(&g, &p)?;
            for l in &lines {
                writeln!(text, "{} {} {}", l.rho, l.theta, l.votes).expect("a String");
                overlay.line(l);
            }
        }
        if let Some(path) = &self.output {
            overlay.write(path)?;
        }
        print!("{text}");
        Ok(())
    }
}

#[derive(Args)]
pub struct CirclesArgs {
    /// Input image (8-bit levels; colour is taken as Rec. 601 grey).
    input: PathBuf,
    /// Inverse resolution of the centre accumulator (1: the image's).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    dp: f64,
    /// Smallest distance between two centres, pixels.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    min_dist: f64,
    /// Canny's upper threshold (the lower is half of it).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    param1: f64,
    /// Votes a centre needs.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    param2: f64,
    /// Smallest radius, pixels.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    min_radius: i32,
    /// Largest radius, pixels (0: the image's larger side; below 0: the centres only).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    max_radius: i32,
    /// Also draw the circles in red over the image's grey levels into this image.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

impl CirclesArgs {
    pub fn run(self) -> Result<()> {
        if let Some(out) = &self.output {
            check_output(&self.input, out)?;
        }
        let img = Planes::read(&self.input)?;
        let grey = img.luma();
        let gpu = Gpu::new()?;
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &grey)?;
        let params = HoughCircles {
            param1: self.param1,
            param2: self.param2,
            min_radius: self.min_radius,
            max_radius: self.max_radius,
            ..HoughCircles::new(self.dp, self.min_dist)
        };
        let circles = gpu.hough_circles(&g, &params)?;
        let mut text = String::new();
        let mut overlay = Overlay::new(&img, &grey);
        for c in &circles {
            writeln!(text, "{} {} {}", c.x, c.y, c.radius).expect("a String");
            overlay.circle(c);
        }
        if let Some(path) = &self.output {
            overlay.write(path)?;
        }
        print!("{text}");
        Ok(())
    }
}

/// The edge map in grey with the detections drawn in red.
struct Overlay {
    width: u32,
    height: u32,
    rgb: [Vec<f32>; 3],
}

impl Overlay {
    fn new(img: &Planes, map: &[f32]) -> Overlay {
        let grey: Vec<f32> = map.iter().map(|&v| v.clamp(0.0, 255.0) * 0.5).collect();
        Overlay {
            width: img.width,
            height: img.height,
            rgb: [grey.clone(), grey.clone(), grey],
        }
    }

    fn put(&mut self, x: i64, y: i64) {
        if x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height) {
            let i = (y * i64::from(self.width) + x) as usize;
            self.rgb[0][i] = 255.0;
            self.rgb[1][i] = 0.0;
            self.rgb[2][i] = 0.0;
        }
    }

    /// A straight run of pixels from (x0, y0) to (x1, y1).
    fn run(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as i64;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            self.put(
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
        }
    }

    fn segment(&mut self, s: &Segment) {
        self.run(
            f64::from(s.x1),
            f64::from(s.y1),
            f64::from(s.x2),
            f64::from(s.y2),
        );
    }

    /// The line across the whole image (clipped to it).
    fn line(&mut self, l: &Line) {
        let (c, s) = (f64::from(l.theta).cos(), f64::from(l.theta).sin());
        let (x0, y0) = (c * f64::from(l.rho), s * f64::from(l.rho));
        let reach = f64::from(self.width + self.height);
        self.run(
            x0 - reach * s,
            y0 + reach * c,
            x0 + reach * s,
            y0 - reach * c,
        );
    }

    /// A circle's outline (a point every half pixel of arc), its centre a cross.
    fn circle(&mut self, c: &Circle) {
        let (x, y, r) = (f64::from(c.x), f64::from(c.y), f64::from(c.radius));
        let steps = (4.0 * std::f64::consts::PI * r).ceil().max(8.0) as usize;
        for k in 0..steps {
            let a = k as f64 * std::f64::consts::TAU / steps as f64;
            self.put(
                (x + r * a.cos()).round() as i64,
                (y + r * a.sin()).round() as i64,
            );
        }
        self.run(x - 3.0, y, x + 3.0, y);
        self.run(x, y - 3.0, x, y + 3.0);
    }

    fn write(self, path: &Path) -> Result<()> {
        Planes {
            width: self.width,
            height: self.height,
            planes: self.rgb.to_vec(),
            alpha: None,
            depth: Depth::U8,
        }
        .write(path)
    }
}
