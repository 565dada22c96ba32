// Semi-global matching shaped for GPUs (after libSGM): the same recurrence as
// `stereo/aggregate.wgsl`,
//   L(p, d) = C(p, d) + min(L(p-r, d), L(p-r, d +- 1) + P1, min_k L(p-r, k) + P2) - min_k L(p-r, k),
// but the disparities of one path line are spread across LANES lanes, lane j holding the
// disparity pairs k = j, j + LANES, j + 2 LANES, ... (WORDS pairs), so that a group's loads
// and stores of S are consecutive words. The neighbours d - 1 and d + 1 of a lane's pairs come
// from the lanes beside it and the minimum over disparities from a reduction across the group
// (`#import lanes`: subgroup shuffles, or workgroup memory where the device has no subgroup
// operations). A workgroup holds LINES = 64 / LANES lines; the dispatch runs every path
// direction at once (workgroup_id.z), each adding its L(p, d) into S with an atomic add of
// the packed u16 pair: the sum over 8 paths of costs below 64 + P2 <= 4064 never carries out
// of the low half, so the packed add is exact. S starts at zero.
//
// As in `aggregate.wgsl`, a dispatch advances every line by at most `steps` pixels from
// `step0` and keeps each line's path costs in `state` for the next dispatch (Mesa 22's
// lavapipe stops an invocation's loops after 65,535 iterations in all).

const WG: u32 = 64u;
const LINES: u32 = WG / LANES;
const LANE_SLOTS: u32 = WG;
const BIG: u32 = 0x3fffffffu;

#import lanes
#import sgm_path

