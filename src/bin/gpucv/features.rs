//! Pyramids, blending, edges and template matching on the command line: `pyramid`, `blend`,
//! `canny`, `match`. Colour images are processed plane by plane (R, G, B).

use std::path::Path;

use gpucv::io::Depth;
use gpucv::{Border, Error, Gpu, GpuImage, Gray, Result};

use crate::frequency::{is_pfm, Planes};

/// Output format of `gpucv pyramid`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Pfm,
    Png,
}

pub fn parse_format(s: &str) -> std::result::Result<Format, String> {
    match s.to_ascii_lowercase().as_str() {
        "pfm" => Ok(Format::Pfm),
        "png" => Ok(Format::Png),
        _ => Err(format!("unknown format {s:?}: use pfm or png")),
    }
}

/// `gpucv pyramid`: DIR/level0 ... level{N-1}, Gaussian or Laplacian. In PNG, Laplacian
/// levels (all but the last) are written offset by 128 (0 is mid-grey), saturated.
pub fn pyramid(
    input: &Path,
    levels: u32,
    laplacian: bool,
    dir: &Path,
    format: Format,
    border: Border,
) -> Result<()> {
    let img = Planes::read(input)?;
    let max = gpucv::pyramid::max_levels(img.width, img.height);
    if levels == 0 || levels > max {
        return Err(Error::InvalidParameter {
            name: "--levels",
            message: format!(
                "a {}x{} image has 1 to {max} pyramid levels (down to 1x1), not {levels}",
                img.width, img.height
            ),
        });
    }
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Io {
            path: dir.into(),
            message: "the output is a file, not a folder".into(),
        });
    }
    let gpu = Gpu::new()?;
    let mut rec = gpu.recorder();
    let mut per_plane = Vec::new();
    for plane in &img.planes {
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, plane)?;
        per_plane.push(if laplacian {
            rec.laplacian_pyramid(&g, levels, border)?
        } else {
            rec.gaussian_pyramid(&g, levels, border)?
        });
    }
    rec.submit()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        path: dir.into(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let ext = if format == Format::Pfm { "pfm" } else { "png" };
    for level in 0..levels as usize {
        let first = &per_plane[0][level];
        let offset = if laplacian && format == Format::Png && level + 1 < levels as usize {
            128.0
        } else {
            0.0
        };
        let planes = per_plane
            .iter()
            .map(|p| {
                let mut v = p[level].download(&gpu)?;
                v.iter_mut().for_each(|x| *x += offset);
                Ok(v)
            })
            .collect::<Result<Vec<_>>>()?;
        Planes {
            width: first.width(),
            height: first.height(),
            planes,
            alpha: None,
            depth: Depth::U8,
        }
        .write(&dir.join(format!("level{level}.{ext}")))?;
    }
    Ok(())
}

/// `gpucv blend`: A where MASK is white, B where it is black, joined through Laplacian
/// pyramids. An 8-bit mask is scaled to [0, 1]; a PFM mask is used as given.
pub fn blend(
    a: &Path,
    b: &Path,
    mask: &Path,
    output: &Path,
    levels: Option<u32>,
    border: Border,
) -> Result<()> {
    for input in [a, b, mask] {
        crate::check_output(input, output)?;
    }
    let (ia, ib, im) = (Planes::read(a)?, Planes::read(b)?, Planes::read(mask)?);
    ia.same_size(&ib, "blend")?;
    ia.same_size(&im, "blend (the mask)")?;
    let max = gpucv::pyramid::max_levels(ia.width, ia.height);
    let levels = match levels {
        Some(n) if n == 0 || n > max => {
            return Err(Error::InvalidParameter {
                name: "--levels",
                message: format!(
                    "a {}x{} image has 1 to {max} pyramid levels, not {n}",
                    ia.width, ia.height
                ),
            })
        }
        Some(n) => n,
        None => max.min(6),
    };
    let mut weight = im.luma();
    if !is_pfm(mask) {
        weight.iter_mut().for_each(|v| *v /= 255.0);
    }
    let (pa, pb) = if ia.planes.len() == ib.planes.len() {
        (ia.planes.clone(), ib.planes.clone())
    } else {
        (ia.as_colour(), ib.as_colour())
    };
    let gpu = Gpu::new()?;
    let (w, h) = (ia.width, ia.height);
    let m = GpuImage::<Gray>::from_slice(&gpu, w, h, &weight)?;
    let mut rec = gpu.recorder();
    let mut outs = Vec::new();
    for (x, y) in pa.iter().zip(&pb) {
        let x = GpuImage::<Gray>::from_slice(&gpu, w, h, x)?;
        let y = GpuImage::<Gray>::from_slice(&gpu, w, h, y)?;
        outs.push(rec.pyramid_blend(&x, &y, &m, levels, border)?);
    }
    rec.submit()?;
    Planes {
        width: w,
        height: h,
        planes: outs
            .iter()
            .map(|o| o.download(&gpu))
            .collect::<Result<_>>()?,
        alpha: None,
        depth: Depth::U8,
    }
    .write(output)
}

