// Mean-shift segmentation, the links of the union-find (after cluster/components_init):
// every pixel joins the tree of each neighbour before it in raster order (left and above;
// with 8-connectivity the two above diagonals too) whose colour differs by at most
// `tolerance` in every channel, so that each region of gradually changing colour is one tree
// (what cv2.floodFill with loDiff = upDiff = tolerance fills from any of its pixels).
// Colours are packed RGBA8; alpha is ignored.
#import union_find

struct Params {
    width: u32,
    height: u32,
    // 4 or 8.
    connectivity: u32,
    tolerance: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<u32>;
@group(0) @binding(2) var<storage, read_write> parent: array<atomic<u32>>;

fn near(a: u32, b: u32) -> bool {
    let ca = vec3<i32>(i32(a & 255u), i32((a >> 8u) & 255u), i32((a >> 16u) & 255u));
    let cb = vec3<i32>(i32(b & 255u), i32((b >> 8u) & 255u), i32((b >> 16u) & 255u));
    let d = abs(ca - cb);
    return u32(max(d.x, max(d.y, d.z))) <= params.tolerance;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let w = params.width;
    let i = gid.y * w + gid.x;
    let c = img[i];
    if (gid.x > 0u && near(c, img[i - 1u])) {
        uf_union(i, i - 1u);
    }
    if (gid.y > 0u) {
        if (near(c, img[i - w])) {
            uf_union(i, i - w);
        }
        if (params.connectivity == 8u) {
            if (gid.x > 0u && near(c, img[i - w - 1u])) {
                uf_union(i, i - w - 1u);
            }
            if (gid.x + 1u < w && near(c, img[i - w + 1u])) {
                uf_union(i, i - w + 1u);
            }
        }
    }
}
