//! The kernel registry: every WGSL compute kernel of gpucv, its source, its specialisations,
//! and the preprocessor that resolves `#import` lines against `shaders/shared/` and repeats
//! `#unroll` blocks with literal indices.
//!
//! A kernel is specialised by text injected before its source: the pixel type (`Px`, from
//! `shared/pixel_*.wgsl`) and typed constants such as a tile size. Each (kernel, specialisation)
//! pair compiles to one pipeline per context, labelled `gpucv.<kernel>`.

use crate::error::{Error, Result};

macro_rules! kernels {
    ($( $variant:ident => $path:literal ),* $(,)?) => {
        /// Identifies one WGSL kernel (one file under `shaders/`).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum Kernel {
            $(
                #[doc = concat!("`shaders/", $path, ".wgsl`")]
                $variant,
            )*
        }

        impl Kernel {
            /// Every kernel, for validation and benchmarks.
            pub const ALL: &'static [Kernel] = &[$(Kernel::$variant),*];

            /// Path under `shaders/` without the extension, e.g. `filter/separable`.
            pub fn name(self) -> &'static str {
                match self { $(Kernel::$variant => $path),* }
            }

            /// The kernel's WGSL source as written (imports unresolved).
            pub fn source(self) -> &'static str {
                match self { $(Kernel::$variant => include_str!(concat!("../shaders/", $path, ".wgsl"))),* }
            }
        }
    };
}