/// `gpucv canny`: the 0/255 edge map of the image's grey levels (Rec. 601 for colour).
pub fn canny(input: &Path, output: &Path, params: &gpucv::edges::Canny) -> Result<()> {
    crate::check_output(input, output)?;
    params.magnitude_thresholds()?;
    let img = Planes::read(input)?;
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
    let mut rec = gpu.recorder();
    let edges = rec.canny(&g, params)?;
    rec.submit()?;
    Planes {
        width: img.width,
        height: img.height,
        planes: vec![edges.download(&gpu)?],
        alpha: None,
        depth: Depth::U8,
    }
    .write(output)
}

/// Method names of `gpucv match`.
pub fn parse_method(s: &str) -> std::result::Result<gpucv::matching::MatchMethod, String> {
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
pub fn match_template(
    image: &Path,
    template: &Path,
    output: &Path,
    method: gpucv::matching::MatchMethod,
    top: usize,
    min_distance: Option<u32>,
    levels: u32,
) -> Result<()> {
    use gpucv::matching::{best_matches, Template};
    crate::check_output(image, output)?;
    crate::check_output(template, output)?;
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

/// `gpucv corners`: goodFeaturesToTrack on the image's grey levels; `x,y,response` lines (a
/// CSV with a header) to the file or, without one, to stdout.
pub fn corners(
    input: &Path,
    output: Option<&Path>,
    params: &gpucv::features::GoodFeatures,
) -> Result<()> {
    if let Some(o) = output {
        crate::check_output_any(input, o)?;
    }
    let img = Planes::read(input)?;
    let gpu = Gpu::new()?;
    let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &img.luma())?;
    let found = gpu.good_features_to_track(&g, params)?;
    let mut text = String::from("x,y,response\n");
    for c in &found {
        text.push_str(&format!("{},{},{}\n", c.x, c.y, c.response));
    }
    match output {
        Some(o) => gpucv::io::write_atomic(o, text.as_bytes()),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// `gpucv flow`: dense Lucas-Kanade flow from A to B as a Middlebury .flo (and optionally
/// its colour coding).
pub fn flow(
    a: &Path,
    b: &Path,
    output: &Path,
    params: &gpucv::flow::DenseParams,
    color: Option<&Path>,
) -> Result<()> {
    for input in [a, b] {
        crate::check_output_any(input, output)?;
        if let Some(c) = color {
            crate::check_output(input, c)?;
        }
    }
    let (ia, ib) = (Planes::read(a)?, Planes::read(b)?);
    ia.same_size(&ib, "flow")?;
    let gpu = Gpu::new()?;
    let ga = GpuImage::<Gray>::from_slice(&gpu, ia.width, ia.height, &ia.luma())?;
    let gb = GpuImage::<Gray>::from_slice(&gpu, ib.width, ib.height, &ib.luma())?;
    let mut rec = gpu.recorder();
    let f = rec.dense_flow(&ga, &gb, params)?;
    rec.submit()?;
    let field: Vec<[f32; 2]> = f.download(&gpu)?.iter().map(|p| [p[0], p[1]]).collect();
    gpucv::flow::write_flo(output, ia.width, ia.height, &field)?;
    if let Some(c) = color {
        let px = gpucv::flow::flow_to_color(&field, None);
        gpucv::io::write_image(
            c,
            &gpucv::io::HostImage::Rgba {
                width: ia.width,
                height: ia.height,
                data: px.iter().map(|p| p.map(f32::from)).collect(),
            },
        )?;
    }
    Ok(())
}

/// `gpucv track`: corners tracked over the frames in order; `track,frame,x,y` lines (CSV with
/// a header), and with `overlay` each frame with the live tracks drawn, as
/// DIR/frame0000.png ...
pub fn track(
    frames: &[std::path::PathBuf],
    output: &Path,
    params: &gpucv::flow::TrackerParams,
    overlay: Option<&Path>,
    points: Option<&Path>,
) -> Result<()> {
    if params
        .lk
        .forward_backward
        .is_some_and(|l| !(l.is_finite() && l > 0.0))
    {
        return Err(Error::InvalidParameter {
            name: "fb",
            message: "the forward-backward limit must be a positive number of pixels (0: off)"
                .into(),
        });
    }
    if frames.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "frames",
            message: "give at least two frames".into(),
        });
    }
    for f in frames.iter().map(|f| f.as_path()).chain(points) {
        crate::check_output_any(f, output)?;
    }
    if let Some(dir) = overlay {
        if dir.exists() && !dir.is_dir() {
            return Err(Error::Io {
                path: dir.into(),
                message: "the overlay output is a file, not a folder".into(),
            });
        }
    }
    let seeds = points.map(read_points).transpose()?;
    let gpu = Gpu::new()?;
    let mut tracker = gpucv::flow::Tracker::new(*params);
    if let Some(s) = &seeds {
        tracker.seed(s);
    }
    let mut size = None;
    let mut greys = Vec::new();
    for f in frames {
        let img = Planes::read(f)?;
        match size {
            None => size = Some((img.width, img.height)),
            Some(s) if s != (img.width, img.height) => {
                return Err(Error::SizeMismatch(format!(
                    "track needs frames of one size: {} is {}x{}, the first {}x{}",
                    f.display(),
                    img.width,
                    img.height,
                    s.0,
                    s.1
                )))
            }
            _ => {}
        }
        let luma = img.luma();
        let g = GpuImage::<Gray>::from_slice(&gpu, img.width, img.height, &luma)?;
        tracker.step(&gpu, g)?;
        if overlay.is_some() {
            greys.push(luma);
        }
    }
    let mut text = String::from("track,frame,x,y\n");
    for t in &tracker.tracks {
        for &(frame, x, y) in &t.points {
            text.push_str(&format!("{},{frame},{x},{y}\n", t.id));
        }
    }
    gpucv::io::write_atomic(output, text.as_bytes())?;
    if let (Some(dir), Some((w, h))) = (overlay, size) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.into(),
            message: format!("cannot create the folder: {e}"),
        })?;
        for (k, luma) in greys.iter().enumerate() {
            let mut rgba: Vec<[u8; 4]> = luma
                .iter()
                .map(|&v| {
                    let g = v.clamp(0.0, 255.0) as u8;
                    [g, g, g, 255]
                })
                .collect();
            gpucv::flow::draw_tracks(&mut rgba, w, h, &tracker.tracks, k, 10);
            gpucv::io::write_image(
                &dir.join(format!("frame{k:04}.png")),
                &gpucv::io::HostImage::Rgba {
                    width: w,
                    height: h,
                    data: rgba.iter().map(|p| p.map(f32::from)).collect(),
                },
            )?;
        }
    }
    Ok(())
}

/// Points from a CSV file: x and y first on each line (more columns ignored); a first line
/// that does not parse is taken as a header.
fn read_points(path: &Path) -> Result<Vec<[f32; 2]>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.into(),
        message: format!("cannot read the points: {e}"),
    })?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let mut cols = line.split(',').map(|c| c.trim().parse::<f32>());
        match (cols.next(), cols.next()) {
            (Some(Ok(x)), Some(Ok(y))) if x.is_finite() && y.is_finite() => out.push([x, y]),
            _ if k == 0 => {}
            _ => {
                return Err(Error::Io {
                    path: path.into(),
                    message: format!("line {}: expected x,y, got {line:?}", k + 1),
                })
            }
        }
    }
    if out.is_empty() {
        return Err(Error::Io {
            path: path.into(),
            message: "no points in the file".into(),
        });
    }
    Ok(out)
}
