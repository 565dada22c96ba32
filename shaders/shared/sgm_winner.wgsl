// What every SGM choice shares (`stereo/select`, `stereo/select_lanes`,
// `stereo/aggregate_choose`): the subpixel step and the disparities a left pixel may take. The
// importing kernel declares `params` with width, d_min, num_d and subpixel.

// The subpixel offset of the best disparity from the costs a, b, c at best - 1, best and
// best + 1: the parabola's vertex (subpixel 1) or the crossing of two lines of equal and
// opposite slope (2).
fn subpixel_offset(a: f32, b: f32, c: f32) -> f32 {
    var frac = 0.0;
    if (params.subpixel == 1u) {
        let den = a - 2.0 * b + c;
        if (den > 0.0) {
            frac = (a - c) / (2.0 * den);
        }
    } else {
        let den = 2.0 * (max(a, c) - b);
        if (den > 0.0) {
            frac = (a - c) / den;
        }
    }
    return frac;
}

// The disparities of left pixel x whose right pixel exists (0 <= x - d_min - d < width):
// [first, last], empty where last < first.
fn disparity_range(x: u32) -> vec2<i32> {
    let hi = i32(x) - params.d_min;
    let lo = i32(x) - params.d_min - i32(params.width) + 1;
    return vec2<i32>(max(lo, 0), min(hi, i32(params.num_d) - 1));
}
