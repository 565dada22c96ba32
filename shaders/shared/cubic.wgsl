// The weights of Keys' cubic convolution (a = -0.75, OpenCV's INTER_CUBIC) for the four taps
// at offsets -1, 0, 1, 2 from floor(x), given the fraction t = x - floor(x).
fn cubic_weights(t: f32) -> vec4<f32> {
    let a = -0.75;
    let w0 = ((a * (t + 1.0) - 5.0 * a) * (t + 1.0) + 8.0 * a) * (t + 1.0) - 4.0 * a;
    let w1 = ((a + 2.0) * t - (a + 3.0)) * t * t + 1.0;
    let w2 = ((a + 2.0) * (1.0 - t) - (a + 3.0)) * (1.0 - t) * (1.0 - t) + 1.0;
    return vec4<f32>(w0, w1, w2, 1.0 - w0 - w1 - w2);
}
