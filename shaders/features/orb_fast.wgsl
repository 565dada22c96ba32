// ORB's FAST-9 corner score of one pyramid level, as cv2.FAST(threshold, nonmaxSuppression)
// scores it (cornerScore<16>): the 16 pixels of the radius-3 Bresenham circle against the
// centre, d = centre - pixel on the level's 8-bit grey levels; a pixel is a corner when 9
// contiguous circle pixels are all darker or all brighter by more than the threshold, and its
// score is then the largest threshold for which it still is (the best arc's smallest |d|,
// less one). Non-corners, and pixels within 3 of the edge, score 0 (what the non-maximum
// suppression of features/orb_candidates compares against, as OpenCV's score buffer holds).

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
    var d: array<f32, 16>;
#unroll k 16
    d[{k}] = v - grey(x + CIRCLE[{k}].x, y + CIRCLE[{k}].y);
#end_unroll
    // The best arc of 9 either way: the largest, over the 16 starts, of the arc's smallest d
    // (darker circle) and of its smallest -d (brighter circle). Minima over runs of 2, 4 and 8
    // first, so that each arc takes two more.
    var lo2: array<f32, 16>;
    var hi2: array<f32, 16>;
#unroll k 16
    lo2[{k}] = min(d[{k}], d[{(k + 1) % 16}]);
    hi2[{k}] = max(d[{k}], d[{(k + 1) % 16}]);
#end_unroll
    var lo4: array<f32, 16>;
    var hi4: array<f32, 16>;
#unroll k 16
    lo4[{k}] = min(lo2[{k}], lo2[{(k + 2) % 16}]);
    hi4[{k}] = max(hi2[{k}], hi2[{(k + 2) % 16}]);
#end_unroll
    var dark = -1000.0;
    var bright = -1000.0;
#unroll k 16
    dark = max(dark, min(min(lo4[{k}], lo4[{(k + 4) % 16}]), d[{(k + 8) % 16}]));
    bright = max(bright, -max(max(hi4[{k}], hi4[{(k + 4) % 16}]), d[{(k + 8) % 16}]));
#end_unroll
    let best = max(dark, bright);
    score[at] = select(0.0, best - 1.0, best > f32(params.threshold));
}
