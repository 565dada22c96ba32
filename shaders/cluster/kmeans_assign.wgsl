// k-means (cv2.kmeans), one Lloyd step (DIMS, the values of a sample, is a specialisation):
// each sample's nearest centre (squared L2 over the dimensions in order, the first of equal
// distances, as OpenCV), or with `keep` its own label's distance (OpenCV's last pass, which
// does not move samples), and per invocation the partial sums the next centres and the
// compactness come from: an invocation takes `chunk`
// consecutive samples and writes one row of `stride` words: the coordinate sums of each
// cluster (k * dims), its count (k), and the sum of the samples' distances (1).

struct Params {
    n: u32,
    // DIMS again (the layout the host writes).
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

// The sample's values (DIMS, a specialisation, of them).
fn sample(s: u32) -> array<f32, DIMS> {
    var v: array<f32, DIMS>;
#unroll j DIMS
    v[{j}] = data[s * DIMS + {j}u];
#end_unroll
    return v;
}

fn distance(v: array<f32, DIMS>, c: u32) -> f32 {
    var d = 0.0;
#unroll j DIMS
    {
        let t = v[{j}] - centres[c * DIMS + {j}u];
        d += t * t;
    }
#end_unroll
    return d;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let first = gid.x * params.chunk;
    if (first >= params.n) {
        return;
    }
    let last = min(first + params.chunk, params.n);
    let counts = params.k * DIMS;
    var acc: array<f32, ROOM>;
    for (var i = 0u; i < params.stride; i++) {
        acc[i] = 0.0;
    }
    for (var s = first; s < last; s++) {
        let v = sample(s);
        var best = 0u;
        var d = 0.0;
        if (params.keep != 0u) {
            best = labels[s];
            d = distance(v, best);
        } else {
            d = distance(v, 0u);
            for (var c = 1u; c < params.k; c++) {
                let e = distance(v, c);
                if (e < d) {
                    d = e;
                    best = c;
                }
            }
            labels[s] = best;
        }
#unroll j DIMS
        acc[best * DIMS + {j}u] += v[{j}];
#end_unroll
        acc[counts + best] += 1.0;
        acc[counts + params.k] += d;
    }
    let row = gid.x * params.stride;
    for (var i = 0u; i < params.stride; i++) {
        partial[row + i] = acc[i];
    }
}
