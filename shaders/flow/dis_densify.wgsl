// Dense inverse search, densification: each pixel's flow is the mean of the flows of the
// patches that cover it, weighted by how well each explains the pixel: 1 / max(1, |J(x + v) -
// I0(x)|) with J bilinear at the position clamped into the frame (OpenCV's rule; pixels past
// the last patch column or row take the last ones).
#import border
#import dis_packed

struct Params {
    width: u32,
    height: u32,
    ws: u32,
    hs: u32,
    psz: i32,
    stride: i32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (Ix, Iy, I0) of the previous frame, packed (flow/dis_grad).
@group(0) @binding(1) var<storage, read> prev: array<u32>;
@group(0) @binding(2) var<storage, read> next_img: array<f32>;
@group(0) @binding(3) var<storage, read> sparse: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

// The patches (first, last) along one axis that cover pixel p.
fn covering(p: i32, count: i32) -> vec2<i32> {
    let last = min(floor_div(p, params.stride), count - 1);
    var first = 0;
    if (p >= params.psz) {
        first = floor_div(p - params.psz, params.stride) + 1;
    }
    return vec2<i32>(min(first, last), last);
}

fn next_at(x: i32, y: i32) -> f32 {
    return next_img[u32(y) * params.width + u32(x)];
}

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let i0 = dis_unpack(prev[gid.y * params.width + gid.x]).z;
    let rows = covering(y, i32(params.hs));
    let cols = covering(x, i32(params.ws));
    let hi = vec2<f32>(f32(params.width) - 1.001, f32(params.height) - 1.001);
    var acc = vec3<f32>(0.0);
    for (var is = rows.x; is <= rows.y; is++) {
        for (var js = cols.x; js <= cols.y; js++) {
            let v = sparse[u32(is) * params.ws + u32(js)].xy;
            let m = clamp(vec2<f32>(f32(x), f32(y)) + v, vec2<f32>(0.0), hi);
            let l = floor(m);
            let f = m - l;
            let xl = exact_int(l.x);
            let yl = exact_int(l.y);
            let j = (1.0 - f.y) * ((1.0 - f.x) * next_at(xl, yl) + f.x * next_at(xl + 1, yl))
                + f.y * ((1.0 - f.x) * next_at(xl, yl + 1) + f.x * next_at(xl + 1, yl + 1));
            let coef = 1.0 / max(1.0, abs(j - i0));
            acc += vec3<f32>(coef * v, coef);
        }
    }
    dst[gid.y * params.width + gid.x] = acc.xy / acc.z;
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
