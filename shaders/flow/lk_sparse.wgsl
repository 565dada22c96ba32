// Sparse pyramidal Lucas-Kanade (Bouguet 2000), one pyramid level per dispatch, one point
// per invocation, as cv2.calcOpticalFlowPyrLK: the spatial gradient matrix G of the previous
// frame's Scharr derivatives over the window around the point (bilinear samples), then up to
// `max_iters` Newton steps d += G^-1 b with b the window's sum of (I - J(x + d)) grad I,
// stopping when |step| <= eps or when a step undoes the last one (then half of it is taken
// back, as OpenCV). Level L starts from twice level L+1's result. A point whose G is
// ill-conditioned (its smaller eigenvalue over the window area below `min_eig`), or whose
// window leaves OpenCV's padded frame, gets status 0 at level 0. Image samples outside the
// frame read reflect-101 and gradient samples read 0, as OpenCV pads its pyramid.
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
    _pad0: u32,
    // 2^-level: the points' scale at this level.
    scale: f32,
    eps: f32,
    min_eig: f32,
    _pad1: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> prev_img: array<f32>;
@group(0) @binding(2) var<storage, read> next_img: array<f32>;
@group(0) @binding(3) var<storage, read> grad_x: array<f32>;
@group(0) @binding(4) var<storage, read> grad_y: array<f32>;
@group(0) @binding(5) var<storage, read> points: array<vec2<f32>>;
// Per point: the tracked position at the last level done (that level's pixels), the status
// (1 tracked, 0 lost) and the error (mean |I - J| over the window at level 0).
@group(0) @binding(6) var<storage, read_write> state: array<vec4<f32>>;

fn outside(x: i32, y: i32) -> bool {
    return x < 0 || y < 0 || x >= i32(params.width) || y >= i32(params.height);
}

fn at(img_id: u32, x: i32, y: i32) -> f32 {
    let xi = u32(border_index(x, i32(params.width), BORDER_REFLECT101));
    let yi = u32(border_index(y, i32(params.height), BORDER_REFLECT101));
    let i = yi * params.width + xi;
    switch img_id {
        case 0u: {
            return prev_img[i];
        }
        case 1u: {
            return next_img[i];
        }
        // Outside the image the gradient is 0, as OpenCV pads its derivatives (the
        // window then constrains the point by its pixels inside the frame only).
        case 2u: {
            return select(grad_x[i], 0.0, outside(x, y));
        }
        default: {
            return select(grad_y[i], 0.0, outside(x, y));
        }
    }
}

// Bilinear sample of image `img_id` at (x, y).
fn sample(img_id: u32, p: vec2<f32>) -> f32 {
    let f = floor(p);
    let t = p - f;
    let x = i32(f.x);
    let y = i32(f.y);
    let a = at(img_id, x, y);
    let b = at(img_id, x + 1, y);
    let c = at(img_id, x, y + 1);
    let d = at(img_id, x + 1, y + 1);
    return mix(mix(a, b, t.x), mix(c, d, t.x), t.y);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let k = gid.x;
    if (k >= p.count) {
        return;
    }
    var st = state[k];
    let src = points[k];
    if (p.top != 0u) {
        st = vec4<f32>(src * p.scale, 1.0, 0.0);
    } else {
        st = vec4<f32>(st.xy * 2.0, st.z, st.w);
    }
    if (st.z == 0.0 || is_non_finite(src.x) || is_non_finite(src.y)) {
        state[k] = vec4<f32>(st.xy, 0.0, st.w);
        return;
    }
    let prev_pt = src * p.scale;
    let r = p.win_r;
    // OpenCV's bounds on the point itself: its window's corner within one window side of
    // the frame (its padded pyramid), else skipped at this level and lost at level 0.
    if (prev_pt.x < -f32(r + 1) || prev_pt.y < -f32(r + 1) || prev_pt.x >= f32(p.width) + f32(r) || prev_pt.y >= f32(p.height) + f32(r)) {
        state[k] = vec4<f32>(st.xy, select(st.z, 0.0, p.last != 0u), st.w);
        return;
    }
    let area = f32((2 * r + 1) * (2 * r + 1));
    var a11 = 0.0;
    var a12 = 0.0;
    var a22 = 0.0;
    for (var j = -r; j <= r; j++) {
        for (var i = -r; i <= r; i++) {
            let q = prev_pt + vec2<f32>(f32(i), f32(j));
            let ix = sample(2u, q);
            let iy = sample(3u, q);
            a11 += ix * ix;
            a12 += ix * iy;
            a22 += iy * iy;
        }
    }
    let det = a11 * a22 - a12 * a12;
    let min_eig = (a22 + a11 - sqrt((a11 - a22) * (a11 - a22) + 4.0 * a12 * a12)) / (2.0 * area);
    if (min_eig < p.min_eig || det < 1.1920929e-7) {
        // Too flat or an edge (the aperture problem): keep the guess; lost if at level 0.
        state[k] = vec4<f32>(st.xy, select(st.z, 0.0, p.last != 0u), st.w);
        return;
    }
    var next_pt = st.xy;
    var prev_delta = vec2<f32>(0.0);
    let w = f32(p.width);
    let h = f32(p.height);
    var lost = false;
    for (var it = 0u; it < p.max_iters; it++) {
        // OpenCV's bounds: the window's corner at least one window side before the frame
        // and before its far edge.
        if (next_pt.x < -f32(r + 1) || next_pt.y < -f32(r + 1) || next_pt.x >= w + f32(r) || next_pt.y >= h + f32(r)) {
            lost = true;
            break;
        }
        var b1 = 0.0;
        var b2 = 0.0;
        for (var j = -r; j <= r; j++) {
            for (var i = -r; i <= r; i++) {
                let o = vec2<f32>(f32(i), f32(j));
                let q = prev_pt + o;
                let diff = sample(1u, next_pt + o) - sample(0u, q);
                b1 += diff * sample(2u, q);
                b2 += diff * sample(3u, q);
            }
        }
        let delta = vec2<f32>(a12 * b2 - a22 * b1, a12 * b1 - a11 * b2) / det;
        next_pt += delta;
        if (dot(delta, delta) <= p.eps * p.eps) {
            break;
        }
        if (it > 0u && abs(delta.x + prev_delta.x) < 0.01 && abs(delta.y + prev_delta.y) < 0.01) {
            next_pt -= delta * 0.5;
            break;
        }
        prev_delta = delta;
    }
    var status = st.z;
    var err = st.w;
    if (lost && p.last != 0u) {
        status = 0.0;
    }
    if (p.last != 0u && status != 0.0) {
        var sum = 0.0;
        for (var j = -r; j <= r; j++) {
            for (var i = -r; i <= r; i++) {
                let o = vec2<f32>(f32(i), f32(j));
                sum += abs(sample(1u, next_pt + o) - sample(0u, prev_pt + o));
            }
        }
        err = sum / area;
    }
    state[k] = vec4<f32>(next_pt, status, err);
}
