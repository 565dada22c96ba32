// Per-pixel blend by a grey weight image: dst = m a + (1 - m) b, m read from `mask` (one f32
// per pixel, four to a vec4 as grey images are stored), applied to every channel.

struct Params {
    count: u32,
    row_stride: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> other: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> mask: array<vec4<f32>>;

fn other_load(i: u32) -> Px {
    if (PX_CHANNELS == 1u) {
        return px_from_vec4(vec4<f32>(other[i >> 2u][i & 3u]));
    }
    return px_from_vec4(other[i]);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let m = mask[i >> 2u][i & 3u];
    px_store(i, m * px_load(i) + (1.0 - m) * other_load(i));
}
