// Semi-global matching, the choice: for each pixel of the band's core rows, the disparity of
// least aggregated cost S (winner takes all), refined to subpixel (parabola or equiangular
// line through the neighbours' costs), refused when not unique (best > uniqueness x the best
// cost more than one disparity away) or when its right pixel does not exist; +inf marks it
// invalid. Also the right view's integer disparity, min over d of S(xr + d_min + d, d), for
// the left-right check (-1: none).

#import sgm_choice

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.core_rows) {
        return;
    }
    let x = gid.x;
    let y = p.core_y0 + gid.y;
    let row = y - p.y0;
    let out = y * p.width + x;
    let range = disparity_range(x);
    let d_lo = u32(range.x);
    let d_hi = range.y;
    var result = f32_inf();
    if (d_hi >= i32(d_lo)) {
        var best = 0xffffffffu;
        var best_d = d_lo;
        for (var d = d_lo; d <= u32(d_hi); d++) {
            let s = s_at(x, row, d);
            if (s < best) {
                best = s;
                best_d = d;
            }
        }
        var second = 0xffffffffu;
        for (var d = d_lo; d <= u32(d_hi); d++) {
            if (d + 1u < best_d || d > best_d + 1u) {
                second = min(second, s_at(x, row, d));
            }
        }
        if (f32(best) <= p.uniqueness * f32(second)) {
            var frac = 0.0;
            if (p.subpixel != 0u && best_d > d_lo && best_d < u32(d_hi)) {
                let a = f32(s_at(x, row, best_d - 1u));
                let c = f32(s_at(x, row, best_d + 1u));
                frac = subpixel_offset(a, f32(best), c);
            }
            result = f32(p.d_min + i32(best_d)) + frac;
        }
    }
    disp_l[out] = result;
    // Right view: pixel xr matches left pixel xr + d_min + d.
    var best_r = 0xffffffffu;
    var best_rd = -1;
    for (var d = 0u; d < p.num_d; d++) {
        let xl = i32(x) + p.d_min + i32(d);
        if (xl < 0 || xl >= i32(p.width)) {
            continue;
        }
        let s = s_at(u32(xl), row, d);
        if (s < best_r) {
            best_r = s;
            best_rd = p.d_min + i32(d);
        }
    }
    disp_r[out] = select(-1.0, f32(best_rd), best_rd >= p.d_min);
}
