// General 2D correlation for CPU adapters: what filter/filter2d computes (cv2.filter2D with the
// anchor at the centre, the kernel not flipped), the taps added in the same order (kernel rows
// top to bottom, each left to right), without workgroup memory.
//
// An invocation owns four adjacent columns (a Px4) and BH rows of output and streams its source
// rows down once, each read once (`row_window`: kw + 3 pixels). A source row is kernel row j of
// the output row RY - j below it, for every j at once: acc[j] holds that output's partial sum,
// which moves to acc[j + 1] for the next source row and is written when row 2 RY is in. RX and
// RY are specialisations and every tap is unrolled (`#unroll`), so the window and the partial
// sums stay in registers and each weight is a uniform read at a fixed offset.
// Specialisation: RX, RY and BH.
#import row_filter

#import filter2d_bindings

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    let cx = 4 * i32(gid.x);
    let y0 = i32(img.dst_row0 + gid.y * BH);
    let end = img.dst_row0 + img.rows;
    if (u32(cx) >= img.width || u32(y0) >= end) {
        return;
    }
    let y1 = min(y0 + i32(BH), i32(end)) + RY;
    let inside = rect_inside(cx - RX, y0 - RY, cx + 4 + RX, y1);
    let quad_rows = PX_CHANNELS == 1u && (img.flags & FLAG_QUAD_ROWS) != 0u
        && rect_inside(cx - 4 * QR, y0 - RY, cx + 4 + 4 * QR, y1);
    var acc: array<Px4, 2 * RY + 1>;
    for (var r = 0; r < i32(BH) + 2 * RY; r++) {
        let y = y0 - RY + r;
        if (y >= y1) {
            break;
        }
        let win = row_window(cx, y, quad_rows, inside);
        // A new output row (y + RY) starts with this source row as its kernel row 0.
        acc[0] = Px4();
#unroll j 2 * RY + 1
#unroll i 2 * RX + 1
        {
            let w = weights[{(j * (2 * RX + 1) + i) / 4}][{(j * (2 * RX + 1) + i) % 4}];
            acc[{j}] += Px4(w * win[{i}], w * win[{i + 1}], w * win[{i + 2}], w * win[{i + 3}]);
        }
#end_unroll
#end_unroll
        // Output row y - RY has had its last kernel row.
        if (r >= 2 * RY && u32(cx) < img.width) {
            store4(u32(cx), u32(y - RY), acc[2 * RY]);
        }
#unroll j 2 * RY
        acc[{2 * RY - j}] = acc[{2 * RY - 1 - j}];
#end_unroll
    }
}
