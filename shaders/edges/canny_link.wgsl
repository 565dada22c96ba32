// Canny hysteresis, step 1: every candidate joins the union-find tree of each candidate among
// its 8 neighbours (looking left and up; the others look back at it), so that each
// 8-connected set of candidates becomes one tree.
#import union_find

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> state: array<u32>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = params.width;
    if (gid.x >= w || gid.y >= params.height) {
        return;
    }
    let i = gid.y * w + gid.x;
    if (state[i] == 0u) {
        return;
    }
    if (gid.x > 0u && state[i - 1u] != 0u) {
        uf_union(i, i - 1u);
    }
    if (gid.y > 0u) {
        let up = i - w;
        if (gid.x > 0u && state[up - 1u] != 0u) {
            uf_union(i, up - 1u);
        }
        if (state[up] != 0u) {
            uf_union(i, up);
        }
        if (gid.x + 1u < w && state[up + 1u] != 0u) {
            uf_union(i, up + 1u);
        }
    }
}
