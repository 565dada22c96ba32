// General 2D correlation with an odd kw x kh kernel, as cv2.filter2D with the anchor at the
// centre (the kernel is not flipped):
//   dst(x, y) = sum_{j,i} k(i, j) * src(x + i - rx, y + j - ry)
// The workgroup stages its source tile with the halo in workgroup memory once. Each
// invocation then computes four adjacent outputs (a Px4): per kernel row it reads kw + 3
// staged pixels and applies every tap to all four, so each tap weight (a uniform, broadcast
// to every invocation) and each staged pixel is read once per four outputs.
// Specialisation: MAX_R (largest radius the tile holds), GROUPS_X (invocations across, each
// owning four columns), TILE_H (output rows, one per invocation down).
#import load_src

const TILE_W: u32 = 4u * GROUPS_X;
const SPAN_X: u32 = TILE_W + 2u * MAX_R;
const SPAN_Y: u32 = TILE_H + 2u * MAX_R;
#import filter2d_bindings

var<workgroup> tile: array<Px, SPAN_X * SPAN_Y>;

fn tap(n: u32) -> f32 {
    return weights[n >> 2u][n & 3u];
}

@compute @workgroup_size(GROUPS_X, TILE_H)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let img = params.img;
    let rx = params.rx;
    let ry = params.ry;
    let x0 = i32(wg.x * TILE_W) - rx;
    let y0 = i32(img.dst_row0 + wg.y * TILE_H) - ry;
    let span_x = TILE_W + 2u * u32(rx);
    let span_y = TILE_H + 2u * u32(ry);
    if (rect_inside(x0, y0, x0 + i32(span_x), y0 + i32(span_y))) {
        for (var ty = lid.y; ty < span_y; ty += TILE_H) {
            for (var tx = lid.x; tx < span_x; tx += GROUPS_X) {
                tile[ty * SPAN_X + tx] = load_inside(x0 + i32(tx), y0 + i32(ty));
            }
        }
    } else {
        for (var ty = lid.y; ty < span_y; ty += TILE_H) {
            for (var tx = lid.x; tx < span_x; tx += GROUPS_X) {
                tile[ty * SPAN_X + tx] = load_src(x0 + i32(tx), y0 + i32(ty));
            }
        }
    }
    workgroupBarrier();

    let x = wg.x * TILE_W + 4u * lid.x;
    let yb = wg.y * TILE_H + lid.y;
    if (x >= img.width || yb >= img.rows) {
        return;
    }
    let kw = u32(2 * rx + 1);
    let kh = u32(2 * ry + 1);
    var win: array<Px, 2u * MAX_R + 4u>;
    var acc = Px4();
    for (var j = 0u; j < kh; j++) {
        let row = (lid.y + j) * SPAN_X + 4u * lid.x;
        for (var t = 0u; t < kw + 3u; t++) {
            win[t] = tile[row + t];
        }
        for (var i = 0u; i < kw; i++) {
            let w = tap(j * kw + i);
            acc += Px4(w * win[i], w * win[i + 1u], w * win[i + 2u], w * win[i + 3u]);
        }
    }
    store4(x, img.dst_row0 + yb, acc);
}
