// Bit `n` of a census string, comparing a neighbour `a` with the centre `c` (or, centre-
// symmetric, with its mirror) under a noise threshold `t`: even bits say that `a` is darker
// by more than `t`, odd bits that it is brighter by at least `t`. With t = 0 an odd bit is the
// classic bit inverted, in both views alike, so Hamming distances are the classic census's;
// with t > 0 differences within the noise clear every bit, and a flat region costs the same at
// every disparity.
fn census_bit(a: f32, c: f32, n: u32, t: f32) -> bool {
    if ((n & 1u) == 0u) {
        return a < c - t;
    }
    return a >= c + t;
}
