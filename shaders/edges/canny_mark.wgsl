// Canny hysteresis, step 2: every weak candidate points straight at its root (path
// compression), and a strong pixel marks its root where the root may be weak: bit 2 of the
// root's state byte says "this set touches a strong pixel", so the whole set is an edge.
// A strong pixel that is a root needs no mark (canny_output reads the root's class), nor one
// whose parent is strong: that parent marks the same root (or is it). So along any chain of
// strong pixels only the last, whose parent is weak, walks to the root. An invocation owns
// one state word (four pixels of a row, see canny_nms).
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
        if (s == 1u) {
            // Weak: canny_output reads its root. Strong pixels' parents are never changed
            // here, so compressing weak ones races with nothing that matters.
            atomicStore(&parent[i], uf_find(i));
            continue;
        }
        let up = atomicLoad(&parent[i]);
        if (up == i || ((atomicLoad(&state[up >> 2u]) >> (8u * (up & 3u))) & 2u) != 0u) {
            continue;
        }
        let root = uf_find(up);
        // Marked once: in a large set most strong pixels find the mark already there, and a
        // read is cheaper than contending for the root's word.
        let bit = 4u << (8u * (root & 3u));
        let rs = atomicLoad(&state[root >> 2u]);
        if ((rs & (bit | (bit >> 1u))) == 0u) {
            atomicOr(&state[root >> 2u], bit);
        }
    }
}
