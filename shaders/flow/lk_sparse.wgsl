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

// The window sums of one pass: the gradient matrix G (a11, a12, a22) over the previous
// frame's window at (px0, py0) + pt, and against the next frame's window at next_pt the
// mismatch b and the mean absolute difference's sum.
struct Sums {
    a11: f32,
    a12: f32,
    a22: f32,
    b1: f32,
    b2: f32,
    abs_diff: f32,
}

fn window_pass(
    p_xs: array<u32, COLS>,
    p_cols: array<bool, COLS>,
    py0: i32,
    pt: vec2<f32>,
    next_pt: vec2<f32>,
) -> Sums {
    let jf = floor(next_pt);
    let jt = next_pt - jf;
    let j_xs = columns(i32(jf.x) - R);
    let jy0 = i32(jf.y) - R;
    var s = Sums(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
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
            s.a11 += q.x * q.x;
            s.a12 += q.x * q.y;
            s.a22 += q.y * q.y;
            s.b1 += diff * q.x;
            s.b2 += diff * q.y;
            s.abs_diff += abs(diff);
        }
#end_unroll
        p_top = p_bottom;
        j_top = j_bottom;
    }
    return s;
}

// Each invocation takes points lane, lane + lanes, ... in turn, and every turn of its loop is
// one pass over the window for the point it holds: the first pass of a point sums G together
// with the first Newton step's b (both at the initial guess), each further pass one Newton
// step, and at level 0 a last pass the error at the final position. An invocation whose point
// is done takes its next point at once, so that the lanes that run in lock step on a CPU
// never wait for the one point of eight that needs the most Newton steps.
@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let area = f32(N * N);
    let last = p.last != 0u;
    var k = gid.x;
    // The point held: its state, its previous-frame window and where it is.
    var fresh = true;
    var st = vec4<f32>(0.0);
    var p_xs: array<u32, COLS>;
    var p_cols: array<bool, COLS>;
    var py0 = 0;
    var pt = vec2<f32>(0.0);
    var next_pt = vec2<f32>(0.0);
    var prev_delta = vec2<f32>(0.0);
    var a11 = 0.0;
    var a12 = 0.0;
    var a22 = 0.0;
    var det = 0.0;
    var it = 0u;
    // 0: the first pass (G and b), 1: a Newton step, 2: the error.
    var phase = 0u;
    loop {
        if (fresh) {
            // Points that end without a pass end here.
            loop {
                if (k >= p.count) {
                    break;
                }
                st = state[k];
                let src = points[k];
                if (p.top != 0u) {
                    st = vec4<f32>(src * p.scale, 1.0, 0.0);
                } else {
                    st = vec4<f32>(st.xy * 2.0, st.z, st.w);
                }
                if (st.z == 0.0 || is_non_finite(src.x) || is_non_finite(src.y)) {
                    state[k] = vec4<f32>(st.xy, 0.0, st.w);
                    k += p.lanes;
                    continue;
                }
                let prev_pt = src * p.scale;
                // OpenCV's bounds on the point itself: its window's corner within one window
                // side of the frame (its padded pyramid), else skipped at this level and lost
                // at level 0.
                if (outside_padding(prev_pt, R)) {
                    state[k] = vec4<f32>(st.xy, select(st.z, 0.0, last), st.w);
                    k += p.lanes;
                    continue;
                }
                // Every tap of the window shares the same fractional position in each frame,
                // so the bilinear weights are fixed and each column serves two taps.
                let pf = floor(prev_pt);
                pt = prev_pt - pf;
                p_xs = columns(i32(pf.x) - R);
                p_cols = columns_inside(i32(pf.x) - R);
                py0 = i32(pf.y) - R;
                break;
            }
            if (k >= p.count) {
                break;
            }
            fresh = false;
            phase = 0u;
            it = 0u;
            next_pt = st.xy;
            prev_delta = vec2<f32>(0.0);
        }
        let s = window_pass(p_xs, p_cols, py0, pt, next_pt);
        // What the pass ends: 0 nothing, 1 the point (tracked), 2 the point (lost or kept).
        var end = 0u;
        if (phase == 0u) {
            a11 = s.a11;
            a12 = s.a12;
            a22 = s.a22;
            det = a11 * a22 - a12 * a12;
            let min_eig = min_eigenvalue(a11, a12, a22, area);
            if (min_eig < p.min_eig || det < 1.1920929e-7) {
                // Too flat or an edge (the aperture problem): keep the guess; lost if at
                // level 0.
                end = 2u;
            } else if (p.max_iters == 0u) {
                // No Newton step: the pass was the error's, at the guess.
                if (last) {
                    st.w = s.abs_diff / area;
                }
                end = 1u;
            } else if (outside_padding(next_pt, R)) {
                // OpenCV's bounds: the window's corner at least one window side before the
                // frame and before its far edge.
                end = 2u;
            }
        }
        if (end == 0u && phase < 2u) {
            let delta = lk_delta(a11, a12, a22, det, vec2<f32>(s.b1, s.b2));
            next_pt += delta;
            let stop = lk_stop(delta, prev_delta, it);
            if (stop == 2u) {
                next_pt -= delta * 0.5;
            }
            prev_delta = delta;
            it += 1u;
            if (stop != 0u || it >= p.max_iters) {
                if (last) {
                    phase = 2u;
                } else {
                    end = 1u;
                }
            } else if (outside_padding(next_pt, R)) {
                end = 2u;
            } else {
                phase = 1u;
            }
        } else if (end == 0u) {
            st.w = s.abs_diff / area;
            end = 1u;
        }
        if (end == 2u) {
            // Lost (or kept, at the guess): status 0 at level 0.
            state[k] = vec4<f32>(next_pt, select(st.z, 0.0, last), st.w);
        } else if (end == 1u) {
            state[k] = vec4<f32>(next_pt, st.z, st.w);
        }
        if (end != 0u) {
            k += p.lanes;
            fresh = true;
        }
    }
}