kernels! {
    CopyVec4 => "util/copy_vec4",
    UnpackRgba8 => "color/unpack_rgba8",
    PackRgba8 => "color/pack_rgba8",
    RgbaToGray => "color/rgba_to_gray",
    Rgba8ToGray => "color/rgba8_to_gray",
    Filter2d => "filter/filter2d",
    Filter2dStream => "filter/filter2d_stream",
    Separable => "filter/separable",
    SeparableStream => "filter/separable_stream",
    Median => "filter/median",
    MedianStream => "filter/median_stream",
    Bilateral => "filter/bilateral",
    FftAxisPass => "fft/axis_pass",
    FftPad => "fft/pad",
    FftSpectrumMul => "fft/spectrum_mul",
    FftSpectrumMask => "fft/spectrum_mask",
    FftSpectrumView => "fft/spectrum_view",
    FftPhaseSwap => "fft/phase_swap",
    GradientPolar => "gradient/polar",
    PyrDown => "pyramid/pyr_down",
    PyrDownStream => "pyramid/pyr_down_stream",
    PyrUp => "pyramid/pyr_up",
    Resize => "geometry/resize",
    ResizeLinearStream => "geometry/resize_linear_stream",
    Warp => "geometry/warp",
    Mix => "util/mix",
    CannyNms => "edges/canny_nms",
    CannyLink => "edges/canny_link",
    CannyMark => "edges/canny_mark",
    CannyOutput => "edges/canny_output",
    RansacHypotheses => "geometry/ransac_hypotheses",
    RansacScore => "geometry/ransac_score",
    FundamentalHypotheses => "geometry/fundamental_hypotheses",
    FundamentalScore => "geometry/fundamental_score",
    EssentialScore => "geometry/essential_score",
    EssentialHypotheses => "geometry/essential_hypotheses",
    MatchCorrelate => "matching/correlate",
    MatchRowBlocks => "matching/row_blocks",
    MatchRowSums => "matching/row_sums",
    MatchRowSumsGroup => "matching/row_sums_group",
    MatchColBlocks => "matching/col_blocks",
    MatchScore => "matching/score",
    MatchScoreGroup => "matching/score_group",
    KnnMatch => "matching/knn_match",
    KnnMerge => "matching/knn_merge",
    StereoCensus => "stereo/census",
    StereoCensusStream => "stereo/census_stream",
    StereoCosts => "stereo/costs",
    StereoAggregate => "stereo/aggregate",
    StereoAggregateLanes => "stereo/aggregate_lanes",
    StereoSelect => "stereo/select",
    StereoAggregateChoose => "stereo/aggregate_choose",
    StereoSelectLanes => "stereo/select_lanes",
    StereoRefine => "stereo/refine",
    StereoFill => "stereo/fill",
    StereoFillGroup => "stereo/fill_group",
    StereoDepth => "stereo/depth",
    StereoColormap => "stereo/colormap",
    KmeansAssign => "cluster/kmeans_assign",
    KmeansReduce => "cluster/kmeans_reduce",
    ComponentsInit => "cluster/components_init",
    ComponentsLink => "cluster/components_link",
    ComponentsRoots => "cluster/components_roots",
    MeanShiftFilter => "cluster/meanshift_filter",
    MeanShiftLevel => "cluster/meanshift_level",
    MeanShiftLink => "cluster/meanshift_link",
    PcaGemm => "pca/gemm",
    CornerSubPix => "calib/corner_subpix",
    HoughPoints => "hough/lines_points",
    HoughVote => "hough/lines_vote",
    HoughVoteRows => "hough/lines_vote_rows",
    HoughPeaks => "hough/lines_peaks",
    HoughCirclesVote => "hough/circles_vote",
    HoughCirclesCentres => "hough/circles_centres",
    CornerResponse => "features/corner_response",
    CornerCandidates => "features/corner_candidates",
    SiftDog => "features/sift_dog",
    SiftExtrema => "features/sift_extrema",
    SiftRefine => "features/sift_refine",
    SiftDescribe => "features/sift_describe",
    SiftLayerIndex => "features/sift_layer_index",
    SiftOrientLane => "features/sift_orient_lane",
    SiftDescriptorLane => "features/sift_descriptor_lane",
    OrbFast => "features/orb_fast",
    OrbFastStream => "features/orb_fast_stream",
    OrbCandidates => "features/orb_candidates",
    OrbCandidatesStream => "features/orb_candidates_stream",
    OrbHarris => "features/orb_harris",
    OrbDescribe => "features/orb_describe",
    StitchAccumulate => "stitch/accumulate",
    StitchNormalize => "stitch/normalize",
    StitchSeam => "stitch/seam",
    StitchSurfaceMap => "stitch/surface_map",
    LkSparse => "flow/lk_sparse",
    LkSparseGroup => "flow/lk_sparse_group",
    DenseGrad => "flow/dense_grad",
    DenseGradStream => "flow/dense_grad_stream",
    DenseRows => "flow/dense_rows",
    DenseBox => "flow/dense_box",
    DenseCols => "flow/dense_cols",
    DenseUpsample => "flow/dense_upsample",
    FlowColor => "flow/flow_color",
    DisGrad => "flow/dis_grad",
    DisRound => "flow/dis_round",
    DisShrink => "flow/dis_shrink",
    DisSearch => "flow/dis_search",
    DisSearchGroup => "flow/dis_search_group",
    DisNextBytes => "flow/dis_next_bytes",
    DisDensify => "flow/dis_densify",
    DisUpsample => "flow/dis_upsample",
    VarWarp => "flow/var_warp",
    VarDerivs => "flow/var_derivs",
    VarTerms => "flow/var_terms",
    VarSor => "flow/var_sor",
    VarSorStream => "flow/var_sor_stream",
}

