// goodFeaturesToTrack, candidates: pixels not on the image's outer ring whose response is
// above quality x the largest response, non-zero, and not below any of its 8 neighbours (a
// 3x3 dilation, as OpenCV), appended to a list of (x, y, response) through an atomic counter.
// The list is sorted and thinned to the minimum distance by the caller.

struct Params {
    width: u32,
    height: u32,
    quality: f32,
    capacity: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> resp: array<f32>;
@group(0) @binding(2) var<storage, read> max_key: array<u32>;
// [0]: the number of candidates found (may exceed the capacity); then (x, y, bits) triples.
@group(0) @binding(3) var<storage, read_write> out: array<atomic<u32>>;

fn from_key(k: u32) -> f32 {
    return bitcast<f32>(select(~k, k & 0x7fffffffu, (k & 0x80000000u) != 0u));
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x < 1u || gid.y < 1u || gid.x + 1u >= p.width || gid.y + 1u >= p.height) {
        return;
    }
    let i = gid.y * p.width + gid.x;
    let v = resp[i];
    let threshold = from_key(max_key[0]) * p.quality;
    if (!(v > threshold) || v == 0.0) {
        return;
    }
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let j = u32(i32(i) + dy * i32(p.width) + dx);
            if (resp[j] > v) {
                return;
            }
        }
    }
    let slot = atomicAdd(&out[0], 1u);
    if (slot < p.capacity) {
        atomicStore(&out[1u + 3u * slot], gid.x);
        atomicStore(&out[2u + 3u * slot], gid.y);
        atomicStore(&out[3u + 3u * slot], bitcast<u32>(v));
    }
}
