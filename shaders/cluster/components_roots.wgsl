// Connected components, the roots: each foreground pixel's tree root (its component's first
// pixel in raster order), background pixels UF_NONE; with `every` (mean-shift segments)
// every pixel is foreground and `img` is not read.
#import union_find

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    every: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> roots: array<u32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let i = gid.y * params.width + gid.x;
    if (params.every == 0u && img[i] == 0.0) {
        roots[i] = UF_NONE;
    } else {
        roots[i] = uf_find(i);
    }
}
