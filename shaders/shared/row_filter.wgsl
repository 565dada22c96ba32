// The row pass of the separable filters (filter/separable and filter/separable_stream): the
// four outputs at columns cx .. cx + 3 of source row y filtered by the 2 RX + 1 taps wx, the
// kx + 3 source pixels they need each read once (`row_window`, which filter/filter2d_stream
// reads its rows with too). `quad_rows`: the row starts on a 16-byte boundary and the window's
// vec4s lie inside the image (grey only), read four pixels at a time; `inside`: the window
// lies inside the image; otherwise through the border mode.
// The importing kernel defines RX and declares `src` and the `params.img` header.
#import load_src

// vec4s each side of a four-pixel group that the row window reaches, and the vec4s read.
const QR: i32 = (RX + 3) / 4;
const QUADS: i32 = 2 * QR + 1;

// Source pixels cx - RX .. cx + 3 + RX of row y. Every loop is unrolled (`#unroll`), so that
// the window, returned as a value, stays in registers whatever RX is.
fn row_window(cx: i32, y: i32, quad_rows: bool, inside: bool) -> array<Px, 2 * RX + 4> {
    let img = params.img;
    var win: array<Px, 2 * RX + 4>;
    if (quad_rows) {
        // The window cx - RX .. cx + 3 + RX lies in the QUADS vec4s from cx - 4 QR on.
        let q0 = src_index(img, cx - 4 * QR, y) >> 2u;
        var quads: array<vec4<f32>, QUADS>;
#unroll i QUADS
        quads[{i}] = src[q0 + {i}u];
#end_unroll
#unroll t 2 * RX + 4
        win[{t}] = quad_px(quads[{(t + 4 * QR - RX) / 4}], {(t + 4 * QR - RX) % 4}u);
#end_unroll
    } else if (inside) {
#unroll t 2 * RX + 4
        win[{t}] = load_inside(cx - RX + {t}, y);
#end_unroll
    } else {
        let yi = border_map(y, img.height, img);
#unroll t 2 * RX + 4
        win[{t}] = load_row(cx - RX + {t}, yi);
#end_unroll
    }
    return win;
}

fn row_filter(cx: i32, y: i32, quad_rows: bool, inside: bool, wx: array<f32, 2 * RX + 1>) -> Px4 {
    let win = row_window(cx, y, quad_rows, inside);
    var acc = Px4();
#unroll k 2 * RX + 1
    {
        let w = wx[{k}];
        acc += Px4(w * win[{k}], w * win[{k + 1}], w * win[{k + 2}], w * win[{k + 3}]);
    }
#end_unroll
    return acc;
}
