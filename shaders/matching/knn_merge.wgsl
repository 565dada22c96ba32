// The final K matches of each query from the K best of every slice of the trains
// (`matching/knn_match` with several slices): merged in (distance, train index) order, L2's
// distance then rooted. An invocation per query.

struct Params {
    queries: u32,
    slices: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> partial: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;

#import knn_rank

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let qi = gid.x;
    if (qi >= p.queries) {
        return;
    }
    var rank = rank_empty();
    let first = qi * p.slices * K;
    for (var j = 0u; j < p.slices * K; j++) {
        let m = partial[first + j];
        if (m.y >= 0.0) {
            rank_insert(&rank, m.x, i32(m.y));
        }
    }
#unroll k K
    dst[qi * K + {k}u] = rank_slot(rank.d[{k}], rank.i[{k}], true);
#end_unroll
}
