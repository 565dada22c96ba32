// Canny hysteresis, step 2: every candidate points straight at its root (path compression),
// and every strong pixel marks its root: bit 2 of the root's state says "this set touches a
// strong pixel", so the whole set is an edge.
#import union_find

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> state: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = params.width;
    if (gid.x >= w || gid.y >= params.height) {
        return;
    }
    let i = gid.y * w + gid.x;
    let s = atomicLoad(&state[i]) & 3u;
    if (s == 0u) {
        return;
    }
    let root = uf_find(i);
    atomicStore(&parent[i], root);
    if (s == 2u) {
        atomicOr(&state[root], 4u);
    }
}
