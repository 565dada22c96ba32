// k-means (cv2.kmeans), one Lloyd step: each sample's nearest centre (squared L2 over the
// dimensions in order, the first of equal distances, as OpenCV), or with `keep` its own
// label's distance (OpenCV's last pass, which does not move samples), and per invocation the
// partial sums the next centres and the compactness come from: an invocation takes `chunk`
// consecutive samples and writes one row of `stride` words: the coordinate sums of each
// cluster (k * dims), its count (k), and the sum of the samples' distances (1).

struct Params {
    n: u32,
    dims: u32,
    k: u32,
    // 1: keep the labels, only measure the distances.
    keep: u32,
    chunk: u32,
    stride: u32,
    _pad0: u32,
    _pad1: u32,
}

// Room for the sums of one invocation: k * (dims + 1) + 1 words at most.
const ROOM: u32 = 328u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> data: array<f32>;
@group(0) @binding(2) var<storage, read> centres: array<f32>;
@group(0) @binding(3) var<storage, read_write> labels: array<u32>;
@group(0) @binding(4) var<storage, read_write> partial: array<f32>;

fn distance(s: u32, c: u32) -> f32 {
    var d = 0.0;
    for (var j = 0u; j < params.dims; j++) {
        let t = data[s * params.dims + j] - centres[c * params.dims + j];
        d += t * t;
    }
    return d;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let first = gid.x * params.chunk;
    if (first >= params.n) {
        return;
    }
    let last = min(first + params.chunk, params.n);
    let counts = params.k * params.dims;
    var acc: array<f32, ROOM>;
    for (var i = 0u; i < params.stride; i++) {
        acc[i] = 0.0;
    }
    for (var s = first; s < last; s++) {
        var best = labels[s];
        var d = 0.0;
        if (params.keep != 0u) {
            d = distance(s, best);
        } else {
            d = distance(s, 0u);
            best = 0u;
            for (var c = 1u; c < params.k; c++) {
                let e = distance(s, c);
                if (e < d) {
                    d = e;
                    best = c;
                }
            }
            labels[s] = best;
        }
        for (var j = 0u; j < params.dims; j++) {
            acc[best * params.dims + j] += data[s * params.dims + j];
        }
        acc[counts + best] += 1.0;
        acc[counts + params.k] += d;
    }
    let row = gid.x * params.stride;
    for (var i = 0u; i < params.stride; i++) {
        partial[row + i] = acc[i];
    }
}
