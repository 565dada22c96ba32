// Dense inverse search, the patch search on CPU adapters: one invocation walks a stripe of
// patch rows in OpenCV's order (the first pass top to bottom and left to right, the second
// the reverse), so that spatial propagation matches cv2.DISOpticalFlow's: before its
// descent, a patch takes the flow of the patch before it in its row, or of the patch in the
// row before it in its stripe, where that matches the patch better (smaller mean-normalised
// SSD) than its own. PSZ is a specialisation: a row of the next frame under the patch is
// indexed by literals (`#unroll`) and lives in registers, so each of the PSZ + 1 rows under
// a patch is read once per step (a bilinear row mixes two).
#import dis_search

const N: i32 = PSZ;
const COLS: i32 = PSZ + 1;

// The next frame at columns `xs` of row y (replicated past the edges).
fn next_row(xs: array<u32, COLS>, y: i32) -> array<f32, COLS> {
    let base = u32(clamp(y, 0, i32(params.height) - 1)) * params.width;
    var r: array<f32, COLS>;
#unroll c COLS
    r[{c}] = next_img[base + xs[{c}]];
#end_unroll
    return r;
}

// The sums (Gx, Gy, Sd, Sd2) of the patch at (j, i) against the next frame moved by u
// (bilinear, OpenCV's weights), the template's rows read as they are needed.
fn evaluate(j: i32, i: i32, u: vec2<f32>) -> vec4<f32> {
    let b = sample_at(j, i, u);
    let w00 = b.w.x;
    let w01 = b.w.y;
    let w10 = b.w.z;
    let w11 = b.w.w;
    let x0 = b.x0;
    let y0 = b.y0;
    let w = i32(params.width);
    var xs: array<u32, COLS>;
#unroll c COLS
    xs[{c}] = u32(clamp(x0 + {c}, 0, w - 1));
#end_unroll
    var top = next_row(xs, y0);
    var e = vec4<f32>(0.0);
    var row = u32(i) * params.width + u32(j);
    for (var r = 0; r < N; r++) {
        let bottom = next_row(xs, y0 + r + 1);
#unroll c N
        {
            let s = w00 * top[{c}] + w01 * top[{c + 1}] + w10 * bottom[{c}] + w11 * bottom[{c + 1}];
            let tp = prev[row + {c}u].xyz;
            let d = s - tp.z;
            e += vec4<f32>(d * tp.x, d * tp.y, d, d * d);
        }
#end_unroll
        top = bottom;
        row += params.width;
    }
    return e;
}

@compute @workgroup_size(4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.stripes) {
        return;
    }
    let ws = i32(params.ws);
    let hs = i32(params.hs);
    let st = i32(params.stride);
    let dir = params.dir;
    let lo = min(i32(gid.x * params.stripe_rows), hs);
    let hi = min(lo + i32(params.stripe_rows), hs);
    let first_row = select(hi - 1, lo, dir > 0);
    let end_row = select(lo - 1, hi, dir > 0);
    let first_col = select(ws - 1, 0, dir > 0);
    let end_col = select(-1, ws, dir > 0);
    for (var is = first_row; is != end_row && lo < hi; is += dir) {
        var before = vec2<f32>(0.0);
        for (var js = first_col; js != end_col; js += dir) {
            let idx = u32(is * ws + js);
            let i = is * st;
            let j = js * st;
            // The template's sums.
            var hsum = vec3<f32>(0.0);
            var gsum = vec2<f32>(0.0);
            for (var r = 0; r < N; r++) {
                let row = u32(i + r) * params.width + u32(j);
#unroll c N
                {
                    let v = prev[row + {c}u].xy;
                    hsum += vec3<f32>(v.x * v.x, v.x * v.y, v.y * v.y);
                    gsum += v;
                }
#end_unroll
            }
            let ih = inverse_hessian(hsum);
            var s: vec2<f32>;
            if (params.first != 0u) {
                s = dense[u32(i + N / 2) * params.width + u32(j + N / 2)].xy;
            } else {
                s = src[idx].xy;
            }
            // The patch before this one in its row and in its stripe (done earlier).
            var near = array<vec2<f32>, 2>(before, vec2<f32>(0.0));
            if (is != first_row) {
                near[1] = dst[u32((is - dir) * ws + js)].xy;
            }
            let has = vec2<bool>(js != first_col, is != first_row);
            var st = search_start(s);
            loop {
                let m = normalised(evaluate(j, i, st.probe), gsum);
                if (search_step(&st, m, ih, near, has)) {
                    break;
                }
            }
            s = settle(st.s, st.u);
            dst[idx] = vec4<f32>(s, 0.0, 0.0);
            before = s;
        }
    }
}
