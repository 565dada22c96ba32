// Hough lines, third pass: the accumulator's local maxima above the threshold, as
// cv2.HoughLines picks them (more votes than the bins before in distance and angle, at least
// as many as the bins after; bins past the accumulator's edges count 0), appended to a list.
// Words: [0] the peaks found (it may exceed the capacity: the host then runs again with
// room), [1 + 2k] the k-th peak's bin n * numrho + r, [2 + 2k] its votes. The host sorts them
// as OpenCV does (votes down, then the bin).

struct Params {
    numangle: u32,
    numrho: u32,
    threshold: u32,
    capacity: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> accum: array<u32>;
@group(0) @binding(2) var<storage, read_write> peaks: array<atomic<u32>>;

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let r = gid.x;
    let n = gid.y;
    let nr = params.numrho;
    if (r >= nr || n >= params.numangle) {
        return;
    }
    let i = n * nr + r;
    let v = accum[i];
    if (v <= params.threshold) {
        return;
    }
    var before = 0u;
    var after = 0u;
    var above = 0u;
    var below = 0u;
    if (r > 0u) {
        before = accum[i - 1u];
    }
    if (r + 1u < nr) {
        after = accum[i + 1u];
    }
    if (n > 0u) {
        above = accum[i - nr];
    }
    if (n + 1u < params.numangle) {
        below = accum[i + nr];
    }
    if (v > before && v >= after && v > above && v >= below) {
        let k = atomicAdd(&peaks[0], 1u);
        if (k < params.capacity) {
            atomicStore(&peaks[1u + 2u * k], i);
            atomicStore(&peaks[2u + 2u * k], v);
        }
    }
}
