// What the two choices of SGM share (`stereo/select`, one invocation per row, and
// `stereo/select_lanes`, the disparities of a pixel across lanes): the parameters, the output
// bindings and the subpixel step. Each declares S (binding 1) as it reads it, and `s_at`.
#import float_bits

struct Params {
    width: u32,
    // First row of the band (S's row 0), first core row, core rows.
    y0: u32,
    core_y0: u32,
    core_rows: u32,
    d_min: i32,
    num_d: u32,
    // Disparities per pixel in S's layout (S holds them as u16 pairs).
    num_d2: u32,
    // 0 none, 1 parabola, 2 equiangular.
    subpixel: u32,
    uniqueness: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read_write> disp_l: array<f32>;
@group(0) @binding(3) var<storage, read_write> disp_r: array<f32>;

// The subpixel offset of the best disparity from the costs a, b, c at best - 1, best and
// best + 1: the parabola's vertex (subpixel 1) or the crossing of two lines of equal and
// opposite slope (2).
fn subpixel_offset(a: f32, b: f32, c: f32) -> f32 {
    var frac = 0.0;
    if (params.subpixel == 1u) {
        let den = a - 2.0 * b + c;
        if (den > 0.0) {
            frac = (a - c) / (2.0 * den);
        }
    } else {
        let den = 2.0 * (max(a, c) - b);
        if (den > 0.0) {
            frac = (a - c) / den;
        }
    }
    return frac;
}

// The disparities of left pixel x whose right pixel exists (0 <= x - d_min - d < width):
// [first, last], empty where last < first.
fn disparity_range(x: u32) -> vec2<i32> {
    let hi = i32(x) - params.d_min;
    let lo = i32(x) - params.d_min - i32(params.width) + 1;
    return vec2<i32>(max(lo, 0), min(hi, i32(params.num_d) - 1));
}
