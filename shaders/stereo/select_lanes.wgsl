// Semi-global matching, the choice, shaped for GPUs: what `stereo/select.wgsl` computes (winner
// takes all, the uniqueness test, subpixel refinement; the right view's integer disparity for
// the left-right check), with the disparities of one pixel spread across LANES lanes. Lane j
// reads the pairs k = j, j + LANES, ... of S (consecutive words across the group) and keeps
// its best (S << 10 | d: the least cost, then the least disparity, as the serial scan), and the
// group reduces them (`#import lanes`). A workgroup holds 64 / LANES pixels of one row.

const WG: u32 = 64u;
const PIXELS: u32 = WG / LANES;
const LANE_SLOTS: u32 = WG;
const NONE: u32 = 0xffffffffu;

#import lanes
#import sgm_choice

@group(0) @binding(1) var<storage, read> sums: array<u32>;

fn s_at(x: u32, row: u32, d: u32) -> u32 {
    let word = sums[(row * params.width + x) * (params.num_d2 / 2u) + d / 2u];
    return select(word & 0xffffu, word >> 16u, (d & 1u) == 1u);
}

@compute @workgroup_size(64)
fn main(ids: LaneIds, @builtin(workgroup_id) wg: vec3<u32>) {
    let p = params;
    let slot = lane_slot(ids);
    let lane = slot & (LANES - 1u);
    let x = wg.x * PIXELS + slot / LANES;
    // Every lane of the workgroup takes part in the reductions, inside the image or not.
    let live = x < p.width;
    let y = p.core_y0 + wg.y;
    let row = y - p.y0;
    let pairs = p.num_d2 / 2u;
    let range = disparity_range(x);
    let d_lo = u32(range.x);
    let d_hi = range.y;
    let any = live && d_hi >= i32(d_lo);
    let word0 = (row * p.width + x) * pairs;
    var best_local = NONE;
    for (var k = lane; k < pairs; k += LANES) {
        if (!any) {
            break;
        }
        let word = sums[word0 + k];
        for (var e = 0u; e < 2u; e++) {
            let d = 2u * k + e;
            if (d >= d_lo && i32(d) <= d_hi) {
                let s = (word >> (16u * e)) & 0xffffu;
                best_local = min(best_local, (s << 10u) | d);
            }
        }
    }
    let best = lane_min(ids, best_local);
    let best_d = best & 1023u;
    var second_local = NONE;
    for (var k = lane; k < pairs; k += LANES) {
        if (!any) {
            break;
        }
        let word = sums[word0 + k];
        for (var e = 0u; e < 2u; e++) {
            let d = 2u * k + e;
            if (d >= d_lo && i32(d) <= d_hi && (d + 1u < best_d || d > best_d + 1u)) {
                second_local = min(second_local, (word >> (16u * e)) & 0xffffu);
            }
        }
    }
    let second = lane_min(ids, second_local);
    // The right view: pixel x matches left pixel x + d_min + d.
    var right_local = NONE;
    for (var d = lane; d < p.num_d; d += LANES) {
        let xl = i32(x) + p.d_min + i32(d);
        if (live && xl >= 0 && xl < i32(p.width)) {
            right_local = min(right_local, (s_at(u32(xl), row, d) << 10u) | d);
        }
    }
    let right = lane_min(ids, right_local);
    if (!live || lane != 0u) {
        return;
    }
    let out = y * p.width + x;
    var result = f32_inf();
    if (any) {
        let best_s = best >> 10u;
        if (f32(best_s) <= p.uniqueness * f32(second)) {
            var frac = 0.0;
            if (p.subpixel != 0u && best_d > d_lo && best_d < u32(d_hi)) {
                let a = f32(s_at(x, row, best_d - 1u));
                let c = f32(s_at(x, row, best_d + 1u));
                frac = subpixel_offset(a, f32(best_s), c);
            }
            result = f32(p.d_min + i32(best_d)) + frac;
        }
    }
    disp_l[out] = result;
    disp_r[out] = select(-1.0, f32(p.d_min + i32(right & 1023u)), right != NONE);
}
