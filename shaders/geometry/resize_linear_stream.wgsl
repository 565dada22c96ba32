// cv2.resize's bilinear modes (1, INTER_LINEAR, and 4, INTER_AREA growing along an axis: the
// same positions and weights as geometry/resize, from shared/resize_common.wgsl) for CPU
// adapters. An invocation owns 4 adjacent outputs of BH rows: it finds their source columns
// and weights once, then walks its rows down keeping the two source rows the last output row
// read (4 pixel pairs each, indexed by literals, so in registers): an output row whose rows
// are the same reads nothing, one that moves down by a row reads one, so that growing an
// image reads each source pixel about once instead of four times an output. The sums are
// geometry/resize's, in the same order. Specialisation: BH.
#import resize_common

const SPAN: u32 = 4u;

// Pixels (x_a[k], y) and (x_b[k], y) of the 4 columns, as 2k and 2k + 1.
fn source_row(y: i32, xa: array<u32, SPAN>, xb: array<u32, SPAN>) -> array<Px, 8> {
    let base = u32(y) * params.src_w;
    var r: array<Px, 8>;
#unroll k SPAN
    r[{2 * k}] = px_load(base + xa[{k}]);
    r[{2 * k + 1}] = px_load(base + xb[{k}]);
#end_unroll
    return r;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x0 = gid.x * SPAN;
    let y0 = gid.y * BH;
    if (x0 >= p.dst_w || y0 >= p.dst_h) {
        return;
    }
    let area = p.mode == 4u;
    let last_x = i32(p.src_w) - 1;
    let last_y = i32(p.src_h) - 1;
    var xa: array<u32, SPAN>;
    var xb: array<u32, SPAN>;
    var wx: array<f32, SPAN>;
#unroll k SPAN
    {
        let ax = linear_axis(min(x0 + {k}u, p.dst_w - 1u), p.src_w, p.dst_w, area);
        let x = exact_int(ax.x);
        xa[{k}] = u32(clamp(x, 0, last_x));
        xb[{k}] = u32(clamp(x + 1, 0, last_x));
        wx[{k}] = ax.y;
    }
#end_unroll
    var top: array<Px, 8>;
    var bottom: array<Px, 8>;
    var top_y = -1;
    var bottom_y = -1;
    let rows = min(BH, p.dst_h - y0);
    for (var t = 0u; t < rows; t++) {
        let ay = linear_axis(y0 + t, p.src_h, p.dst_h, area);
        let y = exact_int(ay.x);
        let yt = clamp(y, 0, last_y);
        let yb = clamp(y + 1, 0, last_y);
        if (yt != top_y) {
            if (yt == bottom_y) {
                top = bottom;
            } else {
                top = source_row(yt, xa, xb);
            }
            top_y = yt;
        }
        if (yb != bottom_y) {
            if (yb == top_y) {
                bottom = top;
            } else {
                bottom = source_row(yb, xa, xb);
            }
            bottom_y = yb;
        }
        let o = (y0 + t) * p.dst_w + x0;
#unroll k SPAN
        if (x0 + {k}u < p.dst_w) {
            let tx = wx[{k}];
            let upper = top[{2 * k}] * (1.0 - tx) + top[{2 * k + 1}] * tx;
            let lower = bottom[{2 * k}] * (1.0 - tx) + bottom[{2 * k + 1}] * tx;
            px_store(o + {k}u, upper * (1.0 - ay.y) + lower * ay.y);
        }
#end_unroll
    }
}
