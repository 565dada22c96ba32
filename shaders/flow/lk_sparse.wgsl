// Sparse pyramidal Lucas-Kanade (Bouguet 2000), one pyramid level per dispatch, one point
// per invocation, as cv2.calcOpticalFlowPyrLK: the spatial gradient matrix G of the previous
// frame's Scharr derivatives over the window around the point (bilinear samples), then up to
// `max_iters` Newton steps d += G^-1 b with b the window's sum of (I - J(x + d)) grad I,
// stopping when |step| <= eps or when a step undoes the last one (then half of it is taken
// back, as OpenCV). Level L starts from twice level L+1's result. A point whose G is
// ill-conditioned (its smaller eigenvalue over the window area below `min_eig`), or whose
// window leaves OpenCV's padded frame, gets status 0 at level 0. Image samples outside the
// frame read reflect-101 and gradient samples read 0, as OpenCV pads its pyramid.
//
// This is the CPU shape (lk_sparse_group is the GPUs'). The window's radius R is a
// specialisation, so that the 2 R + 2 columns of a window row are indexed by literals (see
// `#unroll`) and live in registers: their reflected positions are computed once a window,
// each image row is read once a pass over the window and carried to the next window row (a
// bilinear row mixes two), and no tap maps its own coordinates through the border. The sums
// run in raster order, as before.
#import lk_common

// Taps of a window row, and the columns a bilinear row of them reads.
const N: i32 = 2 * R + 1;
const COLS: i32 = 2 * R + 2;

// Columns x0 .. x0 + 2R + 1 reflected into the frame (reflect-101), computed once a window.
fn columns(x0: i32) -> array<u32, COLS> {
    var xs: array<u32, COLS>;
#unroll c COLS
    xs[{c}] = u32(border_index(x0 + {c}, i32(params.width), BORDER_REFLECT101));
#end_unroll
    return xs;
}

// Whether columns x0 .. x0 + 2R + 1 lie inside the frame.
fn columns_inside(x0: i32) -> array<bool, COLS> {
    var inside: array<bool, COLS>;
#unroll c COLS
    inside[{c}] = x0 + {c} >= 0 && x0 + {c} < i32(params.width);
#end_unroll
    return inside;
}

// (Ix, Iy, I) of the previous frame at the columns `xs` of row y (reflect-101), the gradient
// 0 outside the frame (prev_at).
fn prev_row(xs: array<u32, COLS>, inside: array<bool, COLS>, y: i32) -> array<vec3<f32>, COLS> {
    let h = i32(params.height);
    let row_in = y >= 0 && y < h;
    let base = u32(border_index(y, h, BORDER_REFLECT101)) * params.width;
    var r: array<vec3<f32>, COLS>;
#unroll c COLS
    {
        let v = prev[base + xs[{c}]];
        r[{c}] = vec3<f32>(select(vec2<f32>(0.0), v.xy, row_in && inside[{c}]), v.z);
    }
#end_unroll
    return r;
}

