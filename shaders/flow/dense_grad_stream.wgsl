// What flow/dense_grad computes, for CPU adapters: (Ix, Iy, I, 0) per pixel, the Scharr
// gradient divided by 32 (reflect-101), and where `products` is set (Ix^2, Ix Iy, Iy^2, 0). An
// invocation owns 4 adjacent pixels of BH rows: it maps the 6 source columns they read
// through the border once, then streams the rows down through a window of three (indexed by
// literals, so kept in registers), reading each source pixel about once instead of 8 times.
// The sums are dense_grad's, in the same order. Specialisation: BH.
#import scharr_bindings

const SPAN: u32 = 4u;
const COLS: u32 = SPAN + 2u;

fn load_row(y: i32, xs: array<u32, COLS>) -> array<f32, COLS> {
    let row = u32(border_index(y, i32(params.height), BORDER_REFLECT101)) * params.width;
    var r: array<f32, COLS>;
#unroll j COLS
    r[{j}] = src[row + xs[{j}]];
#end_unroll
    return r;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x0 = gid.x * SPAN;
    let y0 = gid.y * BH;
    if (x0 >= p.width || y0 >= p.height) {
        return;
    }
    // Source columns x0 - 1 .. x0 + 4, reflected into the row.
    var xs: array<u32, COLS>;
#unroll j COLS
    xs[{j}] = u32(border_index(i32(x0) - 1 + {j}, i32(p.width), BORDER_REFLECT101));
#end_unroll
    var a = load_row(i32(y0) - 1, xs);
    var b = load_row(i32(y0), xs);
    let rows = min(BH, p.height - y0);
    for (var t = 0u; t < rows; t++) {
        let y = y0 + t;
        let c = load_row(i32(y) + 1, xs);
        let out = y * p.width + x0;
#unroll k SPAN
        if (x0 + {k}u < p.width) {
            let ix = (3.0 * (a[{k + 2}] + c[{k + 2}]) + 10.0 * b[{k + 2}]
                - 3.0 * (a[{k}] + c[{k}]) - 10.0 * b[{k}]) / 32.0;
            let iy = (3.0 * (c[{k}] + c[{k + 2}]) + 10.0 * c[{k + 1}]
                - 3.0 * (a[{k}] + a[{k + 2}]) - 10.0 * a[{k + 1}]) / 32.0;
            grad[out + {k}u] = vec4<f32>(ix, iy, b[{k + 1}], 0.0);
            if (p.products != 0u) {
                tensor[out + {k}u] = vec4<f32>(ix * ix, ix * iy, iy * iy, 0.0);
            }
        }
#end_unroll
        a = b;
        b = c;
    }
}
