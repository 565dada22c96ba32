//! `gpucv match`: template matching over an image, or over its Gaussian pyramid to find the
//! template at several scales.

use std::path::{Path, PathBuf};

use clap::Args;
use gpucv::io::Depth;
use gpucv::{Error, Gpu, GpuImage, Gray, Result};

use crate::files::{check_output, is_pfm, Planes};

#[derive(Args)]
pub struct MatchArgs {
    /// Image searched (colour is taken as Rec. 601 grey).
    image: PathBuf,
    /// Template (not larger than the image).
    template: PathBuf,
    /// Score map, (W - w + 1) x (H - h + 1): PFM keeps the scores, PNG is stretched with
    /// the best matches white.
    #[arg(short, long)]
    output: PathBuf,
    /// ncc (TM_CCOEFF_NORMED), ccorr (TM_CCORR_NORMED) or ssd (TM_SQDIFF).
    #[arg(long, default_value = "ncc", value_parser = parse_method)]
    method: gpucv::matching::MatchMethod,
    /// How many best positions to print.
    #[arg(long, default_value_t = 1)]
    top: usize,
    /// Smallest distance between two reported positions (default: half the template).
    #[arg(long)]
    min_dist: Option<u32>,
    /// Search this many levels of the image's Gaussian pyramid (objects 1x, 2x, 4x ... the
    /// template's size); the map written is level 0's.
    #[arg(long, default_value_t = 1)]
    levels: u32,
}

impl MatchArgs {
    pub fn run(self) -> Result<()> {
        match_template(
            &self.image,
            &self.template,
            &self.output,
            self.method,
            self.top,
            self.min_dist,
            self.levels,
        )
    }
}

/// Method names of `gpucv match`.
fn parse_method(s: &str) -> std::result::Result<gpucv::matching::MatchMethod, String> {
    use gpucv::matching::MatchMethod;
    match s.to_ascii_lowercase().as_str() {
        "ncc" | "ccoeff_normed" => Ok(MatchMethod::CcoeffNormed),
        "ccorr" | "ccorr_normed" => Ok(MatchMethod::CcorrNormed),
        "ssd" | "sqdiff" => Ok(MatchMethod::SqDiff),
        _ => Err(format!(
            "unknown method {s:?}: use ncc (TM_CCOEFF_NORMED), ccorr (TM_CCORR_NORMED) or ssd (TM_SQDIFF)"
        )),
    }
}

/// `gpucv match`: the score map of the template over the image (PFM: the scores; PNG:
/// stretched, best white), and the `top` best positions on stdout as `x y score scale`, one
/// per line, best first; with `levels` > 1 the search runs over the image's Gaussian pyramid
/// and positions are in the image's pixels.
fn match_template(
    image: &Path,
    template: &Path,
    output: &Path,
    method: gpucv::matching::MatchMethod,
    top: usize,
    min_distance: Option<u32>,
    levels: u32,
) -> Result<()> {
    use gpucv::matching::{best_matches, Template};
    check_output(image, output)?;
    check_output(template, output)?;
    if top == 0 || levels == 0 {
        return Err(Error::InvalidParameter {
            name: if top == 0 { "--top" } else { "--levels" },
            message: "must be at least 1".into(),
        });
    }
    let (img, tpl) = (Planes::read(image)?, Planes::read(template)?);
    if tpl.width > img.width || tpl.height > img.height {
        return Err(Error::InvalidParameter {
            name: "template",
            message: format!(
                "the {}x{} template is larger than the {}x{} image",
                tpl.width, tpl.height, img.width, img.height
            ),
        });
    }
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
    let templ = Template::from_slice(&gpu, tpl.width, tpl.height, &tpl.luma())?;
    let mut rec = gpu.recorder();
    let maps = rec.match_template_multiscale(&g, &templ, method, levels)?;
    rec.submit()?;
    let min_distance = min_distance.unwrap_or(tpl.width.max(tpl.height).div_ceil(2));
    let mut found = Vec::new();
    let mut level0 = Vec::new();
    for (level, m) in maps.iter().enumerate() {
        let scores = m.download(&gpu)?;
        let scale = (1u32 << level) as f32;
        for mut b in best_matches(&scores, m.width(), m.height(), top, min_distance, method) {
            b.x *= scale;
            b.y *= scale;
            b.level = level as u32;
            found.push(b);
        }
        if level == 0 {
            level0 = scores;
        }
    }
    // Across levels: best first, suppressing positions near a better one.
    let kept = gpucv::matching::suppress(found, top, min_distance, method);
    let (ow, oh) = (maps[0].width(), maps[0].height());
    let data = if is_pfm(output) {
        level0
    } else {
        let (lo, hi) = level0
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        let s = if hi > lo { 255.0 / (hi - lo) } else { 0.0 };
        level0
            .iter()
            .map(|&v| {
                let t = (v - lo) * s;
                if method.higher_is_better() {
                    t
                } else {
                    255.0 - t
                }
            })
            .collect()
    };
    Planes {
        width: ow,
        height: oh,
        planes: vec![data],
        alpha: None,
        depth: Depth::U8,
    }
    .write(output)?;
    for k in kept {
        println!("{} {} {} {}", k.x, k.y, k.score, 1u32 << k.level);
    }
    Ok(())
}
