// Median over a (2R+1)^2 window, as cv2.medianBlur (which replicates the border).
// A data-independent selection network (shared/median_network.wgsl) finds the middle element;
// on vec4 pixels min/max act per component, so each channel gets its own median. Each
// workgroup stages its tile and halo in workgroup memory once (1.6 reads a pixel instead of
// 25): the GPU shape; CPU adapters run filter/median_stream.
// Specialisation: MEDIAN_R (1 for 3x3, 2 for 5x5).
#import load_src
#import median_network


struct Params {
    img: ImageParams,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

// The workgroup's 16x16 outputs and their halo, read from the image once per workgroup.
const TW: u32 = 16u + 2u * u32(MEDIAN_R);
var<workgroup> tile: array<Px, TW * TW>;

@compute @workgroup_size(16, 16)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wg: vec3<u32>,
) {
    let img = params.img;
    let ox = i32(wg.x * 16u) - MEDIAN_R;
    let oy = i32(img.dst_row0 + wg.y * 16u) - MEDIAN_R;
    // One test for the whole workgroup's footprint keeps the branch uniform.
    let inside = rect_inside(ox, oy, ox + i32(TW), oy + i32(TW));
    for (var t = lid.y * 16u + lid.x; t < TW * TW; t += 256u) {
        let ty = t / TW;
        let x = ox + i32(t - ty * TW);
        let y = oy + i32(ty);
        if (inside) {
            tile[t] = load_inside(x, y);
        } else {
            tile[t] = load_src(x, y);
        }
    }
    workgroupBarrier();
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    var v: array<Px, 25>;
    var n = 0u;
    for (var j = 0u; j < u32(SIDE); j++) {
        for (var i = 0u; i < u32(SIDE); i++) {
            v[n] = tile[(lid.y + j) * TW + lid.x + i];
            n++;
        }
    }
    px_store(dst_index(img, gid.x, y), median_window(v));
}
