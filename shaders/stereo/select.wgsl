// Semi-global matching, the choice, the CPU shape: for each pixel of the band's core rows, the
// disparity of least aggregated cost S (winner takes all), refined to subpixel (parabola or
// equiangular line through the neighbours' costs), refused when not unique (best >
// uniqueness x the best cost more than one disparity away) or when its right pixel does not
// exist; +inf marks it invalid. Also the right view's integer disparity, min over d of
// S(xr + d_min + d, d), for the left-right check (-1: none).
//
// An invocation walks one row from left to right. It reads each pixel's S once, as vec4s (8
// disparities each), into registers (MAX_D, a multiple of 16, is a specialisation and every
// loop over disparities is unrolled: see `stereo/aggregate`), and chooses from them as
// `stereo/aggregate_choose` does (`shared/sgm_pick.wgsl`). The right view's minima come from the same reads: right[k] holds the
// best key so far of right pixel x - d_min - k, which left pixel x reaches at disparity k;
// each step shifts them one place, and right pixel x - d_min - (MAX_D - 1) is then complete.

#import sgm_choice
#import sgm_pick

@group(0) @binding(1) var<storage, read> sums: array<vec4<u32>>;

// vec4s of S per pixel.
const SG: u32 = MAX_D / 8u;

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.core_rows) {
        return;
    }
    let y = p.core_y0 + gid.x;
    let row = y - p.y0;
    let w = i32(p.width);
    var s: array<u32, MAX_D>;
    var right: array<u32, MAX_D>;
#unroll d MAX_D
    right[{d}] = NONE;
#end_unroll
    // The last step completes right pixel w - 1 (or passes the last left pixel).
    let steps = max(w + p.d_min + i32(MAX_D) - 1, w);
    for (var xi = 0; xi < steps; xi++) {
        let x = u32(xi);
        if (xi < w) {
            let at = (row * p.width + x) * SG;
#unroll q MAX_D / 8
            {
                let words = sums[at + {q}u];
#unroll c 4
                s[{8 * q + 2 * c}] = words[{c}] & 0xffffu;
                s[{8 * q + 2 * c + 1}] = words[{c}] >> 16u;
#end_unroll
            }
#end_unroll
            let result = choose_left(&s, x);
            disp_l[y * p.width + x] = result;
#unroll k MAX_D - 1
            right[{MAX_D - 1 - k}] = min(right[{MAX_D - 2 - k}], select(NONE, (s[{MAX_D - 1 - k}] << 10u) | {MAX_D - 1 - k}u, {MAX_D - 1 - k}u < NUM_D));
#end_unroll
            right[0] = (s[0] << 10u) | 0u;
        } else {
#unroll k MAX_D - 1
            right[{MAX_D - 1 - k}] = right[{MAX_D - 2 - k}];
#end_unroll
            right[0] = NONE;
        }
        // Right pixel x - d_min - (MAX_D - 1) has had all its candidates.
        let xr = xi - p.d_min - i32(MAX_D - 1u);
        if (xr >= 0 && xr < w) {
            let key = right[MAX_D - 1u];
            disp_r[y * p.width + u32(xr)] = select(f32(p.d_min + i32(key & 1023u)), -1.0, key == NONE);
        }
    }
}
