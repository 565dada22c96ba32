// The Harris responses of ORB's candidates of one pyramid level (features/orb_candidates'
// list), as ORB computes them (HarrisResponses: 3x3 Sobel sums over a 7x7 block of the 8-bit
// level, k = 0.04, scaled by (4 * 7 * 255)^-4), into each candidate's fourth word. An
// invocation a candidate, in a grid-stride loop over the list.
#import border

struct Params {
    width: u32,
    height: u32,
    capacity: u32,
    harris_k: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> level: array<f32>;
// [0]: candidates found (may exceed the capacity); then (x, y, score, Harris) a candidate.
@group(0) @binding(2) var<storage, read_write> list: array<u32>;

// The 8-bit grey level as a float; differences are exact small integers, turned into i32 by
// exact_int (no float-to-int conversion, which CPU back ends run one lane at a time).
fn grey(x: i32, y: i32) -> f32 {
    return round(level[u32(y) * params.width + u32(x)]);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let count = min(list[0], params.capacity);
    for (var k = gid.x; k < count; k += groups.x * 64u) {
        let at = 1u + 4u * k;
        let x = i32(list[at]);
        let y = i32(list[at + 1u]);
        var a = 0;
        var b = 0;
        var c = 0;
        for (var j = -3; j <= 3; j++) {
            for (var i = -3; i <= 3; i++) {
                let px = x + i;
                let py = y + j;
                let ix = exact_int((grey(px + 1, py) - grey(px - 1, py)) * 2.0
                    + (grey(px + 1, py - 1) - grey(px - 1, py - 1))
                    + (grey(px + 1, py + 1) - grey(px - 1, py + 1)));
                let iy = exact_int((grey(px, py + 1) - grey(px, py - 1)) * 2.0
                    + (grey(px - 1, py + 1) - grey(px - 1, py - 1))
                    + (grey(px + 1, py + 1) - grey(px + 1, py - 1)));
                a += ix * ix;
                b += iy * iy;
                c += ix * iy;
            }
        }
        let scale = 1.0 / (4.0 * 7.0 * 255.0);
        let scale_sq_sq = scale * scale * scale * scale;
        let fa = f32(a);
        let fb = f32(b);
        let fc = f32(c);
        let harris = (fa * fb - fc * fc - params.harris_k * (fa + fb) * (fa + fb)) * scale_sq_sq;
        list[at + 3u] = bitcast<u32>(harris);
    }
}
