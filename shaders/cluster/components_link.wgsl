// Connected components (cv2.connectedComponents), the links: every foreground pixel
// (non-zero) joins the union-find tree of each foreground neighbour before it in raster
// order (left and above; with 8-connectivity the two above diagonals too), so that each
// connected set becomes one tree whose root is its first pixel in raster order. The forest
// starts with every pixel its own parent (cleared by the host's pass before).
#import union_find

struct Params {
    width: u32,
    height: u32,
    // 4 or 8.
    connectivity: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

fn fg(x: i32, y: i32) -> bool {
    if (x < 0 || y < 0 || x >= i32(params.width) || y >= i32(params.height)) {
        return false;
    }
    return img[u32(y) * params.width + u32(x)] != 0.0;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let x = i32(gid.x);
    let y = i32(gid.y);
    if (gid.x >= params.width || gid.y >= params.height || !fg(x, y)) {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let w = params.width;
    if (fg(x - 1, y)) {
        uf_union(i, i - 1u);
    }
    if (fg(x, y - 1)) {
        uf_union(i, i - w);
    }
    if (params.connectivity == 8u) {
        if (fg(x - 1, y - 1)) {
            uf_union(i, i - w - 1u);
        }
        if (fg(x + 1, y - 1)) {
            uf_union(i, i - w + 1u);
        }
    }
}
