// The CPU shape of SIFT's description gives an invocation a point, and a dispatch one layer's
// Gaussian image: this kernel lists each layer's candidates apart, so that those dispatches
// run only their own (the GPU shape's workgroups skip the others at no cost; lanes in lock
// step cannot). One invocation a candidate, in a grid-stride loop.
//
// The index: [0 .. 8) the candidates of each layer (0 to MAX_LAYERS + 2), then from word 8 a
// segment of `seg_capacity` candidate numbers per layer.

struct Params {
    cand_offset: u32,
    cand_capacity: u32,
    seg_capacity: u32,
    stride: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// The point list (shared/sift_points.wgsl), or the host's list of given keypoints: [1] the
// candidates, 8 words each from cand_offset on, the layer third.
@group(0) @binding(1) var<storage, read> candidates: array<u32>;
@group(0) @binding(2) var<storage, read_write> index: array<atomic<u32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = min(candidates[1], params.cand_capacity);
    for (var item = gid.x; item < count; item += params.stride) {
        let layer = min(candidates[params.cand_offset + 8u * item + 2u], 7u);
        let k = atomicAdd(&index[layer], 1u);
        if (k < params.seg_capacity) {
            atomicStore(&index[8u + layer * params.seg_capacity + k], item);
        }
    }
}
