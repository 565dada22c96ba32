//! Connected components with `cv2.connectedComponentsWithStats`'s outputs: the labels (0 the
//! background, the components 1, 2, ... in the raster order of their first pixel, which is
//! OpenCV's labelling up to the order of the labels), each label's bounding box and area,
//! and its centroid.
//!
//! The components are found on the GPU by a lock-free union-find over the pixels (the one
//! Canny's hysteresis uses: `cluster/components_init`, `cluster/components_link`,
//! `cluster/components_roots`): every pixel's root is its component's first pixel. The host
//! reads the roots back and numbers the components and adds up their statistics in one pass.

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::image::{GpuImage, Gray, Rgba8};
use crate::kernels::{Kernel, Spec};

/// A label's bounding box and area (`cv2.CC_STAT_LEFT`, `TOP`, `WIDTH`, `HEIGHT`, `AREA`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComponentStats {
    /// Leftmost column.
    pub left: i32,
    /// Topmost row.
    pub top: i32,
    /// Columns spanned.
    pub width: i32,
    /// Rows spanned.
    pub height: i32,
    /// Pixels.
    pub area: i32,
}

/// What [`Gpu::connected_components`] returns, as cv2.connectedComponentsWithStats's
/// `(n, labels, stats, centroids)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Components {
    /// Labels, the background's included (cv2's `n`).
    pub count: u32,
    /// Each pixel's label, row after row.
    pub labels: Vec<u32>,
    /// Each label's box and area (an absent background as OpenCV gives it: left -1, top
    /// `i32::MAX`, the rest 0).
    pub stats: Vec<ComponentStats>,
    /// Each label's mean (x, y) (NaN for an absent background).
    pub centroids: Vec<[f64; 2]>,
}

impl Gpu {
    /// The connected components of `img`'s non-zero pixels, 4- or 8-connected:
    /// `cv2.connectedComponentsWithStats(img, connectivity=)` up to the order of the labels
    /// (here the raster order of each component's first pixel).
    pub fn connected_components(
        &self,
        img: &GpuImage<Gray>,
        connectivity: u32,
    ) -> Result<Components> {
        let (w, h) = (img.width(), img.height());
        check_labelling(connectivity, (w, h), "connected components")?;
        let mut rec = self.recorder();
        rec.input(img, "connected_components")?;
        let pipe = self.pipeline(Kernel::ComponentsLink, &Spec::plain())?;
        label(
            rec,
            (w, h),
            (pipe, [w, h, connectivity, 0]),
            img.binding(),
            false,
        )
    }
}

/// Checks a labelling's connectivity (4 or 8) and size (fewer than 2^32 pixels: the labels are
/// pixel indices).
pub(crate) fn check_labelling(connectivity: u32, (w, h): (u32, u32), what: &str) -> Result<()> {
    if connectivity != 4 && connectivity != 8 {
        return Err(Error::param(
            "connectivity",
            format!("the connectivity is 4 or 8, got {connectivity}"),
        ));
    }
    if u64::from(w) * u64::from(h) >= u64::from(u32::MAX) {
        return Err(Error::param(
            "image",
            format!("{what} take fewer than 2^32 pixels, got {w}x{h}"),
        ));
    }
    Ok(())
}

