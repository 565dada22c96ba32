// OpenCV's `fastAtan2(y, x)`: the angle of (x, y) in degrees, [0, 360), from an odd polynomial
// of degree 7 in the smaller-over-larger ratio (about 0.01 degree from the true angle). SIFT's
// orientation and descriptor histograms bin these angles, so gpucv uses the same polynomial to
// put borderline gradients in the bins OpenCV puts them in.

const ATAN_DEG: f32 = 57.29577951308232;

fn fast_atan2_deg(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    // OpenCV adds DBL_EPSILON (as a float) to the divisor so that (0, 0) gives 0.
    let eps = 2.220446049250313e-16;
    var c: f32;
    if (ax >= ay) {
        c = ay / (ax + eps);
    } else {
        c = ax / (ay + eps);
    }
    let c2 = c * c;
    var a = (((-0.04432655554792128 * ATAN_DEG * c2 + 0.1555786518463281 * ATAN_DEG) * c2
        - 0.3258083974640975 * ATAN_DEG) * c2 + 0.9997878412794807 * ATAN_DEG) * c;
    if (ax < ay) {
        a = 90.0 - a;
    }
    if (x < 0.0) {
        a = 180.0 - a;
    }
    if (y < 0.0) {
        a = 360.0 - a;
    }
    return a;
}
