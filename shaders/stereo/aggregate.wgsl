// Semi-global matching, one path direction: every invocation walks one line of the band in
// direction (dir_x, dir_y), carrying the path cost of each disparity (Hirschmueller 2008):
//   L(p, d) = C(p, d) + min(L(p-r, d), L(p-r, d +- 1) + P1, min_k L(p-r, k) + P2) - min_k L(p-r, k)
// with C the Hamming distance between the left census at p and the right census at
// x - d_min - d (the number of census bits where that pixel does not exist). P2 is optionally
// divided by the intensity step |I(p) - I(p-r)| (not below P1). The sum over directions,
// S(p, d), is kept as u16 pairs (disparities 2k and 2k+1 in one u32): the first direction
// writes it, the others add. MAX_D (a specialisation constant) bounds the disparities.
//
// A dispatch advances every line by at most `steps` pixels from step `step0`, and keeps each
// line's path costs in `state` for the next dispatch: Mesa 22's lavapipe stops an invocation's
// loops after about 65,535 iterations, all its loops counted together, so a line of 4K pixels
// times 128 disparity pairs must not run in one invocation there (Mesa 25 runs it to the end,
// in one dispatch: see `Gpu::loop_budget`).

struct Params {
    width: u32,
    height: u32,
    // First row of the band and its number of rows.
    y0: u32,
    rows: u32,
    d_min: i32,
    // Disparities searched, and that rounded up to even (S's layout).
    num_d: u32,
    num_d2: u32,
    p1: u32,
    p2: u32,
    p2_gradient: u32,
    dir_x: i32,
    dir_y: i32,
    lines: u32,
    // Cost where the right pixel does not exist.
    invalid_cost: u32,
    // 1: the first direction (write S rather than add to it).
    first: u32,
    // This dispatch's part of each line: steps [step0, step0 + steps).
    step0: u32,
    steps: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> census_l: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read> census_r: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> img_l: array<f32>;
@group(0) @binding(4) var<storage, read_write> sums: array<u32>;
// Per line: the path costs of its last pixel (num_d2 values), then its minimum and that
// pixel's intensity (as bits).
@group(0) @binding(5) var<storage, read_write> state: array<u32>;

const BIG: u32 = 0x3fffffffu;

#import sgm_path

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let line = gid.x;
    if (line >= p.lines) {
        return;
    }
    let w = i32(p.width);
    let y_first = i32(p.y0);
    let y_last = i32(p.y0 + p.rows) - 1;
    let start = line_start(line, vec2<i32>(p.dir_x, p.dir_y), y_first, y_last);
    var x = start.x;
    var y = start.y;
    var prev: array<u32, MAX_D>;
    var prev_min = 0u;
    var first_pixel = true;
    var last_v = 0.0;
    let slot = line * (p.num_d2 + 2u);
    if (p.step0 > 0u) {
        x += i32(p.step0) * p.dir_x;
        y += i32(p.step0) * p.dir_y;
        if (x < 0 || x >= w || y < y_first || y > y_last) {
            return;
        }
        for (var d = 0u; d < p.num_d2; d++) {
            prev[d] = state[slot + d];
        }
        prev_min = state[slot + p.num_d2];
        last_v = bitcast<f32>(state[slot + p.num_d2 + 1u]);
        first_pixel = false;
    }
    var taken = 0u;
    loop {
        if (taken == p.steps || x < 0 || x >= w || y < y_first || y > y_last) {
            break;
        }
        taken += 1u;
        let row = u32(y) * p.width;
        let pix = row + u32(x);
        let cl = census_l[pix];
        let v = img_l[pix];
        var p2 = p.p2;
        if (p.p2_gradient != 0u && !first_pixel) {
            let step = u32(abs(v - last_v));
            p2 = max(p.p1, p.p2 / max(step, 1u));
        }
        let base = (u32(y - y_first) * p.width + u32(x)) * (p.num_d2 / 2u);
        var new_min = BIG;
        var left_old = BIG;
        for (var k = 0u; k < p.num_d2 / 2u; k++) {
            var l = vec2<u32>(0u, 0u);
            for (var e = 0u; e < 2u; e++) {
                let d = 2u * k + e;
                let c = cost(x, cl, d, row);
                var value = c;
                if (!first_pixel) {
                    let cur_old = prev[d];
                    var right_old = BIG;
                    if (d + 1u < p.num_d2) {
                        right_old = prev[d + 1u];
                    }
                    let best = min(min(cur_old, min(left_old, right_old) + p.p1), prev_min + p2);
                    value = c + best - prev_min;
                    left_old = cur_old;
                }
                prev[d] = value;
                new_min = min(new_min, value);
                l[e] = value;
            }
            let idx = base + k;
            if (p.first != 0u) {
                sums[idx] = l.x | (l.y << 16u);
            } else {
                let s = sums[idx];
                sums[idx] = ((s & 0xffffu) + l.x) | (((s >> 16u) + l.y) << 16u);
            }
        }
        prev_min = new_min;
        first_pixel = false;
        last_v = v;
        x += p.dir_x;
        y += p.dir_y;
    }
    if (!first_pixel) {
        for (var d = 0u; d < p.num_d2; d++) {
            state[slot + d] = prev[d];
        }
        state[slot + p.num_d2] = prev_min;
        state[slot + p.num_d2 + 1u] = bitcast<u32>(last_v);
    }
}