/// Shared WGSL, imported by name with `#import NAME`.
const SHARED: &[(&str, &str)] = &[
    ("border", include_str!("../shaders/shared/border.wgsl")),
    ("cubic", include_str!("../shaders/shared/cubic.wgsl")),
    (
        "census_bit",
        include_str!("../shaders/shared/census_bit.wgsl"),
    ),
    (
        "float_bits",
        include_str!("../shaders/shared/float_bits.wgsl"),
    ),
    ("image", include_str!("../shaders/shared/image.wgsl")),
    ("load_src", include_str!("../shaders/shared/load_src.wgsl")),
    (
        "filter2d_bindings",
        include_str!("../shaders/shared/filter2d_bindings.wgsl"),
    ),
    (
        "median_network",
        include_str!("../shaders/shared/median_network.wgsl"),
    ),
    (
        "row_filter",
        include_str!("../shaders/shared/row_filter.wgsl"),
    ),
    (
        "lk_common",
        include_str!("../shaders/shared/lk_common.wgsl"),
    ),
    (
        "dis_packed",
        include_str!("../shaders/shared/dis_packed.wgsl"),
    ),
    (
        "dis_search",
        include_str!("../shaders/shared/dis_search.wgsl"),
    ),
    (
        "ransac_count",
        include_str!("../shaders/shared/ransac_count.wgsl"),
    ),
    (
        "workgroup_sum",
        include_str!("../shaders/shared/workgroup_sum.wgsl"),
    ),
    (
        "var_refine",
        include_str!("../shaders/shared/var_refine.wgsl"),
    ),
    (
        "lanes_subgroup",
        include_str!("../shaders/shared/lanes_subgroup.wgsl"),
    ),
    (
        "lanes_workgroup",
        include_str!("../shaders/shared/lanes_workgroup.wgsl"),
    ),
    ("sgm_path", include_str!("../shaders/shared/sgm_path.wgsl")),
    (
        "sgm_recurrence",
        include_str!("../shaders/shared/sgm_recurrence.wgsl"),
    ),
    (
        "sgm_choice",
        include_str!("../shaders/shared/sgm_choice.wgsl"),
    ),
    ("sgm_pick", include_str!("../shaders/shared/sgm_pick.wgsl")),
    (
        "sgm_winner",
        include_str!("../shaders/shared/sgm_winner.wgsl"),
    ),
    ("knn_rank", include_str!("../shaders/shared/knn_rank.wgsl")),
    (
        "sift_points",
        include_str!("../shaders/shared/sift_points.wgsl"),
    ),
    (
        "fast_atan",
        include_str!("../shaders/shared/fast_atan.wgsl"),
    ),
    (
        "fast_score",
        include_str!("../shaders/shared/fast_score.wgsl"),
    ),
    (
        "sift_samples",
        include_str!("../shaders/shared/sift_samples.wgsl"),
    ),
    (
        "match_window",
        include_str!("../shaders/shared/match_window.wgsl"),
    ),
    (
        "match_row_sums",
        include_str!("../shaders/shared/match_row_sums.wgsl"),
    ),
    (
        "match_score",
        include_str!("../shaders/shared/match_score.wgsl"),
    ),
    (
        "resize_common",
        include_str!("../shaders/shared/resize_common.wgsl"),
    ),
    (
        "scharr_bindings",
        include_str!("../shaders/shared/scharr_bindings.wgsl"),
    ),
    (
        "union_find",
        include_str!("../shaders/shared/union_find.wgsl"),
    ),
    (
        "pixel_gray",
        include_str!("../shaders/shared/pixel_gray.wgsl"),
    ),
    (
        "pixel_rgba",
        include_str!("../shaders/shared/pixel_rgba.wgsl"),
    ),
];

/// The pixel type a kernel is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PixelKind {
    /// The kernel declares its own element types.
    None,
    /// `Px = f32`.
    Gray,
    /// `Px = vec4<f32>`.
    Rgba,
}

/// A constant injected into a kernel's source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SpecValue {
    /// `const NAME: u32 = v;`
    U32(u32),
    /// `const NAME: i32 = v;`
    I32(i32),
}

/// A specialisation of a kernel: its pixel type, injected constants, and the shared modules
/// that its variant imports under a common name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Spec {
    /// Pixel type.
    pub px: PixelKind,
    /// Constants, in the order they are injected.
    pub consts: Vec<(&'static str, SpecValue)>,
    /// `#import ALIAS` resolves to the shared module `MODULE` (e.g. `lanes` to
    /// `lanes_subgroup` or `lanes_workgroup`): one kernel source, several variants.
    pub imports: Vec<(&'static str, &'static str)>,
}

impl Spec {
    /// No pixel type, no constants.
    pub fn plain() -> Spec {
        Spec {
            px: PixelKind::None,
            consts: Vec::new(),
            imports: Vec::new(),
        }
    }

    /// The given pixel type, no constants.
    pub fn px(px: PixelKind) -> Spec {
        Spec {
            px,
            consts: Vec::new(),
            imports: Vec::new(),
        }
    }

