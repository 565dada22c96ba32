// Hough transforms, first pass: the edge pixels (non-zero, as cv2.HoughLines takes an 8-bit edge
// map) appended to a list by an atomic counter. Words: [0] the count, [1 + k] the k-th point
// as x | y << 16 (in no particular order: the votes do not depend on it). An invocation
// takes SEG pixels along a row (a specialisation: 1 on GPUs, more on CPU adapters, where each
// invocation and each atomic costs) and appends its points with one atomic.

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
    let x0 = gid.x * SEG;
    if (x0 >= params.width || gid.y >= params.height) {
        return;
    }
    let end = min(x0 + SEG, params.width);
    let row = gid.y * params.width;
    var found: array<u32, SEG>;
    var n = 0u;
    for (var x = x0; x < end; x++) {
        if (edges[row + x] != 0.0) {
            found[n] = x | (gid.y << 16u);
            n++;
        }
    }
    if (n == 0u) {
        return;
    }
    let k = atomicAdd(&points[0], n);
    for (var i = 0u; i < n; i++) {
        atomicStore(&points[1u + k + i], found[i]);
    }
}
