//! Arguments shared by several commands: the input, output and border of the per-pixel
//! filters (`Io`), and the parsers of border names and `WxH` sizes.

use std::path::PathBuf;

use clap::Args;
use gpucv::Border;

#[derive(Args)]
pub struct Io {
    /// Input image (PNG, JPEG, TIFF, PNM, BMP, WebP or PFM).
    pub input: PathBuf,
    /// Output image: float PFM when it ends in .pfm, else 8-bit PNG/JPEG/TIFF.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Border: reflect101 (default, as OpenCV), replicate, reflect, wrap, constant[:V].
    #[arg(long, default_value = "reflect101", value_parser = parse_border)]
    pub border: Border,
}

pub fn parse_border(s: &str) -> std::result::Result<Border, String> {
    Border::parse(s).ok_or_else(|| {
        format!("unknown border {s:?}: use reflect101, replicate, reflect, wrap or constant[:V]")
    })
}

pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 1920x1080")?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in {s:?}"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in {s:?}"))?;
    if w == 0 || h == 0 {
        return Err(format!("the size {s} has no pixels"));
    }
    Ok((w, h))
}