    /// Adds a constant.
    pub fn with(mut self, name: &'static str, value: SpecValue) -> Spec {
        self.consts.push((name, value));
        self
    }

    /// Resolves `#import alias` to the shared module `module`.
    pub fn with_import(mut self, alias: &'static str, module: &'static str) -> Spec {
        self.imports.push((alias, module));
        self
    }
}

/// WGSL after preprocessing, with a map from each output line to its origin.
#[derive(Debug)]
pub struct Preprocessed {
    /// The complete module source.
    pub source: String,
    origins: Vec<(String, usize)>,
    /// The entry point's workgroup size, once validated.
    pub workgroup_size: [u32; 3],
    /// Group-0 bindings that a dispatch writes (read-write storage), by binding number; the
    /// others are read. Filled in by [`validate`].
    pub written: Vec<u32>,
}

impl Preprocessed {
    /// `file:line` of a 1-based line of [`Preprocessed::source`].
    pub fn origin(&self, line: usize) -> String {
        match self.origins.get(line.wrapping_sub(1)) {
            Some((file, l)) => format!("{file}:{l}"),
            None => format!("<generated>:{line}"),
        }
    }
}

/// Resolves imports and injects the specialisation.
pub fn preprocess(kernel: Kernel, spec: &Spec) -> Result<Preprocessed> {
    let mut out = Preprocessed {
        source: String::new(),
        origins: Vec::new(),
        workgroup_size: [1; 3],
        written: Vec::new(),
    };
    for (name, value) in &spec.consts {
        let line = match value {
            SpecValue::U32(v) => format!("const {name}: u32 = {v}u;"),
            SpecValue::I32(v) => format!("const {name}: i32 = {v};"),
        };
        out.source.push_str(&line);
        out.source.push('\n');
        out.origins
            .push((format!("<specialisation of {}>", kernel.name()), 1));
    }
    let mut ctx = Context {
        out: &mut out,
        imported: Vec::new(),
        kernel,
        spec,
        consts: Vec::new(),
    };
    match spec.px {
        PixelKind::None => {}
        PixelKind::Gray => include(&mut ctx, "pixel_gray")?,
        PixelKind::Rgba => include(&mut ctx, "pixel_rgba")?,
    }
    append(
        &mut ctx,
        &format!("shaders/{}.wgsl", kernel.name()),
        kernel.source(),
    )?;
    Ok(out)
}

struct Context<'a, 'o> {
    out: &'o mut Preprocessed,
    imported: Vec<&'a str>,
    kernel: Kernel,
    spec: &'a Spec,
    /// Integer `const`s of the source so far that `#unroll` expressions may use.
    consts: Vec<(String, i64)>,
}

fn include<'a>(ctx: &mut Context<'a, '_>, name: &'a str) -> Result<()> {
    let kernel = ctx.kernel;
    let name = ctx
        .spec
        .imports
        .iter()
        .find(|(alias, _)| *alias == name)
        .map_or(name, |&(_, module)| module);
    if ctx.imported.contains(&name) {
        return Ok(());
    }
    let Some(&(_, text)) = SHARED.iter().find(|(n, _)| *n == name) else {
        return Err(Error::Shader {
            kernel: kernel.name().into(),
            location: "import".into(),
            message: format!("unknown import `{name}` (shared modules live in shaders/shared/)"),
        });
    };
    ctx.imported.push(name);
    append(ctx, &format!("shaders/shared/{name}.wgsl"), text)
}

fn append<'a>(ctx: &mut Context<'a, '_>, file: &str, text: &'a str) -> Result<()> {
    let lines: Vec<&'a str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let trimmed = line.trim();
        if let Some(name) = trimmed.strip_prefix("#import ") {
            include(ctx, name.trim())?;
        } else if trimmed.starts_with("#unroll ") {
            let end = unroll_end(ctx, file, &lines, i)?;
            let body: Vec<(usize, String)> = (i + 1..end)
                .map(|j| (j + 1, lines[j].to_string()))
                .collect();
            unroll(ctx, file, i + 1, trimmed, &body, &mut Vec::new())?;
            i = end;
        } else if trimmed == "#end_unroll" {
            return Err(shader_error(
                ctx,
                file,
                i + 1,
                "`#end_unroll` without `#unroll`",
            ));
        } else {
            note_const(ctx, trimmed);
            ctx.out.source.push_str(line);
            ctx.out.source.push('\n');
            ctx.out.origins.push((file.to_string(), i + 1));
        }
        i += 1;
    }
    Ok(())
}

