// Hough circles, the centres: the accumulator's cells (rows 1 ..= arows, columns 1 ..= acols
// of the (arows + 2) x (acols + 2) accumulator, as OpenCV scans it) with more votes than the
// threshold, more than the cells before them in x and y and at least as many as those after,
// appended to a list: [0] the count (it may exceed the capacity: the host then runs again
// with room), [1 + 2k] the k-th centre's cell y * (acols + 2) + x, [2 + 2k] its votes.

struct Params {
    acols: u32,
    arows: u32,
    threshold: u32,
    capacity: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> accum: array<u32>;
@group(0) @binding(2) var<storage, read_write> centres: array<atomic<u32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = gid.x + 1u;
    let y = gid.y + 1u;
    if (x > params.acols || y > params.arows) {
        return;
    }
    let step = params.acols + 2u;
    let i = y * step + x;
    let v = accum[i];
    if (v > params.threshold && v > accum[i - 1u] && v >= accum[i + 1u] && v > accum[i - step]
        && v >= accum[i + step]) {
        let k = atomicAdd(&centres[0], 1u);
        if (k < params.capacity) {
            atomicStore(&centres[1u + 2u * k], i);
            atomicStore(&centres[2u + 2u * k], v);
        }
    }
}
