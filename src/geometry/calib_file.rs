//! Camera and stereo calibration files: JSON, or OpenCV's FileStorage YAML (`!!opencv-matrix`
//! entries, as `cv2.FileStorage` and OpenCV's calibration samples write them).
//!
//! A single camera (`gpucv undistort --camera`):
//! ```json
//! { "K": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], "dist": [k1, k2, p1, p2, k3],
//!   "R": [[...], [...], [...]], "t": [tx, ty, tz], "size": [width, height] }
//! ```
//! Only K is required (dist defaults to none, R to the identity, t to zero). Matrices may be
//! nested rows or flat row-major lists; other names OpenCV uses are accepted: K as
//! `camera_matrix`, `cameraMatrix` or `M`; dist as `D`, `distortion_coefficients`,
//! `dist_coeffs` or `distCoeffs`; the size as `image_width` and `image_height`.
//!
//! A stereo rig (`gpucv rectify`, `gpucv stereo --rectify`): the two cameras as `left` and
//! `right` objects (each as above), or flat as `K1`/`M1`, `D1`, `K2`/`M2`, `D2` (the names of
//! OpenCV's stereo_calib sample); `R` and `T`, the pose of the right camera relative to the
//! left (X_right = R X_left + T, as cv2.stereoCalibrate returns them); and `size`.

use std::collections::HashMap;
use std::path::Path;

use super::{Camera, Distortion, StereoRig};
use crate::error::{Error, Result};

type Entries = HashMap<String, Vec<f64>>;

fn bad(message: impl Into<String>) -> Error {
    Error::param("calibration", message)
}

fn flatten_json(prefix: &str, v: &serde_json::Value, out: &mut Entries) {
    fn numbers(v: &serde_json::Value, acc: &mut Vec<f64>) -> bool {
        match v {
            serde_json::Value::Number(n) => {
                acc.push(n.as_f64().unwrap_or(f64::NAN));
                true
            }
            serde_json::Value::Array(a) => a.iter().all(|x| numbers(x, acc)),
            _ => false,
        }
    }
    match v {
        serde_json::Value::Object(map) => {
            // OpenCV's JSON FileStorage matrices: {"type_id": "opencv-matrix", "data": [...]}.
            if let Some(data) = map.get("data") {
                let mut acc = Vec::new();
                if numbers(data, &mut acc) {
                    out.insert(prefix.to_string(), acc);
                    return;
                }
            }
            for (k, x) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_json(&key, x, out);
            }
        }
        _ => {
            let mut acc = Vec::new();
            if numbers(v, &mut acc) && !prefix.is_empty() {
                out.insert(prefix.to_string(), acc);
            }
        }
    }
}

fn parse_numbers(s: &str) -> Result<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| bad(format!("{t:?} is not a number")))
        })
        .collect()
}

/// OpenCV FileStorage YAML (and plain `key: [numbers]` / `key: number` YAML), nested one
/// level (`left:` then indented entries become `left.K`).
fn parse_yaml(text: &str) -> Result<Entries> {
    let mut out = Entries::new();
    let mut top = String::new();
    let mut lines = text.lines().peekable();
    while let Some(raw) = lines.next() {
        let line = raw.split('#').next().unwrap_or("");
        if line.trim().is_empty() || line.starts_with('%') || line.trim() == "---" {
            continue;
        }
        let indented = line.starts_with(' ') || line.starts_with('\t');
        let Some((key, rest)) = line.trim().split_once(':') else {
            continue;
        };
        let (key, rest) = (key.trim().trim_matches('"'), rest.trim());
        let name = if !indented {
            top = key.to_string();
            key.to_string()
        } else if key == "data" {
            top.clone()
        } else {
            format!("{top}.{key}")
        };
        if rest.starts_with('[') {
            let mut body = rest.to_string();
            while !body.contains(']') {
                match lines.next() {
                    Some(l) => body.push_str(l.split('#').next().unwrap_or("")),
                    None => return Err(bad(format!("{name}: a list without its closing ]"))),
                }
            }
            let inner = body.trim_start_matches('[').split(']').next().unwrap_or("");
            out.insert(name, parse_numbers(inner)?);
        } else if !rest.is_empty() && !rest.starts_with("!!") {
            if let Ok(v) = rest.parse::<f64>() {
                if !indented || !matches!(key, "rows" | "cols") {
                    out.insert(name, vec![v]);
                }
            }
        }
    }
    Ok(out)
}

fn entries(text: &str) -> Result<Entries> {
    if text.trim_start().starts_with('{') {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not valid JSON: {e}")))?;
        let mut out = Entries::new();
        flatten_json("", &v, &mut out);
        Ok(out)
    } else {
        parse_yaml(text)
    }
}

fn find<'a>(e: &'a Entries, names: &[&str]) -> Option<&'a Vec<f64>> {
    names.iter().find_map(|n| e.get(*n))
}

fn mat3(v: &[f64], what: &str) -> Result<[[f64; 3]; 3]> {
    if v.len() != 9 || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(format!(
            "{what} must be 3x3 finite numbers, got {} values",
            v.len()
        )));
    }
    Ok([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]])
}

