// Canny hysteresis, step 2: every candidate points straight at its root (path compression),
// and every strong pixel marks its root: bit 2 of the root's state byte says "this set
// touches a strong pixel", so the whole set is an edge. An invocation owns one state word
// (four pixels of a row, see canny_nms).
#import union_find

struct Params {
    width: u32,
    height: u32,
    words: u32,
    stride: u32,
    block_rows: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

@compute @workgroup_size(64, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let k = gid.x;
    if (k >= p.words || gid.y >= p.height) {
        return;
    }
    // Marks only set bit 2, so the candidate bits read here are final.
    let word = atomicLoad(&state[gid.y * p.words + k]) & 0x03030303u;
    if (word == 0u) {
        return;
    }
    for (var q = 0u; q < 4u; q++) {
        let s = (word >> (8u * q)) & 3u;
        if (s == 0u) {
            continue;
        }
        let i = gid.y * p.stride + 4u * k + q;
        let root = uf_find(i);
        atomicStore(&parent[i], root);
        // Marked once: in a large set most strong pixels find the mark already there, and a
        // read is cheaper than contending for the root's word.
        let bit = 4u << (8u * (root & 3u));
        if (s == 2u && (atomicLoad(&state[root >> 2u]) & bit) == 0u) {
            atomicOr(&state[root >> 2u], bit);
        }
    }
}
