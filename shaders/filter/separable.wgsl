// Separable correlation, fused into one pass: dst = ky^T * (src * kx), as cv2.sepFilter2D.
//
// A workgroup owns a TILE_W x TILE_H block of output and each invocation four adjacent
// columns of it (a Px4). Stage 1 filters the block's rows and the ry-row halo horizontally:
// an invocation reads kx + 3 source pixels once and accumulates all four outputs from them,
// then stores the four as one Px4 in workgroup memory. The taps are held in registers. Stage 2 filters vertically from there
// (one Px4 read per tap for four outputs) and writes the block. The intermediate never
// leaves the chip, and every source pixel is read about once per row it contributes to.
// Specialisation: RX (the row kernel's radius, so that the row loops unroll), TILE_H (output
// rows per workgroup), MAX_R (largest column radius the tile holds), GROUPS_X (invocations
// across; TILE_W = 4 GROUPS_X).
#import row_filter

const TILE_W: u32 = 4u * GROUPS_X;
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
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> weights: array<f32>;

var<workgroup> rowpass: array<Px4, GROUPS_X * ROWS>;

@compute @workgroup_size(GROUPS_X, GROUP_H)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let img = params.img;
    let rx = RX;
    let ry = params.ry;
    let x0 = i32(wg.x * TILE_W);
    let cx = x0 + 4 * i32(lid.x);
    let y0 = i32(img.dst_row0 + wg.y * TILE_H);
    let rows = TILE_H + 2u * u32(ry);
    let kw = 2 * rx + 1;
    let kh = 2 * ry + 1;
    // The taps live in registers for the whole tile.
    var wx: array<f32, 2 * RX + 1>;
    var wy: array<f32, 2u * MAX_R + 1u>;
    for (var k = 0; k < kw; k++) {
        wx[k] = weights[k];
    }
    for (var k = 0; k < kh; k++) {
        wy[k] = weights[params.ky_offset + u32(k)];
    }
    let inside = rect_inside(x0 - rx, y0 - ry, x0 + i32(TILE_W) + rx, y0 + i32(rows) - ry);
    // Grey rows that start on 16-byte boundaries are read four pixels at a time: the window
    // cx - rx .. cx + 3 + rx lies in the QUADS vec4s from cx - 4 QR on.
    let quad_rows = PX_CHANNELS == 1u && (img.flags & FLAG_QUAD_ROWS) != 0u
        && rect_inside(x0 - 4 * QR, y0 - ry, x0 + i32(TILE_W) + 4 * QR, y0 + i32(rows) - ry);
    for (var r = lid.y; r < rows; r += GROUP_H) {
        let acc = row_filter(cx, y0 - ry + i32(r), quad_rows, inside, wx);
        rowpass[r * GROUPS_X + lid.x] = acc;
    }
    workgroupBarrier();

    let end = img.dst_row0 + img.rows;
    for (var r = lid.y; r < TILE_H; r += GROUP_H) {
        let y = u32(y0) + r;
        if (y >= end) {
            break;
        }
        var acc = Px4();
        for (var k = 0; k < kh; k++) {
            acc += wy[k] * rowpass[(r + u32(k)) * GROUPS_X + lid.x];
        }
        if (u32(cx) < img.width) {
            store4(u32(cx), y, acc);
        }
    }
}
