// Separable correlation for CPU adapters: dst = ky^T * (src * kx), as cv2.sepFilter2D, the
// same sums in the same order as filter/separable (the GPU shape), without workgroup memory.
//
// An invocation owns four adjacent columns (a Px4) and BH rows of output and streams its
// source rows down once: each row is filtered horizontally (kx + 3 pixels read once, all four
// outputs from them) into a window of the last 2 RY + 1 rows, and each output row is the
// column filter over that window. The window is indexed by constants only, so it stays in
// registers, and no barrier is needed: on lavapipe, where a barrier switches between the
// workgroup's fibres and workgroup memory is read lane by lane, this is the faster shape.
// Rows of the source are read (BH + 2 RY) / BH times instead of once per tap.
// Specialisation: RX and RY (the radii, so that the loops unroll) and BH.
#import row_filter

const KY: u32 = 2u * u32(RY) + 1u;
const KX: i32 = 2 * RX + 1;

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

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    let cx = 4 * i32(gid.x);
    let y0 = i32(img.dst_row0 + gid.y * BH);
    let end = img.dst_row0 + img.rows;
    if (u32(cx) >= img.width || u32(y0) >= end) {
        return;
    }
    var wx: array<f32, KX>;
    var wy: array<f32, KY>;
    for (var k = 0; k < KX; k++) {
        wx[k] = weights[k];
    }
    for (var k = 0u; k < KY; k++) {
        wy[k] = weights[params.ky_offset + k];
    }
    let y1 = min(y0 + i32(BH), i32(end)) + RY;
    let inside = rect_inside(cx - RX, y0 - RY, cx + 4 + RX, y1);
    // Grey rows that start on 16-byte boundaries are read four pixels at a time: the window
    // cx - rx .. cx + 3 + rx lies in the QUADS vec4s from cx - 4 QR on.
    let quad_rows = PX_CHANNELS == 1u && (img.flags & FLAG_QUAD_ROWS) != 0u
        && rect_inside(cx - 4 * QR, y0 - RY, cx + 4 + 4 * QR, y1);
    var ring: array<Px4, KY>;
    for (var r = 0u; r < BH + 2u * u32(RY); r++) {
        let y = y0 - RY + i32(r);
        if (y >= y1) {
            break;
        }
        let acc = row_filter(cx, y, quad_rows, inside, wx);
#unroll j 2 * RY
        ring[{j}] = ring[{j + 1}];
#end_unroll
        ring[KY - 1u] = acc;
        if (r + 1u < KY) {
            continue;
        }
        var out = Px4();
#unroll k 2 * RY + 1
        out += wy[{k}] * ring[{k}];
#end_unroll
        if (u32(cx) < img.width) {
            store4(u32(cx), u32(y - RY), out);
        }
    }
}
