// Canny hysteresis, step 1: every candidate joins the union-find tree of the candidates
// among its 8 neighbours that come before it (left and the row above), so that each
// 8-connected set of candidates becomes one tree, except that two strong pixels are never
// joined: a strong pixel is an edge on its own, and a weak one is an edge when its set
// reaches a strong pixel; the first strong pixel on any path from a weak one is reached by
// links that each have a weak end, so dropping the strong-strong links changes no weak
// pixel's answer, and on a dense edge map (mostly strong) it drops most of the unions.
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
    // The state bytes of each pixel's earlier neighbours, as words laid out as `cur` (byte
    // q for pixel q): left, up-left, up and up-right. Outside the image they are 0. Words
    // and shifts rather than arrays: the loop below holds the unions' loops, so it is not
    // unrolled, and an array indexed by q would live in memory.
    var left = cur << 8u;
    if (k > 0u) {
        left |= state[y * p.words + k - 1u] >> 24u;
    }
    var up = 0u;
    var up_left = 0u;
    var up_right = 0u;
    if (y > 0u) {
        let row = (y - 1u) * p.words;
        up = state[row + k];
        up_left = up << 8u;
        if (k > 0u) {
            up_left |= state[row + k - 1u] >> 24u;
        }
        up_right = up >> 8u;
        if (k + 1u < p.words) {
            up_right |= state[row + k + 1u] << 24u;
        }
    }
    let id0 = y * p.stride + 4u * k;
    // Whether the links to the row above and to the left stay inside canny_nms's block.
    let inner_row = y % p.block_rows != 0u;
    for (var q = 0u; q < 4u; q++) {
        let shift = 8u * q;
        let cls = (cur >> shift) & 0xffu;
        if (cls == 0u) {
            continue;
        }
        // The class a neighbour must differ from for its link to count: 2 (strong) where
        // this pixel is strong, none (4) where it is weak.
        let skip = select(4u, 2u, cls == 2u);
        let i = id0 + q;
        let above = i - p.stride;
        let u = (up >> shift) & 0xffu;
        if (u != 0u) {
            if (!inner_row && u != skip) {
                uf_union(i, above);
            }
            continue;
        }
        let made = inner_row && q > 0u;
        let l = (left >> shift) & 0xffu;
        let ul = (up_left >> shift) & 0xffu;
        if (l != 0u) {
            if (!made && l != skip) {
                uf_union(i, i - 1u);
            }
        } else if (ul != 0u) {
            if (!made && ul != skip) {
                uf_union(i, above - 1u);
            }
        }
        let ur = (up_right >> shift) & 0xffu;
        if (ur != 0u && ur != skip) {
            uf_union(i, above + 1u);
        }
    }
}
