// ORB's FAST-9 corner score of one pyramid level, as cv2.FAST(threshold, nonmaxSuppression)
// scores it (shared/fast_score.wgsl) on the level's 8-bit grey levels, an invocation a pixel:
// the GPU shape (features/orb_fast_stream is the CPU adapters'). Pixels within 3 of the edge
// score 0 (what the non-maximum suppression of features/orb_candidates compares against, as
// OpenCV's score buffer holds).
#import fast_score

alias V = f32;

struct Params {
    width: u32,
    height: u32,
    threshold: i32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> level: array<f32>;
@group(0) @binding(2) var<storage, read_write> score: array<f32>;

// The circle, (dx, dy), clockwise from straight below.
const CIRCLE = array<vec2<i32>, 16>(
    vec2<i32>(0, 3), vec2<i32>(1, 3), vec2<i32>(2, 2), vec2<i32>(3, 1),
    vec2<i32>(3, 0), vec2<i32>(3, -1), vec2<i32>(2, -2), vec2<i32>(1, -3),
    vec2<i32>(0, -3), vec2<i32>(-1, -3), vec2<i32>(-2, -2), vec2<i32>(-3, -1),
    vec2<i32>(-3, 0), vec2<i32>(-3, 1), vec2<i32>(-2, 2), vec2<i32>(-1, 3),
);

// The 8-bit grey level, as a float (every difference below is an exact small integer, and no
// float-to-int conversion runs: CPU back ends convert one lane at a time).
fn grey(x: i32, y: i32) -> f32 {
    return round(level[u32(y) * params.width + u32(x)]);
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let x = i32(gid.x);
    let y = i32(gid.y);
    if (x >= w || y >= h) {
        return;
    }
    let at = u32(y) * params.width + u32(x);
    if (x < 3 || y < 3 || x >= w - 3 || y >= h - 3) {
        score[at] = 0.0;
        return;
    }
    let v = grey(x, y);
    var d: array<V, 16>;
#unroll k 16
    d[{k}] = v - grey(x + CIRCLE[{k}].x, y + CIRCLE[{k}].y);
#end_unroll
    score[at] = fast_score(d, f32(params.threshold));
}