struct Params {
    width: u32,
    height: u32,
    // First row of the band and its number of rows.
    y0: u32,
    rows: u32,
    d_min: i32,
    num_d: u32,
    num_d2: u32,
    p1: u32,
    p2: u32,
    p2_gradient: u32,
    // Cost where the right pixel does not exist.
    invalid_cost: u32,
    step0: u32,
    steps: u32,
    // Lines of the direction with the most (the stride of `state` between directions).
    max_lines: u32,
    _pad0: u32,
    _pad1: u32,
    // Per direction: dx, dy, lines, pixels of the longest line.
    dirs: array<vec4<i32>, 8>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> census_l: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read> census_r: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> img_l: array<f32>;
@group(0) @binding(4) var<storage, read_write> sums: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> state: array<u32>;

// The Hamming distance between the left census `cl` at x and the right census at
// x - d_min - d, or `invalid_cost` where that pixel does not exist or d is not searched.
fn cost(x: i32, cl: vec2<u32>, d: u32, row: u32) -> u32 {
    let xr = x - params.d_min - i32(d);
    if (xr < 0 || xr >= i32(params.width) || d >= params.num_d) {
        return params.invalid_cost;
    }
    let h = cl ^ census_r[row + u32(xr)];
    return countOneBits(h.x) + countOneBits(h.y);
}

// This lane's path costs at the previous pixel: disparities 2k (lo) and 2k + 1 (hi) of its
// pairs k = lane + r LANES; BIG beyond the searched pairs.
var<private> prev_lo: array<u32, WORDS>;
var<private> prev_hi: array<u32, WORDS>;
// What the lane beside received: the hi of the lane before, the lo of the lane after.
var<private> from_before: array<u32, WORDS>;
var<private> from_after: array<u32, WORDS>;

@compute @workgroup_size(64)
fn main(ids: LaneIds, @builtin(workgroup_id) wg: vec3<u32>) {
    let p = params;
    let dir = p.dirs[wg.z];
    let lines = u32(dir.z);
    let len = u32(dir.w);
    // Uniform across the workgroup: every lane leaves together or none does.
    if (wg.x * LINES >= lines || p.step0 >= len) {
        return;
    }
    let slot = lane_slot(ids);
    let lane = slot & (LANES - 1u);
    let line = wg.x * LINES + slot / LANES;
    let live = line < lines;
    let w = i32(p.width);
    let y_first = i32(p.y0);
    let y_last = i32(p.y0 + p.rows) - 1;
    let start = line_start(line, dir.xy, y_first, y_last);
    let x0 = start.x;
    let y0 = start.y;
    let pairs = p.num_d2 / 2u;
    let slot_base = (wg.z * p.max_lines + line) * (p.num_d2 + 2u);
    let resume = p.step0 > 0u && live;
    for (var r = 0u; r < WORDS; r++) {
        let k = lane + r * LANES;
        prev_lo[r] = BIG;
        prev_hi[r] = BIG;
        if (resume && k < pairs) {
            prev_lo[r] = state[slot_base + 2u * k];
            prev_hi[r] = state[slot_base + 2u * k + 1u];
        }
    }
    var prev_min = 0u;
    var last_v = 0.0;
    if (resume) {
        prev_min = state[slot_base + p.num_d2];
        last_v = bitcast<f32>(state[slot_base + p.num_d2 + 1u]);
    }
    let steps = min(p.steps, len - p.step0);
    for (var s = 0u; s < steps; s++) {
        let t = p.step0 + s;
        let x = x0 + i32(t) * dir.x;
        let y = y0 + i32(t) * dir.y;
        let inside = live && x >= 0 && x < w && y >= y_first && y <= y_last;
        let first = t == 0u;
        for (var r = 0u; r < WORDS; r++) {
            from_before[r] = lane_rotate(ids, prev_hi[r], LANES - 1u);
            from_after[r] = lane_rotate(ids, prev_lo[r], 1u);
        }
        var row = 0u;
        var cl = vec2<u32>(0u, 0u);
        var v = last_v;
        if (inside) {
            row = u32(y) * p.width;
            cl = census_l[row + u32(x)];
            v = img_l[row + u32(x)];
        }
        var p2 = p.p2;
        if (p.p2_gradient != 0u && !first) {
            p2 = max(p.p1, p.p2 / max(u32(abs(v - last_v)), 1u));
        }
        let base = (u32(y - y_first) * p.width + u32(x)) * pairs;
        var local_min = BIG;
        for (var r = 0u; r < WORDS; r++) {
            let k = lane + r * LANES;
            if (k >= pairs) {
                break;
            }
            // d - 1 of the lo: the hi of pair k - 1 (the lane before; lane 0 takes the last
            // lane's previous pair). d + 1 of the hi: the lo of pair k + 1.
            var before = BIG;
            if (lane > 0u) {
                before = from_before[r];
            } else if (r > 0u) {
                before = from_before[r - 1u];
            }
            var after = BIG;
            if (lane + 1u < LANES) {
                after = from_after[r];
            } else if (r + 1u < WORDS) {
                after = from_after[r + 1u];
            }
            var lo = cost(x, cl, 2u * k, row);
            var hi = cost(x, cl, 2u * k + 1u, row);
            if (!first) {
                let lo_old = prev_lo[r];
                let hi_old = prev_hi[r];
                let jump = prev_min + p2;
                lo += min(min(lo_old, min(before, hi_old) + p.p1), jump) - prev_min;
                hi += min(min(hi_old, min(lo_old, after) + p.p1), jump) - prev_min;
            }
            prev_lo[r] = lo;
            prev_hi[r] = hi;
            local_min = min(local_min, min(lo, hi));
            if (inside) {
                atomicAdd(&sums[base + k], lo | (hi << 16u));
            }
        }
        prev_min = lane_min(ids, local_min);
        last_v = v;
    }
    if (live) {
        for (var r = 0u; r < WORDS; r++) {
            let k = lane + r * LANES;
            if (k < pairs) {
                state[slot_base + 2u * k] = prev_lo[r];
                state[slot_base + 2u * k + 1u] = prev_hi[r];
            }
        }
        if (lane == 0u) {
            state[slot_base + p.num_d2] = prev_min;
            state[slot_base + p.num_d2 + 1u] = bitcast<u32>(last_v);
        }
    }
}