/// Records `const NAME: u32 = EXPR;` (or i32) when EXPR is an expression [`eval`] knows.
fn note_const(ctx: &mut Context<'_, '_>, line: &str) {
    let Some(rest) = line.strip_prefix("const ") else {
        return;
    };
    let Some((name, rest)) = rest.split_once(':') else {
        return;
    };
    let Some((ty, expr)) = rest.split_once('=') else {
        return;
    };
    if !matches!(ty.trim(), "u32" | "i32") {
        return;
    }
    let Some(expr) = expr.trim().strip_suffix(';') else {
        return;
    };
    if let Some(v) = eval(ctx, expr, &[]) {
        ctx.consts.push((name.trim().to_string(), v));
    }
}

fn shader_error(ctx: &Context<'_, '_>, file: &str, line: usize, message: &str) -> Error {
    Error::Shader {
        kernel: ctx.kernel.name().into(),
        location: format!("{file}:{line}"),
        message: message.into(),
    }
}

/// The index of the `#end_unroll` that closes the `#unroll` at `start` (nesting counted).
fn unroll_end<L: AsRef<str>>(
    ctx: &Context<'_, '_>,
    file: &str,
    lines: &[L],
    start: usize,
) -> Result<usize> {
    let mut depth = 0usize;
    for (j, line) in lines.iter().enumerate().skip(start) {
        let t = line.as_ref().trim();
        if t.starts_with("#unroll ") {
            depth += 1;
        } else if t == "#end_unroll" {
            depth -= 1;
            if depth == 0 {
                return Ok(j);
            }
        }
    }
    Err(shader_error(
        ctx,
        file,
        start + 1,
        "`#unroll` without `#end_unroll`",
    ))
}

/// `#unroll NAME COUNT`: the lines up to the matching `#end_unroll`, once for each NAME in
/// 0..COUNT, with every `{expression}` over the unrolled names (and the constants [`eval`]
/// knows) replaced by its value. COUNT is such an expression too (braces optional).
/// Nested unrolls see the names of the enclosing ones. Indices that are literals let a
/// driver keep a private array in registers, where a loop it does not unroll would index it
/// dynamically (lavapipe then spills it and reads it one lane at a time).
fn unroll(
    ctx: &mut Context<'_, '_>,
    file: &str,
    line: usize,
    directive: &str,
    body: &[(usize, String)],
    vars: &mut Vec<(String, i64)>,
) -> Result<()> {
    let rest = directive["#unroll ".len()..].trim();
    let Some((name, count)) = rest.split_once(char::is_whitespace) else {
        return Err(shader_error(
            ctx,
            file,
            line,
            "`#unroll NAME COUNT` needs a name and a count",
        ));
    };
    let count = count.trim().trim_start_matches('{').trim_end_matches('}');
    let count = eval(ctx, count, vars).ok_or_else(|| {
        shader_error(
            ctx,
            file,
            line,
            &format!("the count `{count}` of `#unroll` is not a constant expression"),
        )
    })?;
    for value in 0..count.max(0) {
        vars.push((name.to_string(), value));
        let mut k = 0;
        while k < body.len() {
            let (origin, text) = &body[k];
            let trimmed = text.trim();
            if trimmed.starts_with("#unroll ") {
                let end = unroll_end(ctx, file, &body.iter().map(|b| &b.1).collect::<Vec<_>>(), k)?;
                unroll(ctx, file, *origin, trimmed, &body[k + 1..end], vars)?;
                k = end + 1;
                continue;
            }
            if trimmed.starts_with("#import ") {
                return Err(shader_error(
                    ctx,
                    file,
                    *origin,
                    "`#import` inside `#unroll`",
                ));
            }
            ctx.out.source.push_str(&substitute(ctx, text, vars));
            ctx.out.source.push('\n');
            ctx.out.origins.push((file.to_string(), *origin));
            k += 1;
        }
        vars.pop();
    }
    Ok(())
}

