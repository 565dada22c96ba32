// Brute-force k-nearest-neighbour matching of descriptors, as cv2.BFMatcher's knnMatch: for
// each query descriptor, the K train descriptors nearest under the norm (NORM 0: L1, 1: L2,
// 2: Hamming), nearest first, equal distances in train order. Descriptors are rows of WORDS
// vec4<u32> (float descriptors by their bits, binary ones as their bytes, both zero-padded).
//
// A workgroup owns 64 queries (each held in registers) and one slice of the trains, which it
// stages TILE at a time in workgroup memory, so that each train is read once per workgroup
// rather than once per query. With one slice it writes the final matches; with several, each
// slice writes its own K best (L2 still squared) and `matching/knn_merge` merges them. An
// optional mask (a bit per query-train pair, rows of `mask_words` u32) leaves out the pairs
// whose bit is clear; with `mask_transposed` its rows are the trains (the cross-check's
// backward search, whose queries are the mask's trains). Slots without a match hold
// (MATCH_NONE, -1).

struct Params {
    queries: u32,
    trains: u32,
    slice_len: u32,
    slices: u32,
    use_mask: u32,
    mask_words: u32,
    mask_transposed: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> query: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> train: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> mask: array<u32>;
// (distance, train index) per query, slice and rank.
@group(0) @binding(4) var<storage, read_write> dst: array<vec2<f32>>;

#import knn_rank

var<workgroup> tile: array<vec4<u32>, TILE * WORDS>;

// One word's share of the distance: absolute differences, squared differences or differing
// bits (exact integers below 2^24).
fn part(a: vec4<u32>, b: vec4<u32>) -> f32 {
    if (NORM == 2u) {
        let bits = countOneBits(a ^ b);
        return f32(bits.x + bits.y + bits.z + bits.w);
    }
    let d = bitcast<vec4<f32>>(a) - bitcast<vec4<f32>>(b);
    if (NORM == 1u) {
        return dot(d, d);
    }
    let e = abs(d);
    return (e.x + e.y) + (e.z + e.w);
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let p = params;
    let qi = wid.x * 64u + lane;
    let live = qi < p.queries;
    let part_index = wid.y;
    let t0 = part_index * p.slice_len;
    let t1 = min(t0 + p.slice_len, p.trains);
    var q: array<vec4<u32>, WORDS>;
    if (live) {
#unroll w WORDS
        q[{w}] = query[qi * WORDS + {w}u];
#end_unroll
    }
    var rank = rank_empty();
    for (var base = t0; base < t1; base += TILE) {
        let n = min(TILE, t1 - base);
        for (var i = lane; i < n * WORDS; i += 64u) {
            tile[i] = train[base * WORDS + i];
        }
        workgroupBarrier();
        if (live) {
            for (var j = 0u; j < n; j++) {
                let t = base + j;
                if (p.use_mask != 0u) {
                    // The pair's (row, column) in the mask: (query, train), or transposed.
                    var rc = vec2<u32>(qi, t);
                    if (p.mask_transposed != 0u) {
                        rc = vec2<u32>(t, qi);
                    }
                    let bit = (mask[rc.x * p.mask_words + rc.y / 32u] >> (rc.y % 32u)) & 1u;
                    if (bit == 0u) {
                        continue;
                    }
                }
                var acc = 0.0;
#unroll w WORDS
                acc += part(q[{w}], tile[j * WORDS + {w}u]);
#end_unroll
                rank_insert(&rank, acc, i32(t));
            }
        }
        workgroupBarrier();
    }
    if (live) {
        let out = (qi * p.slices + part_index) * K;
        let last = p.slices == 1u;
#unroll k K
        dst[out + {k}u] = rank_slot(rank.d[{k}], rank.i[{k}], last);
#end_unroll
    }
}
