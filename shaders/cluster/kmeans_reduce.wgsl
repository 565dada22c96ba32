// k-means, the partial sums of cluster/kmeans_assign added up in groups: output row r, word i
// is the sum of word i of input rows r * group .. (r + 1) * group (rows of `stride` words), in
// row order. The host repeats it until one row is left.

struct Params {
    rows: u32,
    stride: u32,
    group: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> partial: array<f32>;
@group(0) @binding(2) var<storage, read_write> total: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    let r = gid.y;
    let first = r * params.group;
    if (i >= params.stride || first >= params.rows) {
        return;
    }
    let last = min(first + params.group, params.rows);
    var s = 0.0;
    for (var q = first; q < last; q++) {
        s += partial[q * params.stride + i];
    }
    total[r * params.stride + i] = s;
}
