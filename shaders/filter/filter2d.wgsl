// General 2D correlation with an odd kw x kh kernel, as cv2.filter2D with the anchor at the
// centre (the kernel is not flipped):
//   dst(x, y) = sum_{j,i} k(i, j) * src(x + i - rx, y + j - ry)
// The source tile with its halo is staged in workgroup memory once, so each of the kw*kh taps
// reads on-chip memory instead of global memory.
// Specialisation: MAX_R, the largest radius (rx, ry) the tile holds; TILE, the output tile side.
#import load_src

const SPAN: u32 = TILE + 2u * MAX_R;

struct Params {
    img: ImageParams,
    rx: i32,
    ry: i32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<Px>;
@group(0) @binding(2) var<storage, read_write> dst: array<Px>;
@group(0) @binding(3) var<storage, read> weights: array<f32>;

var<workgroup> tile: array<Px, SPAN * SPAN>;

@compute @workgroup_size(TILE, TILE)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let img = params.img;
    let rx = params.rx;
    let ry = params.ry;
    let x0 = i32(wg.x * TILE) - rx;
    let y0 = i32(img.dst_row0 + wg.y * TILE) - ry;
    let span_x = TILE + 2u * u32(rx);
    let span_y = TILE + 2u * u32(ry);
    let inside = rect_inside(x0, y0, x0 + i32(span_x), y0 + i32(span_y));
    if (inside) {
        for (var ty = lid.y; ty < span_y; ty += TILE) {
            for (var tx = lid.x; tx < span_x; tx += TILE) {
                tile[ty * SPAN + tx] = load_inside(x0 + i32(tx), y0 + i32(ty));
            }
        }
    } else {
        for (var ty = lid.y; ty < span_y; ty += TILE) {
            for (var tx = lid.x; tx < span_x; tx += TILE) {
                tile[ty * SPAN + tx] = load_src(x0 + i32(tx), y0 + i32(ty));
            }
        }
    }
    workgroupBarrier();

    let x = wg.x * TILE + lid.x;
    let yb = wg.y * TILE + lid.y;
    if (x >= img.width || yb >= img.rows) {
        return;
    }
    let kw = u32(2 * rx + 1);
    let kh = u32(2 * ry + 1);
    var acc = Px(0.0);
    for (var j = 0u; j < kh; j++) {
        let row = (lid.y + j) * SPAN + lid.x;
        for (var i = 0u; i < kw; i++) {
            acc += weights[j * kw + i] * tile[row + i];
        }
    }
    dst[dst_index(img, x, img.dst_row0 + yb)] = acc;
}
