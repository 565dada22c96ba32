// Separable correlation, fused into one pass: dst = ky^T * (src * kx), as cv2.sepFilter2D.
// A workgroup owns a TILE_W x TILE_H block of output. Stage 1 filters the block's rows and
// its ry-row halo horizontally (reading global memory, border applied) into workgroup memory;
// stage 2 filters that vertically and writes the block. The intermediate never leaves the chip.
// Specialisation: TILE_H (output rows per workgroup), MAX_R (largest radius the tile holds).
#import load_src

const TILE_W: u32 = 32u;
const GROUP_H: u32 = 8u;
const ROWS: u32 = TILE_H + 2u * MAX_R;

struct Params {
    img: ImageParams,
    rx: i32,
    ry: i32,
    // Index of ky's first tap in `weights` (kx starts at 0).
    ky_offset: u32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<Px>;
@group(0) @binding(2) var<storage, read_write> dst: array<Px>;
@group(0) @binding(3) var<storage, read> weights: array<f32>;

var<workgroup> rowpass: array<Px, TILE_W * ROWS>;

@compute @workgroup_size(32, 8)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let img = params.img;
    let rx = params.rx;
    let ry = params.ry;
    let x = i32(wg.x * TILE_W + lid.x);
    let y0 = i32(img.dst_row0 + wg.y * TILE_H);
    let rows = TILE_H + 2u * u32(ry);
    let x0 = i32(wg.x * TILE_W);
    let inside = rect_inside(x0 - rx, y0 - ry, x0 + i32(TILE_W) + rx, y0 + i32(rows) - ry);
    for (var r = lid.y; r < rows; r += GROUP_H) {
        let y = y0 - ry + i32(r);
        var acc = Px(0.0);
        if (inside) {
            for (var k = -rx; k <= rx; k++) {
                acc += weights[u32(k + rx)] * load_inside(x + k, y);
            }
        } else {
            for (var k = -rx; k <= rx; k++) {
                acc += weights[u32(k + rx)] * load_src(x + k, y);
            }
        }
        rowpass[r * TILE_W + lid.x] = acc;
    }
    workgroupBarrier();

    if (u32(x) >= img.width) {
        return;
    }
    let kh = u32(2 * ry + 1);
    let end = img.dst_row0 + img.rows;
    for (var r = lid.y; r < TILE_H; r += GROUP_H) {
        let y = u32(y0) + r;
        if (y >= end) {
            break;
        }
        var acc = Px(0.0);
        for (var k = 0u; k < kh; k++) {
            acc += weights[params.ky_offset + k] * rowpass[(r + k) * TILE_W + lid.x];
        }
        dst[dst_index(img, u32(x), y)] = acc;
    }
}
