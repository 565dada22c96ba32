// Hough lines, first pass: the edge pixels (non-zero, as cv2.HoughLines takes an 8-bit edge
// map) appended to a list by an atomic counter. Words: [0] the count, [1 + k] the k-th point
// as x | y << 16 (in no particular order: the votes do not depend on it).

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> edges: array<f32>;
@group(0) @binding(2) var<storage, read_write> points: array<atomic<u32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    if (edges[gid.y * params.width + gid.x] != 0.0) {
        let k = atomicAdd(&points[0], 1u);
        atomicStore(&points[1u + k], gid.x | (gid.y << 16u));
    }
}
