// Window sums of template matching, shared by its steps: sums kept about one of their own
// pixels, in blocks of eight.

const BLOCK: u32 = 8u;

// Sums over m pixels of (v - c_j) and (v - c_j)^2 made those of (v - c).
fn shifted(s: vec2<f32>, c_j: f32, c: f32, m: f32) -> vec2<f32> {
    let d = c_j - c;
    return vec2<f32>(s.x + m * d, s.y + 2.0 * d * s.x + m * d * d);
}