fn with_prefix(prefix: &str, names: &[&str]) -> Vec<String> {
    names
        .iter()
        .map(|n| {
            if prefix.is_empty() {
                n.to_string()
            } else {
                format!("{prefix}.{n}")
            }
        })
        .collect()
}

const K_NAMES: &[&str] = &["K", "camera_matrix", "cameraMatrix", "M", "intrinsics"];
const D_NAMES: &[&str] = &[
    "dist",
    "D",
    "distortion",
    "distortion_coefficients",
    "dist_coeffs",
    "distCoeffs",
];

fn camera_from(e: &Entries, k_names: &[String], d_names: &[String], who: &str) -> Result<Camera> {
    let kn: Vec<&str> = k_names.iter().map(String::as_str).collect();
    let dn: Vec<&str> = d_names.iter().map(String::as_str).collect();
    let k = find(e, &kn)
        .ok_or_else(|| bad(format!("no camera matrix for {who} (K)")))
        .and_then(|v| mat3(v, "K"))?;
    if !(k[0][0] > 0.0 && k[1][1] > 0.0) || k[1][0] != 0.0 || k[2] != [0.0, 0.0, 1.0] {
        return Err(bad(format!(
            "{who}: K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0"
        )));
    }
    let dist = match find(e, &dn) {
        None => Distortion::default(),
        Some(d) => Distortion::from_slice(d).ok_or_else(|| {
            bad(format!(
                "{who}: distortion must be 4 or 5 coefficients (k1, k2, p1, p2[, k3]), got {}",
                d.len()
            ))
        })?,
    };
    let mut cam = Camera::new(k[0][0], k[1][1], k[0][2], k[1][2]);
    cam.k = k;
    cam.dist = dist;
    Ok(cam)
}

fn size_from(e: &Entries) -> Option<(u32, u32)> {
    let s = find(e, &["size", "image_size", "imageSize"])
        .filter(|s| s.len() == 2)
        .map(|s| (s[0], s[1]))
        .or_else(|| {
            Some((
                find(e, &["image_width", "width"])?[0],
                find(e, &["image_height", "height"])?[0],
            ))
        })?;
    (s.0 >= 1.0 && s.1 >= 1.0 && s.0.fract() == 0.0 && s.1.fract() == 0.0)
        .then_some((s.0 as u32, s.1 as u32))
}

impl Camera {
    /// Parses a camera file's text (see the module docs for the format).
    pub fn parse(text: &str) -> Result<Camera> {
        let e = entries(text)?;
        let mut cam = camera_from(
            &e,
            &with_prefix("", K_NAMES),
            &with_prefix("", D_NAMES),
            "the camera",
        )?;
        if let Some(r) = find(&e, &["R", "rotation"]) {
            cam.r = mat3(r, "R")?;
        }
        if let Some(t) = find(&e, &["t", "T", "translation"]) {
            if t.len() != 3 {
                return Err(bad("t must be 3 numbers"));
            }
            cam.t = [t[0], t[1], t[2]];
        }
        Ok(cam)
    }

    /// Reads a camera file.
    pub fn read(path: &Path) -> Result<Camera> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Camera::parse(&text).map_err(|e| Error::io(path, e))
    }
}

impl StereoRig {
    /// Parses a stereo calibration file's text (see the module docs); `size` is used when the
    /// file has none.
    pub fn parse(text: &str, size: Option<(u32, u32)>) -> Result<StereoRig> {
        let e = entries(text)?;
        let side = |prefix: &str, flat_k: &[&str], flat_d: &[&str], who: &str| {
            let mut kn = with_prefix(prefix, K_NAMES);
            kn.extend(flat_k.iter().map(|s| s.to_string()));
            let mut dn = with_prefix(prefix, D_NAMES);
            dn.extend(flat_d.iter().map(|s| s.to_string()));
            camera_from(&e, &kn, &dn, who)
        };
        let left = side(
            "left",
            &["K1", "M1", "cameraMatrix1"],
            &["D1", "distCoeffs1"],
            "the left camera",
        )?;
        let right = side(
            "right",
            &["K2", "M2", "cameraMatrix2"],
            &["D2", "distCoeffs2"],
            "the right camera",
        )?;
        let r = find(&e, &["R"])
            .ok_or_else(|| bad("no R (rotation from the left camera to the right)"))
            .and_then(|v| mat3(v, "R"))?;
        let t = find(&e, &["T", "t"])
            .filter(|t| t.len() == 3)
            .ok_or_else(|| {
                bad("no T (3 numbers: the right camera's position relative to the left)")
            })?;
        let size = size_from(&e)
            .or(size)
            .ok_or_else(|| bad("no image size (size: [width, height])"))?;
        Ok(StereoRig {
            left,
            right,
            r,
            t: [t[0], t[1], t[2]],
            size,
        })
    }

    /// Reads a stereo calibration file.
    pub fn read(path: &Path, size: Option<(u32, u32)>) -> Result<StereoRig> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        StereoRig::parse(&text, size).map_err(|e| Error::io(path, e))
    }
}