/// Replaces each `{expression}` of `text` that [`eval`] accepts by its value; other braces
/// (WGSL blocks) stay as they are.
fn substitute(ctx: &Context<'_, '_>, text: &str, vars: &[(String, i64)]) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        match after.find(['{', '}']) {
            Some(close) if after.as_bytes()[close] == b'}' => {
                if let Some(v) = eval(ctx, &after[..close], vars) {
                    out.push_str(&v.to_string());
                    rest = &after[close + 1..];
                    continue;
                }
                out.push('{');
                rest = after;
            }
            _ => {
                out.push('{');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// An integer expression of `+ - * / %` (usual precedence, parentheses) over literals (`u` and
/// `i` suffixes allowed), the unrolled names, the specialisation's constants and the integer
/// `const`s declared before; `None` when it is anything else.
fn eval(ctx: &Context<'_, '_>, expr: &str, vars: &[(String, i64)]) -> Option<i64> {
    let mut tokens = Vec::new();
    let mut chars = expr.char_indices().peekable();
    while let Some(&(i, c)) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c.is_ascii_alphanumeric() || c == '_' {
            let mut j = i;
            while let Some(&(k, c)) = chars.peek() {
                if c.is_ascii_alphanumeric() || c == '_' {
                    j = k + c.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            tokens.push(&expr[i..j]);
        } else if "+-*/%()".contains(c) {
            tokens.push(&expr[i..i + 1]);
            chars.next();
        } else {
            return None;
        }
    }
    let value = |t: &str| -> Option<i64> {
        let digits = t.strip_suffix(['u', 'i']).unwrap_or(t);
        if let Ok(v) = digits.parse::<i64>() {
            return Some(v);
        }
        if let Some(&(_, v)) = vars.iter().rev().find(|(n, _)| n == t) {
            return Some(v);
        }
        if let Some(&(_, v)) = ctx.consts.iter().find(|(n, _)| n == t) {
            return Some(v);
        }
        ctx.spec
            .consts
            .iter()
            .find(|(n, _)| *n == t)
            .map(|(_, v)| match v {
                SpecValue::U32(v) => i64::from(*v),
                SpecValue::I32(v) => i64::from(*v),
            })
    };
    fn sum(t: &[&str], pos: &mut usize, value: &dyn Fn(&str) -> Option<i64>) -> Option<i64> {
        let mut acc = product(t, pos, value)?;
        while let Some(&op) = t.get(*pos) {
            if op != "+" && op != "-" {
                break;
            }
            *pos += 1;
            let rhs = product(t, pos, value)?;
            acc = if op == "+" {
                acc.checked_add(rhs)?
            } else {
                acc.checked_sub(rhs)?
            };
        }
        Some(acc)
    }
    fn product(t: &[&str], pos: &mut usize, value: &dyn Fn(&str) -> Option<i64>) -> Option<i64> {
        let mut acc = atom(t, pos, value)?;
        while let Some(&op) = t.get(*pos) {
            if op != "*" && op != "/" && op != "%" {
                break;
            }
            *pos += 1;
            let rhs = atom(t, pos, value)?;
            acc = match op {
                "*" => acc.checked_mul(rhs)?,
                "/" => acc.checked_div(rhs)?,
                _ => acc.checked_rem(rhs)?,
            };
        }
        Some(acc)
    }
    fn atom(t: &[&str], pos: &mut usize, value: &dyn Fn(&str) -> Option<i64>) -> Option<i64> {
        let tok = *t.get(*pos)?;
        *pos += 1;
        match tok {
            "(" => {
                let v = sum(t, pos, value)?;
                (t.get(*pos) == Some(&")")).then(|| *pos += 1)?;
                Some(v)
            }
            "-" => atom(t, pos, value)?.checked_neg(),
            _ => value(tok),
        }
    }
    if tokens.is_empty() {
        return None;
    }
    let mut pos = 0;
    let v = sum(&tokens, &mut pos, &value)?;
    (pos == tokens.len()).then_some(v)
}

/// Parses and validates a kernel specialisation with naga; errors name the file and line.
/// Returns the preprocessed source that was validated.
pub fn validate(kernel: Kernel, spec: &Spec) -> Result<Preprocessed> {
    let pre = preprocess(kernel, spec)?;
    let module = naga::front::wgsl::parse_str(&pre.source).map_err(|e| {
        let location = e
            .location(&pre.source)
            .map(|l| pre.origin(l.line_number as usize))
            .unwrap_or_else(|| "?".into());
        Error::Shader {
            kernel: kernel.name().into(),
            location,
            message: e.message().to_string(),
        }
    })?;
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default() | naga::valid::Capabilities::SUBGROUP,
    );
    validator.validate(&module).map_err(|e| {
        let location = e
            .location(&pre.source)
            .map(|l| pre.origin(l.line_number as usize))
            .unwrap_or_else(|| "?".into());
        Error::Shader {
            kernel: kernel.name().into(),
            location,
            message: {
                // The error and its causes ("Entry point main is invalid: ... Expression [9]
                // is invalid: ..."), so that the message says what is wrong.
                let mut message = e.as_inner().to_string();
                let mut cause = std::error::Error::source(e.as_inner());
                while let Some(c) = cause {
                    message += &format!(": {c}");
                    cause = c.source();
                }
                message
            },
        }
    })?;
    let mut pre = pre;
    if let Some(ep) = module.entry_points.iter().find(|e| e.name == "main") {
        pre.workgroup_size = ep.workgroup_size;
    }
    for (_, var) in module.global_variables.iter() {
        if let (Some(b), naga::AddressSpace::Storage { access }) = (&var.binding, var.space) {
            if access.contains(naga::StorageAccess::STORE) {
                pre.written.push(b.binding);
            }
        }
    }
    Ok(pre)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the preprocessor over `text` as if it were a kernel's source.
    fn expand(text: &'static str, spec: &Spec) -> Result<String> {
        let mut out = Preprocessed {
            source: String::new(),
            origins: Vec::new(),
            workgroup_size: [1; 3],
            written: Vec::new(),
        };
        let mut ctx = Context {
            out: &mut out,
            imported: Vec::new(),
            kernel: Kernel::CopyVec4,
            spec,
            consts: Vec::new(),
        };
        append(&mut ctx, "test.wgsl", text)?;
        Ok(out.source)
    }

    #[test]
    fn unroll_repeats_with_literal_indices() {
        let spec = Spec::plain().with("N", SpecValue::U32(3));
        let text = "const M: u32 = N * 2u;\n#unroll i N - 1\na[{i + 1}] = b[{(i + M) % 4}] + c{i};\n#end_unroll\nif (x) {return;}";
        let got = expand(text, &spec).unwrap();
        assert_eq!(
            got,
            "const M: u32 = N * 2u;\na[1] = b[2] + c0;\na[2] = b[3] + c1;\nif (x) {return;}\n"
        );
        // Nested: the inner count and body see the outer name; a count of 0 emits nothing.
        let text = "#unroll i 2\n#unroll j i + 1\n{i}{j} {i * 10 - j}\n#end_unroll\n#end_unroll\n#unroll k 0\nnever\n#end_unroll";
        assert_eq!(expand(text, &spec).unwrap(), "00 0\n10 10\n11 9\n");
    }

    #[test]
    fn unroll_errors_name_the_line() {
        let spec = Spec::plain();
        for (text, want) in [
            ("x\n#unroll i 4\ny", "test.wgsl:2"),
            ("#end_unroll", "test.wgsl:1"),
            (
                "#unroll i UNKNOWN\n#end_unroll",
                "not a constant expression",
            ),
            ("#unroll i\n#end_unroll", "needs a name and a count"),
            (
                "#unroll i 2\n#import border\n#end_unroll",
                "`#import` inside `#unroll`",
            ),
        ] {
            let err = expand(text, &spec).unwrap_err().to_string();
            assert!(err.contains(want), "{text:?}: {err}");
        }
    }
}