/// The components of a `w x h` image through the union-find, in the recording `rec`: the
/// forest started, `link` (a kernel binding its uniform, `img` and the forest, with these
/// uniform words) joining the pixels, the roots found (every pixel's, or with `every` false
/// only the non-zero pixels' of `img`), then submitted, read back and numbered.
pub(crate) fn label(
    mut rec: crate::recording::Recorder<'_>,
    (w, h): (u32, u32),
    (link, words): (std::sync::Arc<crate::gpu::Pipeline>, [u32; 4]),
    img: wgpu::BufferBinding<'_>,
    every: bool,
) -> Result<Components> {
    let gpu = rec.gpu;
    let parent = rec.output::<Rgba8>(w, h)?;
    let roots = rec.output::<Rgba8>(w, h)?;
    let count = w * h;
    let groups = count.div_ceil(256);
    let gx = groups.min(65535);
    let pipe = gpu.pipeline(Kernel::ComponentsInit, &Spec::plain())?;
    let u = rec.uniform(bytemuck::cast_slice(&[count, gx * 256, 0, 0]));
    let bind = rec.bind_group(
        &pipe,
        &[u.buffer().as_entire_buffer_binding(), parent.binding()],
    );
    rec.run(
        "components_init",
        &[(pipe, bind, [gx, groups.div_ceil(gx), 1])],
    );
    let tiles = [w.div_ceil(16), h.div_ceil(16), 1];
    let u = rec.uniform(bytemuck::cast_slice(&words));
    let bind = rec.bind_group(
        &link,
        &[
            u.buffer().as_entire_buffer_binding(),
            img.clone(),
            parent.binding(),
        ],
    );
    rec.run("components_link", &[(link, bind, tiles)]);
    let pipe = gpu.pipeline(Kernel::ComponentsRoots, &Spec::plain())?;
    let u = rec.uniform(bytemuck::cast_slice(&[w, h, 0, u32::from(every)]));
    let bind = rec.bind_group(
        &pipe,
        &[
            u.buffer().as_entire_buffer_binding(),
            img,
            parent.binding(),
            roots.binding(),
        ],
    );
    rec.run("components_roots", &[(pipe, bind, tiles)]);
    rec.submit()?;
    let roots: Vec<u32> = roots
        .download(gpu)?
        .into_iter()
        .map(u32::from_le_bytes)
        .collect();
    Ok(number(&roots, w))
}

/// Labels in the raster order of the roots, and the labels' statistics.
fn number(roots: &[u32], w: u32) -> Components {
    const NONE: u32 = u32::MAX;
    let mut label_of_root = std::collections::HashMap::new();
    let mut labels = Vec::with_capacity(roots.len());
    // Per label: left, top, right, bottom, area, sum x, sum y.
    let mut acc: Vec<(i32, i32, i32, i32, i64, f64, f64)> =
        vec![(i32::MAX, i32::MAX, i32::MIN, i32::MIN, 0, 0.0, 0.0)];
    for (i, &r) in roots.iter().enumerate() {
        let (x, y) = ((i as u32 % w) as i32, (i as u32 / w) as i32);
        let label = if r == NONE {
            0
        } else {
            // A root is its component's first pixel: met first at itself.
            *label_of_root.entry(r).or_insert_with(|| {
                acc.push((i32::MAX, i32::MAX, i32::MIN, i32::MIN, 0, 0.0, 0.0));
                acc.len() as u32 - 1
            })
        };
        labels.push(label);
        let a = &mut acc[label as usize];
        a.0 = a.0.min(x);
        a.1 = a.1.min(y);
        a.2 = a.2.max(x);
        a.3 = a.3.max(y);
        a.4 += 1;
        a.5 += f64::from(x);
        a.6 += f64::from(y);
    }
    let (stats, centroids) = acc
        .iter()
        .map(|&(l, t, r, b, area, sx, sy)| {
            if area == 0 {
                let none = ComponentStats {
                    left: -1,
                    top: i32::MAX,
                    width: 0,
                    height: 0,
                    area: 0,
                };
                (none, [f64::NAN, f64::NAN])
            } else {
                let s = ComponentStats {
                    left: l,
                    top: t,
                    width: r - l + 1,
                    height: b - t + 1,
                    area: area as i32,
                };
                (s, [sx / area as f64, sy / area as f64])
            }
        })
        .unzip();
    Components {
        count: acc.len() as u32,
        labels,
        stats,
        centroids,
    }
}

/// The kernels of connected components, for naga validation.
pub(crate) fn kernel_specs() -> Vec<(Kernel, Spec)> {
    [
        Kernel::ComponentsInit,
        Kernel::ComponentsLink,
        Kernel::ComponentsRoots,
    ]
    .into_iter()
    .map(|k| (k, Spec::plain()))
    .collect()
}
