// Sparse pyramidal Lucas-Kanade shaped for GPUs: what `flow/lk_sparse` computes, with one
// workgroup of 64 invocations per point instead of one invocation. Each invocation takes the
// window taps t = lane, lane + 64, ... (a 41x41 window has 1,681: at most 27 each), keeps its
// taps' bilinear samples of the previous frame (Ix, Iy, I) for all iterations, and the
// window's sums (the gradient matrix G, each step's b, the error) come from a tree reduction
// in workgroup memory. Decisions are taken on values every invocation reads through
// `workgroupUniformLoad`, so the iterations stay in uniform control flow.
#import lk_common
#import workgroup_sum

const MAX_TAPS: u32 = 27u;

var<workgroup> start: vec4<f32>;
var<workgroup> source: vec2<f32>;

// Bilinear sample of the previous frame's (Ix, Iy, I) at pixel (x, y) + (tx, ty).
fn prev_sample(x: i32, y: i32, t: vec2<f32>) -> vec3<f32> {
    let left = mix(prev_at(x, y), prev_at(x, y + 1), t.y);
    let right = mix(prev_at(x + 1, y), prev_at(x + 1, y + 1), t.y);
    return mix(left, right, t.x);
}

fn next_sample(x: i32, y: i32, t: vec2<f32>) -> f32 {
    let left = mix(next_img[index_of(x, y)], next_img[index_of(x, y + 1)], t.y);
    let right = mix(next_img[index_of(x + 1, y)], next_img[index_of(x + 1, y + 1)], t.y);
    return mix(left, right, t.x);
}

// Column and row of the window tap after adding to the column (taps go 64 apart), without
// dividing (at most 64 / n subtractions carry the column over).
fn next_tap(col: ptr<function, i32>, row: ptr<function, i32>, n: i32) {
    while (*col >= n) {
        *col -= n;
        *row += 1;
    }
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let p = params;
    let k = wid.y * 65535u + wid.x;
    if (k >= p.count) {
        return;
    }
    // The point's state, read once and shared (uniform across the workgroup).
    if (lane == 0u) {
        let src = points[k];
        var st = state[k];
        if (p.top != 0u) {
            st = vec4<f32>(src * p.scale, 1.0, 0.0);
        } else {
            st = vec4<f32>(st.xy * 2.0, st.z, st.w);
        }
        if (is_non_finite(src.x) || is_non_finite(src.y)) {
            st.z = 0.0;
        }
        start = st;
        source = src;
    }
    let st = workgroupUniformLoad(&start);
    let prev_pt = workgroupUniformLoad(&source) * p.scale;
    let r = p.win_r;
    let last = p.last != 0u;
    if (st.z == 0.0) {
        if (lane == 0u) {
            state[k] = st;
        }
        return;
    }
    if (outside_padding(prev_pt, r)) {
        if (lane == 0u) {
            state[k] = vec4<f32>(st.xy, select(st.z, 0.0, last), st.w);
        }
        return;
    }
    let n = 2 * r + 1;
    let taps = u32(n * n);
    let area = f32(taps);
    let pf = floor(prev_pt);
    let pt = prev_pt - pf;
    let px0 = i32(pf.x) - r;
    let py0 = i32(pf.y) - r;
    // This invocation's taps (column i, row j of the window), walked without division.
    var q: array<vec3<f32>, MAX_TAPS>;
    var col = i32(lane);
    var row = 0;
    next_tap(&col, &row, n);
    let first_col = col;
    let first_row = row;
    var g = vec4<f32>(0.0);
    var mine = 0u;
    for (var t = lane; t < taps; t += WG) {
        let v = prev_sample(px0 + col, py0 + row, pt);
        q[mine] = v;
        g += vec4<f32>(v.x * v.x, v.x * v.y, v.y * v.y, 0.0);
        mine += 1u;
        col += i32(WG);
        next_tap(&col, &row, n);
    }
    let gm = reduce(lane, g);
    let a11 = gm.x;
    let a12 = gm.y;
    let a22 = gm.z;
    let det = a11 * a22 - a12 * a12;
    let min_eig = min_eigenvalue(a11, a12, a22, area);
    if (min_eig < p.min_eig || det < 1.1920929e-7) {
        // Too flat or an edge (the aperture problem): keep the guess; lost if at level 0.
        if (lane == 0u) {
            state[k] = vec4<f32>(st.xy, select(st.z, 0.0, last), st.w);
        }
        return;
    }
    var next_pt = st.xy;
    var prev_delta = vec2<f32>(0.0);
    var lost = false;
    for (var it = 0u; it < p.max_iters; it++) {
        if (outside_padding(next_pt, r)) {
            lost = true;
            break;
        }
        let jf = floor(next_pt);
        let jt = next_pt - jf;
        let jx0 = i32(jf.x) - r;
        let jy0 = i32(jf.y) - r;
        var b = vec4<f32>(0.0);
        col = first_col;
        row = first_row;
        for (var m = 0u; m < mine; m++) {
            let diff = next_sample(jx0 + col, jy0 + row, jt) - q[m].z;
            b += vec4<f32>(diff * q[m].x, diff * q[m].y, 0.0, 0.0);
            col += i32(WG);
            next_tap(&col, &row, n);
        }
        let bs = reduce(lane, b);
        let delta = lk_delta(a11, a12, a22, det, bs.xy);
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
    if (lost && last) {
        status = 0.0;
    }
    if (last && status != 0.0) {
        let jf = floor(next_pt);
        let jt = next_pt - jf;
        let jx0 = i32(jf.x) - r;
        let jy0 = i32(jf.y) - r;
        var e = vec4<f32>(0.0);
        col = first_col;
        row = first_row;
        for (var m = 0u; m < mine; m++) {
            e.x += abs(next_sample(jx0 + col, jy0 + row, jt) - q[m].z);
            col += i32(WG);
            next_tap(&col, &row, n);
        }
        err = reduce(lane, e).x / area;
    }
    if (lane == 0u) {
        state[k] = vec4<f32>(next_pt, status, err);
    }
}
