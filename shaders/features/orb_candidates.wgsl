// ORB's keypoint candidates of one pyramid level: FAST corners (features/orb_fast) at least
// `border` pixels (edgeThreshold) from the level's edges whose score beats all 8 neighbours'
// (OpenCV's non-maximum suppression, strict), appended through an atomic counter as (x, y,
// FAST score, 0); features/orb_harris then fills in their Harris responses, an invocation a
// candidate (here, a lane in lock step with pixels that are no corner would idle through it).

struct Params {
    width: u32,
    height: u32,
    border: i32,
    capacity: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> score: array<f32>;
// [0]: candidates found (may exceed the capacity); then 4 words a candidate.
@group(0) @binding(2) var<storage, read_write> out: array<atomic<u32>>;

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
    let slot = atomicAdd(&out[0], 1u);
    if (slot < params.capacity) {
        let at = 1u + 4u * slot;
        atomicStore(&out[at], u32(x));
        atomicStore(&out[at + 1u], u32(y));
        atomicStore(&out[at + 2u], bitcast<u32>(s));
        atomicStore(&out[at + 3u], 0u);
    }
}
