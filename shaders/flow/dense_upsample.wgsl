// Dense Lucas-Kanade, between levels: the coarser level's flow, sampled bilinearly at each
// finer pixel's position x / 2 (pyrDown keeps the even pixels) and doubled.

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    let xi = clamp(x, 0, i32(params.src_w) - 1);
    let yi = clamp(y, 0, i32(params.src_h) - 1);
    return src[u32(yi) * params.src_w + u32(xi)].xy;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.dst_w || gid.y >= params.dst_h) {
        return;
    }
    // x / 2 = floor(x / 2) + t, in integers (no float-to-int conversion).
    let t = vec2<f32>(f32(gid.x & 1u), f32(gid.y & 1u)) * 0.5;
    let x = i32(gid.x >> 1u);
    let y = i32(gid.y >> 1u);
    let f = mix(mix(at(x, y), at(x + 1, y), t.x), mix(at(x, y + 1), at(x + 1, y + 1), t.x), t.y);
    dst[gid.y * params.dst_w + gid.x] = vec4<f32>(2.0 * f, 0.0, 0.0);
}
