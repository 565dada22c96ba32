// ORB's orientation and rotated BRIEF descriptor of the keypoints of one pyramid level, as
// cv2.ORB computes them (IC_Angle, computeOrbDescriptors): the angle of the intensity centroid
// of the circular patch of radius 15 (row half-widths `umax`) on the 8-bit level, by
// fastAtan2; then 256 comparisons of point pairs of the sampling pattern, rotated by that
// angle and rounded, on the level blurred by a 7x7 Gaussian of sigma 2, a bit set where the
// first point is darker. One invocation a keypoint.
#import fast_atan

struct Params {
    width: u32,
    count: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> level: array<f32>;
@group(0) @binding(2) var<storage, read> blurred: array<f32>;
// (x, y) in level pixels, two words a keypoint.
@group(0) @binding(3) var<storage, read> points: array<u32>;
// Row half-widths of the patch for v = 0..15, then the pattern: 256 pairs (x1, y1, x2, y2).
@group(0) @binding(4) var<storage, read> tables: array<i32>;
// Nine words a keypoint: the angle (degrees, f32 bits), then the 32 bytes.
@group(0) @binding(5) var<storage, read_write> out: array<u32>;

const HALF: i32 = 15;

fn grey(x: i32, y: i32) -> i32 {
    return i32(round(level[u32(y) * params.width + u32(x)]));
}

fn blurred_grey(x: i32, y: i32) -> f32 {
    return round(blurred[u32(y) * params.width + u32(x)]);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= params.count) {
        return;
    }
    let cx = i32(points[2u * k]);
    let cy = i32(points[2u * k + 1u]);
    var m10 = 0;
    var m01 = 0;
    for (var u = -HALF; u <= HALF; u++) {
        m10 += u * grey(cx + u, cy);
    }
    for (var v = 1; v <= HALF; v++) {
        var v_sum = 0;
        let d = tables[v];
        for (var u = -d; u <= d; u++) {
            let plus = grey(cx + u, cy + v);
            let minus = grey(cx + u, cy - v);
            v_sum += plus - minus;
            m10 += u * (plus + minus);
        }
        m01 += v * v_sum;
    }
    let angle = fast_atan2_deg(f32(m01), f32(m10));
    let rad = angle * (3.14159265358979 / 180.0);
    let a = cos(rad);
    let b = sin(rad);
    let base = 9u * k;
    out[base] = bitcast<u32>(angle);
    for (var word = 0u; word < 8u; word++) {
        var bits = 0u;
        for (var bit = 0u; bit < 32u; bit++) {
            let p = 16 + 4 * i32(word * 32u + bit);
            let x1 = f32(tables[p]);
            let y1 = f32(tables[p + 1]);
            let x2 = f32(tables[p + 2]);
            let y2 = f32(tables[p + 3]);
            let t0 = blurred_grey(cx + i32(round(x1 * a - y1 * b)), cy + i32(round(x1 * b + y1 * a)));
            let t1 = blurred_grey(cx + i32(round(x2 * a - y2 * b)), cy + i32(round(x2 * b + y2 * a)));
            bits |= select(0u, 1u << bit, t0 < t1);
        }
        out[base + 1u + word] = bits;
    }
}
