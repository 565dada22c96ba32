// ORB's keypoint candidates of one pyramid level: FAST corners (features/orb_fast) at least
// `border` pixels (edgeThreshold) from the level's edges whose score beats all 8 neighbours'
// (OpenCV's non-maximum suppression, strict), each with its Harris response as ORB computes
// it (HarrisResponses: 3x3 Sobel sums over a 7x7 block of the 8-bit level, k = 0.04, scaled by
// (4 * 7 * 255)^-4), appended through an atomic counter as (x, y, FAST score, Harris).
#import border

struct Params {
    width: u32,
    height: u32,
    border: i32,
    capacity: u32,
    harris_k: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> level: array<f32>;
@group(0) @binding(2) var<storage, read> score: array<f32>;
// [0]: candidates found (may exceed the capacity); then 4 words a candidate.
@group(0) @binding(3) var<storage, read_write> out: array<atomic<u32>>;

// The 8-bit grey level as a float; differences are exact small integers, turned into i32 by
// exact_int (no float-to-int conversion, which CPU back ends run one lane at a time).
fn grey(x: i32, y: i32) -> f32 {
    return round(level[u32(y) * params.width + u32(x)]);
}

fn score_at(x: i32, y: i32) -> f32 {
    return score[u32(y) * params.width + u32(x)];
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let x = i32(gid.x);
    let y = i32(gid.y);
    let b = params.border;
    if (x < b || y < b || x >= w - b || y >= h - b) {
        return;
    }
    let s = score_at(x, y);
    if (s <= 0.0) {
        return;
    }
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            if ((dx != 0 || dy != 0) && !(s > score_at(x + dx, y + dy))) {
                return;
            }
        }
    }
    var a = 0;
    var bb = 0;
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
            bb += iy * iy;
            c += ix * iy;
        }
    }
    let scale = 1.0 / (4.0 * 7.0 * 255.0);
    let scale_sq_sq = scale * scale * scale * scale;
    let fa = f32(a);
    let fb = f32(bb);
    let fc = f32(c);
    let harris = (fa * fb - fc * fc - params.harris_k * (fa + fb) * (fa + fb)) * scale_sq_sq;
    let slot = atomicAdd(&out[0], 1u);
    if (slot < params.capacity) {
        let at = 1u + 4u * slot;
        atomicStore(&out[at], u32(x));
        atomicStore(&out[at + 1u], u32(y));
        atomicStore(&out[at + 2u], bitcast<u32>(s));
        atomicStore(&out[at + 3u], bitcast<u32>(harris));
    }
}