// The next frame at the columns `xs` of row y (reflect-101).
fn next_row(xs: array<u32, COLS>, y: i32) -> array<f32, COLS> {
    let base = u32(border_index(y, i32(params.height), BORDER_REFLECT101)) * params.width;
    var r: array<f32, COLS>;
#unroll c COLS
    r[{c}] = next_img[base + xs[{c}]];
#end_unroll
    return r;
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
    // OpenCV's bounds on the point itself: its window's corner within one window side of
    // the frame (its padded pyramid), else skipped at this level and lost at level 0.
    if (outside_padding(prev_pt, R)) {
        state[k] = vec4<f32>(st.xy, select(st.z, 0.0, p.last != 0u), st.w);
        return;
    }
    let area = f32(N * N);
    // Every tap of the window shares the same fractional position in each frame, so the
    // bilinear weights are fixed and each column of pixels serves two taps.
    let pf = floor(prev_pt);
    let pt = prev_pt - pf;
    let px0 = i32(pf.x) - R;
    let py0 = i32(pf.y) - R;
    let p_xs = columns(px0);
    let p_cols = columns_inside(px0);
    var a11 = 0.0;
    var a12 = 0.0;
    var a22 = 0.0;
    var top = prev_row(p_xs, p_cols, py0);
    for (var j = 0; j < N; j++) {
        let bottom = prev_row(p_xs, p_cols, py0 + j + 1);
#unroll c COLS
        let col{c} = mix(top[{c}], bottom[{c}], pt.y);
#end_unroll
#unroll i N
        {
            let g = mix(col{i}.xy, col{i + 1}.xy, pt.x);
            a11 += g.x * g.x;
            a12 += g.x * g.y;
            a22 += g.y * g.y;
        }
#end_unroll
        top = bottom;
    }
    let det = a11 * a22 - a12 * a12;
    let min_eig = min_eigenvalue(a11, a12, a22, area);
    if (min_eig < p.min_eig || det < 1.1920929e-7) {
        // Too flat or an edge (the aperture problem): keep the guess; lost if at level 0.
        state[k] = vec4<f32>(st.xy, select(st.z, 0.0, p.last != 0u), st.w);
        return;
    }
    var next_pt = st.xy;
    var prev_delta = vec2<f32>(0.0);
    var lost = false;
    for (var it = 0u; it < p.max_iters; it++) {
        // OpenCV's bounds: the window's corner at least one window side before the frame
        // and before its far edge.
        if (outside_padding(next_pt, R)) {
            lost = true;
            break;
        }
        let jf = floor(next_pt);
        let jt = next_pt - jf;
        let jx0 = i32(jf.x) - R;
        let jy0 = i32(jf.y) - R;
        let j_xs = columns(jx0);
        var b1 = 0.0;
        var b2 = 0.0;
        var p_top = prev_row(p_xs, p_cols, py0);
        var j_top = next_row(j_xs, jy0);
        for (var j = 0; j < N; j++) {
            let p_bottom = prev_row(p_xs, p_cols, py0 + j + 1);
            let j_bottom = next_row(j_xs, jy0 + j + 1);
#unroll c COLS
            let pc{c} = mix(p_top[{c}], p_bottom[{c}], pt.y);
            let jc{c} = mix(j_top[{c}], j_bottom[{c}], jt.y);
#end_unroll
#unroll i N
            {
                let q = mix(pc{i}, pc{i + 1}, pt.x);
                let diff = mix(jc{i}, jc{i + 1}, jt.x) - q.z;
                b1 += diff * q.x;
                b2 += diff * q.y;
            }
#end_unroll
            p_top = p_bottom;
            j_top = j_bottom;
        }
        let delta = lk_delta(a11, a12, a22, det, vec2<f32>(b1, b2));
        next_pt += delta;
        let stop = lk_stop(delta, prev_delta, it);
        if (stop == 2u) {
            next_pt -= delta * 0.5;
        }
        if (stop != 0u) {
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
        let jf = floor(next_pt);
        let jt = next_pt - jf;
        let jx0 = i32(jf.x) - R;
        let jy0 = i32(jf.y) - R;
        let j_xs = columns(jx0);
        var sum = 0.0;
        var p_top = prev_row(p_xs, p_cols, py0);
        var j_top = next_row(j_xs, jy0);
        for (var j = 0; j < N; j++) {
            let p_bottom = prev_row(p_xs, p_cols, py0 + j + 1);
            let j_bottom = next_row(j_xs, jy0 + j + 1);
#unroll c COLS
            let pc{c} = mix(p_top[{c}].z, p_bottom[{c}].z, pt.y);
            let jc{c} = mix(j_top[{c}], j_bottom[{c}], jt.y);
#end_unroll
#unroll i N
            sum += abs(mix(jc{i}, jc{i + 1}, jt.x) - mix(pc{i}, pc{i + 1}, pt.x));
#end_unroll
            p_top = p_bottom;
            j_top = j_bottom;
        }
        err = sum / area;
    }
    state[k] = vec4<f32>(next_pt, status, err);
}
