// What the two choices of SGM that read S share (`stereo/select`, one invocation per row, and
// `stereo/select_lanes`, the disparities of a pixel across lanes): the parameters and the
// output bindings. Each declares S (binding 1) as it reads it.
#import float_bits
#import sgm_winner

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

