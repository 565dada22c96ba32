// Sparse pyramidal Lucas-Kanade (Bouguet 2000), one pyramid level per dispatch, one point
// per invocation, as cv2.calcOpticalFlowPyrLK: the spatial gradient matrix G of the previous
// frame's Scharr derivatives over the window around the point (bilinear samples), then up to
// `max_iters` Newton steps d += G^-1 b with b the window's sum of (I - J(x + d)) grad I,
// stopping when |step| <= eps or when a step undoes the last one (then half of it is taken
// back, as OpenCV). Level L starts from twice level L+1's result. A point whose G is
// ill-conditioned (its smaller eigenvalue over the window area below `min_eig`), or whose
// window leaves OpenCV's padded frame, gets status 0 at level 0. Image samples outside the
// frame read reflect-101 and gradient samples read 0, as OpenCV pads its pyramid.
#import lk_common

// Column x of a bilinear window row: rows y and y + 1 mixed by ty, without border handling
// where the caller knows both pixels are inside (`inside`).
fn prev_col(x: i32, y: i32, ty: f32, inside: bool) -> vec3<f32> {
    if (inside) {
        let i = u32(y) * params.width + u32(x);
        return mix(prev[i].xyz, prev[i + params.width].xyz, ty);
    }
    return mix(prev_at(x, y), prev_at(x, y + 1), ty);
}

fn next_col(x: i32, y: i32, ty: f32, inside: bool) -> f32 {
    if (inside) {
        let i = u32(y) * params.width + u32(x);
        return mix(next_img[i], next_img[i + params.width], ty);
    }
    return mix(next_img[index_of(x, y)], next_img[index_of(x, y + 1)], ty);
}

// Whether the (2r + 2)-pixel square from (x0, y0) lies inside the frame.
fn square_inside(x0: i32, y0: i32, r: i32) -> bool {
    let n = 2 * r + 1;
    return x0 >= 0 && y0 >= 0 && x0 + n < i32(params.width) && y0 + n < i32(params.height);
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
    if (outside_padding(prev_pt, r)) {
        state[k] = vec4<f32>(st.xy, select(st.z, 0.0, p.last != 0u), st.w);
        return;
    }
    let area = f32((2 * r + 1) * (2 * r + 1));
    // Every tap of the window shares the same fractional position in each frame, so the
    // bilinear weights are fixed and each column of pixels serves two taps.
    let pf = floor(prev_pt);
    let pt = prev_pt - pf;
    let px0 = i32(pf.x) - r;
    let py0 = i32(pf.y) - r;
    let p_in = square_inside(px0, py0, r);
    var a11 = 0.0;
    var a12 = 0.0;
    var a22 = 0.0;
    for (var j = 0; j <= 2 * r; j++) {
        var left = prev_col(px0, py0 + j, pt.y, p_in);
        for (var i = 0; i <= 2 * r; i++) {
            let right = prev_col(px0 + i + 1, py0 + j, pt.y, p_in);
            let g = mix(left.xy, right.xy, pt.x);
            a11 += g.x * g.x;
            a12 += g.x * g.y;
            a22 += g.y * g.y;
            left = right;
        }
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
        if (outside_padding(next_pt, r)) {
            lost = true;
            break;
        }
        let jf = floor(next_pt);
        let jt = next_pt - jf;
        let jx0 = i32(jf.x) - r;
        let jy0 = i32(jf.y) - r;
        let j_in = square_inside(jx0, jy0, r);
        var b1 = 0.0;
        var b2 = 0.0;
        for (var j = 0; j <= 2 * r; j++) {
            var jl = next_col(jx0, jy0 + j, jt.y, j_in);
            var pl = prev_col(px0, py0 + j, pt.y, p_in);
            for (var i = 0; i <= 2 * r; i++) {
                let jr = next_col(jx0 + i + 1, jy0 + j, jt.y, j_in);
                let pr = prev_col(px0 + i + 1, py0 + j, pt.y, p_in);
                let q = mix(pl, pr, pt.x);
                let diff = mix(jl, jr, jt.x) - q.z;
                b1 += diff * q.x;
                b2 += diff * q.y;
                jl = jr;
                pl = pr;
            }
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
        let jx0 = i32(jf.x) - r;
        let jy0 = i32(jf.y) - r;
        let j_in = square_inside(jx0, jy0, r);
        var sum = 0.0;
        for (var j = 0; j <= 2 * r; j++) {
            var jl = next_col(jx0, jy0 + j, jt.y, j_in);
            var pl = prev_col(px0, py0 + j, pt.y, p_in);
            for (var i = 0; i <= 2 * r; i++) {
                let jr = next_col(jx0 + i + 1, jy0 + j, jt.y, j_in);
                let pr = prev_col(px0 + i + 1, py0 + j, pt.y, p_in);
                sum += abs(mix(jl, jr, jt.x) - mix(pl.z, pr.z, pt.x));
                jl = jr;
                pl = pr;
            }
        }
        err = sum / area;
    }
    state[k] = vec4<f32>(next_pt, status, err);
}
