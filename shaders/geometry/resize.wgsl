// cv2.resize on float images, with its pixel-centre convention (scale = source / output size
// per axis; positions from exact integer ratios):
//   0 nearest: source index floor(x * scale), at most the last (INTER_NEAREST);
//   1 bilinear: position (x + 0.5) scale - 0.5, clamped to the edge pixels (INTER_LINEAR);
//   2 bicubic: the same position, Keys a = -0.75, taps clamped into the image (INTER_CUBIC);
//   3 area, shrinking along both axes: each output pixel the mean of the source area it
//     covers, partial pixels weighted by their covered share (INTER_AREA);
//   4 area, growing along an axis: bilinear with OpenCV's area weights
//     (t = (x + 1) - (floor(x scale) + 1) / scale, its fractional part, 0 when <= 0).

#import resize_common
#import cubic

// The source pixels an output pixel covers along an axis (OpenCV's computeResizeAreaTab):
// lo - 1 partly (w_before), lo .. hi - 1 wholly (inv, one over the cell's width), hi partly
// (w_after); the weights already divided by the cell's width.
struct Span {
    lo: i32,
    hi: i32,
    w_before: f32,
    w_after: f32,
    inv: f32,
}

fn area_span(d: u32, n: u32, m: u32) -> Span {
    // Everything in units of 1 / m: the cell is [d n, d n + n).
    let f1 = i32(d * n);
    let f2 = f1 + i32(n);
    let cell = min(i32(n), i32(n * m) - f1);
    let s2 = min(floor_div(f2, i32(m)), i32(n) - 1);
    let s1 = min(floor_div(f1 + i32(m) - 1, i32(m)), s2);
    let before = s1 * i32(m) - f1;
    let after = f2 - s2 * i32(m);
    let eps = 1e-3 * f32(m);
    var sp: Span;
    sp.inv = f32(m) / f32(cell);
    sp.lo = s1;
    sp.hi = s2;
    sp.w_before = select(0.0, f32(before) / f32(cell), f32(before) > eps);
    sp.w_after = select(0.0, f32(min(min(after, i32(m)), cell)) / f32(cell), f32(after) > eps);
    return sp;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.dst_w || gid.y >= p.dst_h) {
        return;
    }
    let o = gid.y * p.dst_w + gid.x;
    switch p.mode {
        case 0u: {
            let x = min(floor_div(i32(gid.x * p.src_w), i32(p.dst_w)), i32(p.src_w) - 1);
            let y = min(floor_div(i32(gid.y * p.src_h), i32(p.dst_h)), i32(p.src_h) - 1);
            px_store(o, at(x, y));
        }
        case 1u, 4u: {
            let area = p.mode == 4u;
            let ax = linear_axis(gid.x, p.src_w, p.dst_w, area);
            let ay = linear_axis(gid.y, p.src_h, p.dst_h, area);
            let x = exact_int(ax.x);
            let y = exact_int(ay.x);
            let top = at(x, y) * (1.0 - ax.y) + at(x + 1, y) * ax.y;
            let bottom = at(x, y + 1) * (1.0 - ax.y) + at(x + 1, y + 1) * ax.y;
            px_store(o, top * (1.0 - ay.y) + bottom * ay.y);
        }
        case 2u: {
            let cx = centre_pos(gid.x, p.src_w, p.dst_w);
            let cy = centre_pos(gid.y, p.src_h, p.dst_h);
            let x = exact_int(cx.x);
            let y = exact_int(cy.x);
            let wx = cubic_weights(cx.y);
            let wy = cubic_weights(cy.y);
            var acc = Px(0.0);
            for (var j = 0; j < 4; j++) {
                var row = Px(0.0);
                for (var i = 0; i < 4; i++) {
                    row += at(x + i - 1, y + j - 1) * wx[i];
                }
                acc += row * wy[j];
            }
            px_store(o, acc);
        }
        default: {
            let sx = area_span(gid.x, p.src_w, p.dst_w);
            let sy = area_span(gid.y, p.src_h, p.dst_h);
            var acc = Px(0.0);
            for (var y = sy.lo - 1; y <= sy.hi; y++) {
                var wy = sy.inv;
                if (y == sy.lo - 1) {
                    wy = sy.w_before;
                } else if (y == sy.hi) {
                    wy = sy.w_after;
                }
                if (wy == 0.0) {
                    continue;
                }
                var row = Px(0.0);
                for (var x = sx.lo - 1; x <= sx.hi; x++) {
                    var wx = sx.inv;
                    if (x == sx.lo - 1) {
                        wx = sx.w_before;
                    } else if (x == sx.hi) {
                        wx = sx.w_after;
                    }
                    if (wx != 0.0) {
                        row += at(x, y) * wx;
                    }
                }
                acc += row * wy;
            }
            px_store(o, acc);
        }
    }
}
