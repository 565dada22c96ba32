// Semi-global matching, one path direction, the CPU shape: every invocation walks one line of
// the band in direction (dir_x, dir_y) and carries the path cost of each disparity in
// registers (`shared/sgm_recurrence.wgsl`). What it writes depends on BYTES (a
// specialisation, as MAX_D, the disparities of the layout: the searched ones rounded up to 16):
// - BYTES = 0: the sum over directions S(p, d), as u16 pairs (disparities 2k and 2k+1 in one
//   u32, 8 disparities per vec4): the first direction writes it, the others add. A sum stays
//   below 2^16 (8 paths of at most C + P2 <= 64 + 4000), so adding the packed words adds both
//   halves.
// - BYTES = 1: this direction's own plane, L(p, d) - min_k L(p, k) as bytes (16 per vec4),
//   then min_k L(p, k) in one more vec4, for `stereo/aggregate_choose` to add up. A byte
//   holds it when census bits + P2 <= 255, since C <= L(p, d) <= C + P2. That is half the
//   words of the pairs' read-modify-write, and lavapipe moves storage one lane and one word at
//   a time.
//
// A dispatch advances every line by at most `steps` pixels from step `step0`, and keeps each
// line's path costs in `state` for the next dispatch: Mesa 22's lavapipe stops an
// invocation's loops after about 65,535 iterations (see `Gpu::loop_budget`); here that is one
// iteration per pixel.

struct Params {
    width: u32,
    height: u32,
    // First row of the band and its number of rows.
    y0: u32,
    rows: u32,
    d_min: i32,
    // Disparities searched, and the layout's disparities per pixel (MAX_D).
    num_d: u32,
    num_d2: u32,
    p1: u32,
    p2: u32,
    p2_gradient: u32,
    dir_x: i32,
    dir_y: i32,
    lines: u32,
    invalid_cost: u32,
    // 1: the first direction (write S rather than add to it). BYTES: unused.
    first: u32,
    // This dispatch's part of each line: steps [step0, step0 + steps).
    step0: u32,
    steps: u32,
    // BYTES: the vec4 where this direction's plane starts in `sums`.
    plane0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> costs: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> img_l: array<f32>;
@group(0) @binding(3) var<storage, read_write> sums: array<vec4<u32>>;
// Per line: the path costs of its last pixel (MAX_D values), then its minimum and that
// pixel's intensity (as bits).
@group(0) @binding(4) var<storage, read_write> state: array<u32>;

// vec4s of S per pixel (pairs), of a plane per pixel (bytes).
const SG: u32 = MAX_D / 8u;
const PLANE_VEC4S: u32 = MAX_D / 16u + 1u;

#import sgm_path
#import sgm_recurrence

@compute @workgroup_size(16)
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
    var prev: array<u32, MAX_D + 2>;
    var cur: array<u32, MAX_D + 2>;
    prev[0] = BIG;
    prev[MAX_D + 1u] = BIG;
    var prev_min = 0u;
    var last_v = 0.0;
    var first_pixel = true;
    let slot = line * (MAX_D + 2u);
    if (p.step0 > 0u) {
        x += i32(p.step0) * p.dir_x;
        y += i32(p.step0) * p.dir_y;
        if (x < 0 || x >= w || y < y_first || y > y_last) {
            return;
        }
#unroll d MAX_D
        prev[{d + 1}] = state[slot + {d}u];
#end_unroll
        prev_min = state[slot + MAX_D];
        last_v = bitcast<f32>(state[slot + MAX_D + 1u]);
        first_pixel = false;
    }
    cur[0] = BIG;
    cur[MAX_D + 1u] = BIG;
    var taken = 0u;
    loop {
        if (taken == p.steps || x < 0 || x >= w || y < y_first || y > y_last) {
            break;
        }
        taken += 1u;
        let v = img_l[u32(y) * p.width + u32(x)];
        var p2 = p.p2;
        if (p.p2_gradient != 0u && !first_pixel) {
            let step = u32(abs(v - last_v));
            p2 = max(p.p1, p.p2 / max(step, 1u));
        }
        let band_pixel = u32(y - y_first) * p.width + u32(x);
        let new_min = path_step(&prev, &cur, band_pixel * COST_VEC4S, p.p1, prev_min, prev_min + p2);
        if (BYTES == 0u) {
#unroll q (1 - BYTES) * MAX_D / 8
            {
                let packed = vec4<u32>(
                    (cur[{8 * q + 1}] & 0xffffu) | (cur[{8 * q + 2}] << 16u),
                    (cur[{8 * q + 3}] & 0xffffu) | (cur[{8 * q + 4}] << 16u),
                    (cur[{8 * q + 5}] & 0xffffu) | (cur[{8 * q + 6}] << 16u),
                    (cur[{8 * q + 7}] & 0xffffu) | (cur[{8 * q + 8}] << 16u),
                );
                let at = band_pixel * SG + {q}u;
                if (p.first != 0u) {
                    sums[at] = packed;
                } else {
                    sums[at] = sums[at] + packed;
                }
            }
#end_unroll
        } else {
            // Disparities past num_d (BIG) become 0xff: the choice never reads them.
            let at = p.plane0 + band_pixel * PLANE_VEC4S;
#unroll g BYTES * MAX_D / 16
            {
                var words = vec4<u32>(0u);
#unroll e 16
                words[{e / 4}] |= min(cur[{16 * g + e + 1}] - new_min, 0xffu) << {e % 4 * 8}u;
#end_unroll
                sums[at + {g}u] = words;
            }
#end_unroll
            sums[at + MAX_D / 16u] = vec4<u32>(new_min, 0u, 0u, 0u);
        }
#unroll d MAX_D
        prev[{d + 1}] = cur[{d + 1}];
#end_unroll
        prev_min = new_min;
        last_v = v;
        first_pixel = false;
        x += p.dir_x;
        y += p.dir_y;
    }
    if (!first_pixel) {
#unroll d MAX_D
        state[slot + {d}u] = prev[{d + 1}];
#end_unroll
        state[slot + MAX_D] = prev_min;
        state[slot + MAX_D + 1u] = bitcast<u32>(last_v);
    }
}
