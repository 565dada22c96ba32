// Dense inverse search, between levels and at the end: a flow field (u, v) resized bilinearly
// (cv2.resize's INTER_LINEAR: pixel centres, taps clamped to the edge) and multiplied by
// `factor`. The field is `flow + delta` (the variational refinement's increment; `has_delta`
// 0 leaves it out), written as (u, v, 0, 0).

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    scale_x: f32,
    scale_y: f32,
    factor: f32,
    has_delta: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> delta: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

fn at(x: i32, y: i32) -> vec2<f32> {
    let i = u32(clamp(y, 0, i32(params.src_h) - 1)) * params.src_w
        + u32(clamp(x, 0, i32(params.src_w) - 1));
    var f = flow[i];
    if (params.has_delta != 0u) {
        f += delta[i];
    }
    return f;
}

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.dst_w || gid.y >= params.dst_h) {
        return;
    }
    let p = (vec2<f32>(gid.xy) + 0.5) * vec2<f32>(params.scale_x, params.scale_y) - 0.5;
    let q = floor(p);
    let t = p - q;
    let x = i32(q.x);
    let y = i32(q.y);
    let f = mix(mix(at(x, y), at(x + 1, y), t.x), mix(at(x, y + 1), at(x + 1, y + 1), t.x), t.y);
    dst[gid.y * params.dst_w + gid.x] = vec4<f32>(params.factor * f, 0.0, 0.0);
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
