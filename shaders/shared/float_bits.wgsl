// +inf as the invalid marker of disparity and depth maps, tested by its bits: WGSL lets
// compilers assume float arithmetic never produces infinities or NaN, so neither is written
// as a literal nor compared as a float.

const F32_INF_BITS: u32 = 0x7f800000u;

// +inf (through a variable, so that no constant folding sees a non-finite value).
fn f32_inf() -> f32 {
    var bits = F32_INF_BITS;
    return bitcast<f32>(bits);
}

fn is_pos_inf(v: f32) -> bool {
    return bitcast<u32>(v) == F32_INF_BITS;
}

// Infinite or NaN: the exponent bits all set.
fn is_non_finite(v: f32) -> bool {
    return (bitcast<u32>(v) & F32_INF_BITS) == F32_INF_BITS;
}
