// Disparity to depth: Z = f B / (d + doffs) (Middlebury's convention: f in pixels, baseline B
// in the unit wanted for Z, doffs the principal points' x difference). Invalid disparities,
// and any with d + doffs <= 0, give +inf.

struct Params {
    count: u32,
    row_stride: u32,
    focal_baseline: f32,
    doffs: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> disp: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

#import float_bits

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let d = disp[i] + params.doffs;
    var z = f32_inf();
    if (!is_pos_inf(disp[i]) && d > 0.0) {
        z = params.focal_baseline / d;
    }
    dst[i] = z;
}
