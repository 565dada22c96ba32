// Mean-shift filtering's pyramid levels: a level that pyramid/pyr_down or pyr_up made
// (four f32 channels, exactly OpenCV's fixed-point sum over its divisor) as packed RGBA8,
// rounded half up as OpenCV's 8-bit pyrDown / pyrUp round ((sum + half) >> shift), alpha 255.

struct Params {
    count: u32,
    row: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row + gid.x;
    if (i >= params.count) {
        return;
    }
    let v = vec4<u32>(clamp(floor(src[i] + vec4<f32>(0.5)), vec4<f32>(0.0), vec4<f32>(255.0)));
    dst[i] = v.x | (v.y << 8u) | (v.z << 16u) | (255u << 24u);
}
