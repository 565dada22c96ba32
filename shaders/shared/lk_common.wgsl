// What the sparse Lucas-Kanade kernels share (`flow/lk_sparse`, one point per invocation, and
// `flow/lk_sparse_group`, one workgroup per point): the parameters, the bindings, and the
// previous frame's samples with OpenCV's padding.
#import border
#import float_bits

struct Params {
    width: u32,
    height: u32,
    count: u32,
    win_r: i32,
    max_iters: u32,
    // 1 at the coarsest level (start from the point itself), 0 below it.
    top: u32,
    // 1 at level 0 (the last).
    last: u32,
    // The CPU shape's invocations (each takes every `lanes`-th point); unused by the group
    // kernel.
    lanes: u32,
    // 2^-level: the points' scale at this level.
    scale: f32,
    eps: f32,
    min_eig: f32,
    _pad1: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> next_img: array<f32>;
// The previous frame's level with its Scharr derivatives (divided by 32, the true ones):
// (Ix, Iy, I, 0) per pixel (dense_grad.wgsl).
@group(0) @binding(2) var<storage, read> prev: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> points: array<vec2<f32>>;
// Per point: the tracked position at the last level done (that level's pixels), the status
// (1 tracked, 0 lost) and the error (mean |I - J| over the window at level 0).
@group(0) @binding(4) var<storage, read_write> state: array<vec4<f32>>;

fn index_of(x: i32, y: i32) -> u32 {
    let xi = u32(border_index(x, i32(params.width), BORDER_REFLECT101));
    let yi = u32(border_index(y, i32(params.height), BORDER_REFLECT101));
    return yi * params.width + xi;
}

// (Ix, Iy, I) of the previous frame at pixel (x, y): the image reflect-101 outside the frame,
// the gradient 0 there, as OpenCV pads its derivatives (the window then constrains the point
// by its pixels inside the frame only).
fn prev_at(x: i32, y: i32) -> vec3<f32> {
    let v = prev[index_of(x, y)];
    let out = x < 0 || y < 0 || x >= i32(params.width) || y >= i32(params.height);
    return vec3<f32>(select(v.xy, vec2<f32>(0.0), out), v.z);
}


// OpenCV's bounds on a point at level scale: its window's corner at least one window side
// before the frame and before its far edge (its padded pyramid).
fn outside_padding(pt: vec2<f32>, r: i32) -> bool {
    let w = f32(params.width);
    let h = f32(params.height);
    return pt.x < -f32(r + 1) || pt.y < -f32(r + 1) || pt.x >= w + f32(r) || pt.y >= h + f32(r);
}

// The smaller eigenvalue of the window's gradient matrix [a11 a12; a12 a22], per window pixel.
fn min_eigenvalue(a11: f32, a12: f32, a22: f32, area: f32) -> f32 {
    return (a22 + a11 - sqrt((a11 - a22) * (a11 - a22) + 4.0 * a12 * a12)) / (2.0 * area);
}

// The Newton step G^-1 b of the window's gradient matrix G (determinant det) and mismatch b.
fn lk_delta(a11: f32, a12: f32, a22: f32, det: f32, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a12 * b.y - a22 * b.x, a12 * b.x - a11 * b.y) / det;
}

// After Newton step `delta` of iteration `it`: 0 to go on, 1 to stop (the step is below eps),
// 2 to stop and take half of the step back (it undid the last one), as OpenCV does.
fn lk_stop(delta: vec2<f32>, prev_delta: vec2<f32>, it: u32) -> u32 {
    if (dot(delta, delta) <= params.eps * params.eps) {
        return 1u;
    }
    if (it > 0u && abs(delta.x + prev_delta.x) < 0.01 && abs(delta.y + prev_delta.y) < 0.01) {
        return 2u;
    }
    return 0u;
}
