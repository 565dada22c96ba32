// Dense inverse search: a pyramid level rounded to integers 0..255 in place, as OpenCV's 8-bit
// INTER_AREA levels are (saturated): `half_up` 1 rounds halves up (halving, (sum + 2) >> 2), 0 to even
// (the other ratios' cvRound).

struct Params {
    count: u32,
    half_up: u32,
    row: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> img: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row + gid.x;
    if (i >= params.count) {
        return;
    }
    let v = img[i];
    img[i] = clamp(select(round(v), floor(v + 0.5), params.half_up != 0u), 0.0, 255.0);
}
