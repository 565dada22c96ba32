// Canny hysteresis, step 1: every candidate joins the union-find tree of the candidates
// among its 8 neighbours that come before it (left and the row above), so that each
// 8-connected set of candidates becomes one tree.
//
// Only the links a raster scan needs are made (Wu, Otoo and Suzuki's decision tree for
// 8-connectivity): the pixel above, when a candidate, already joins every other earlier
// neighbour; otherwise the pixel to the left (which joins the one above it) or the one above
// left, and the one above right. At most two unions a pixel instead of four. The first of
// them canny_nms already made when it stays inside its block of `block_rows` rows and four
// columns (not in the block's first row): that one is skipped here.
//
// An invocation owns one state word (four pixels of a row, see canny_nms) and reads it, the
// word before it and the three above; a word with no candidate costs one read.
#import union_find


struct Params {
    width: u32,
    height: u32,
    // State words per row, and the id stride (4 words).
    words: u32,
    stride: u32,
    block_rows: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> state: array<u32>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

fn state_byte(word: u32, q: u32) -> u32 {
    return (word >> (8u * q)) & 0xffu;
}

@compute @workgroup_size(64, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let k = gid.x;
    let y = gid.y;
    if (k >= p.words || y >= p.height) {
        return;
    }
    let cur = state[y * p.words + k];
    if (cur == 0u) {
        return;
    }
    // The row here from one pixel before the word, and the row above from one pixel before
    // to one pixel after, as state bytes; outside the image they are 0.
    var here = array<u32, 5>(0u, 0u, 0u, 0u, 0u);
    var above = array<u32, 6>(0u, 0u, 0u, 0u, 0u, 0u);
    if (k > 0u) {
        here[0] = state_byte(state[y * p.words + k - 1u], 3u);
    }
    for (var q = 0u; q < 4u; q++) {
        here[q + 1u] = state_byte(cur, q);
    }
    if (y > 0u) {
        let row = (y - 1u) * p.words;
        if (k > 0u) {
            above[0] = state_byte(state[row + k - 1u], 3u);
        }
        let mid = state[row + k];
        for (var q = 0u; q < 4u; q++) {
            above[q + 1u] = state_byte(mid, q);
        }
        if (k + 1u < p.words) {
            above[5] = state_byte(state[row + k + 1u], 0u);
        }
    }
    let id0 = y * p.stride + 4u * k;
    // Whether the links to the row above and to the left stay inside canny_nms's block.
    let inner_row = y % p.block_rows != 0u;
    for (var q = 0u; q < 4u; q++) {
        if (here[q + 1u] == 0u) {
            continue;
        }
        let i = id0 + q;
        let up = i - p.stride;
        if (above[q + 1u] != 0u) {
            if (!inner_row) {
                uf_union(i, up);
            }
            continue;
        }
        let made = inner_row && q > 0u;
        if (here[q] != 0u) {
            if (!made) {
                uf_union(i, i - 1u);
            }
        } else if (above[q] != 0u) {
            if (!made) {
                uf_union(i, up - 1u);
            }
        }
        if (above[q + 2u] != 0u) {
            uf_union(i, up + 1u);
        }
    }
}
