// The left view's choice of the CPU shape (`stereo/select`, `stereo/aggregate_choose`) at left
// pixel x from its aggregated costs S in registers: the disparity of least S (winner takes
// all), refined to subpixel (parabola or equiangular), refused (+inf) when not unique (best >
// uniqueness x the best cost more than one disparity away) or when no right pixel exists.
// Keys S << 10 | d have as their minimum the least cost and, among equal costs, the least
// disparity, as a serial scan finds. Every loop is unrolled (`#unroll`), so S stays in
// registers. The importing kernel defines NUM_D and MAX_D and declares `params` (with
// uniqueness, subpixel and what `sgm_winner` reads).
#import float_bits
#import sgm_winner

const NONE: u32 = 0xffffffffu;

fn choose_left(s: ptr<function, array<u32, MAX_D>>, x: u32) -> f32 {
    let range = disparity_range(x);
    var result = f32_inf();
    var best_key = NONE;
    // The range depends on x only, so every lane of a row group takes the same branch:
    // away from the left edge it is every disparity and needs no test.
    if (range.x == 0 && range.y == i32(NUM_D) - 1) {
#unroll d NUM_D
        best_key = min(best_key, ((*s)[{d}] << 10u) | {d}u);
#end_unroll
    } else if (range.y >= range.x) {
#unroll d NUM_D
        best_key = min(best_key, select(NONE, ((*s)[{d}] << 10u) | {d}u, {d} >= range.x && {d} <= range.y));
#end_unroll
    }
    if (best_key != NONE) {
        let best = best_key >> 10u;
        let best_d = i32(best_key & 1023u);
        // The least cost more than one disparity away, and the neighbours' costs.
        var second = NONE;
        var a = 0u;
        var c = 0u;
        if (range.x == 0 && range.y == i32(NUM_D) - 1) {
#unroll d NUM_D
            {
                let t = u32({d} - best_d + 1);
                second = min(second, select(NONE, (*s)[{d}], t > 2u));
                a = select(a, (*s)[{d}], t == 0u);
                c = select(c, (*s)[{d}], t == 2u);
            }
#end_unroll
        } else {
#unroll d NUM_D
            {
                let t = u32({d} - best_d + 1);
                let inside = {d} >= range.x && {d} <= range.y;
                second = min(second, select(NONE, (*s)[{d}], t > 2u && inside));
                a = select(a, (*s)[{d}], t == 0u);
                c = select(c, (*s)[{d}], t == 2u);
            }
#end_unroll
        }
        if (f32(best) <= params.uniqueness * f32(second)) {
            var frac = 0.0;
            if (params.subpixel != 0u && best_d > range.x && best_d < range.y) {
                frac = subpixel_offset(f32(a), f32(best), f32(c));
            }
            result = f32(params.d_min + best_d) + frac;
        }
    }
    return result;
}
