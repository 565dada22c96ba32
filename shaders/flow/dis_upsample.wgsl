// Dense inverse search, between levels and at the end: a flow field (u, v) resized bilinearly
// (cv2.resize's INTER_LINEAR: pixel centres, taps clamped to the edge) and multiplied by
// `factor`. The field is `flow + delta` (the variational refinement's increment; `has_delta`
// 0 leaves it out), written as (u, v, 0, 0).

#import border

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
    let x = exact_int(q.x);
    let y = exact_int(q.y);
    let f = mix(mix(at(x, y), at(x + 1, y), t.x), mix(at(x, y + 1), at(x + 1, y + 1), t.x), t.y);
    dst[gid.y * params.dst_w + gid.x] = vec4<f32>(params.factor * f, 0.0, 0.0);
}

// Where the frame is exactly STEP times the field (STEP a power of two up to SEG: the levels
// of even-sized frames), EXACT is 1 and the SEG pixels of a row segment share their taps:
// pixel x0 + k reads columns x0 / STEP - 1 + (2k + 1 + STEP) / (2 STEP) and the one after
// it, with the fraction of the general path (computed the same way, so the values are the
// same). The NC columns of the two source rows are read once per segment instead of four
// taps a pixel (lavapipe pays per loaded word, per lane).
const NC: u32 = (2u * (SEG - 1u) + 1u + STEP) / (2u * STEP) + 2u;

fn segment(gid: vec3<u32>) {
    let x0 = gid.x * SEG;
    if (x0 >= params.dst_w || gid.y >= params.dst_h) {
        return;
    }
    let py = (f32(gid.y) + 0.5) * params.scale_y - 0.5;
    let qy = floor(py);
    let ty = py - qy;
    let y0 = exact_int(qy);
    let m = i32(x0 / STEP) - 1;
    var top: array<vec2<f32>, NC>;
    var bottom: array<vec2<f32>, NC>;
#unroll c NC
    top[{c}] = at(m + {c}, y0);
    bottom[{c}] = at(m + {c}, y0 + 1);
#end_unroll
    let row = gid.y * params.dst_w;
#unroll k SEG
    {
        let x = x0 + {k}u;
        if (x < params.dst_w) {
            let px = (f32(x) + 0.5) * params.scale_x - 0.5;
            let tx = px - floor(px);
            let f = mix(
                mix(top[{(2 * k + 1 + STEP) / (2 * STEP)}], top[{(2 * k + 1 + STEP) / (2 * STEP) + 1}], tx),
                mix(bottom[{(2 * k + 1 + STEP) / (2 * STEP)}], bottom[{(2 * k + 1 + STEP) / (2 * STEP) + 1}], tx),
                ty,
            );
            dst[row + x] = vec4<f32>(params.factor * f, 0.0, 0.0);
        }
    }
#end_unroll
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (EXACT != 0u) {
        segment(id);
        return;
    }
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
