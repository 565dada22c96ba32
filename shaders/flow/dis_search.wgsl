// Dense inverse search, the patch search on CPU adapters: one invocation walks a stripe of
// patch rows in OpenCV's order (the first pass top to bottom and left to right, the second
// the reverse), so that spatial propagation matches cv2.DISOpticalFlow's: before its
// descent, a patch takes the flow of the patch before it in its row, or of the patch in the
// row before it in its stripe, where that matches the patch better (smaller mean-normalised
// SSD) than its own. PSZ is a specialisation: the rows of the next frame under the patch are
// indexed by literals (`#unroll`) and live in registers, read as the few words of bytes that
// hold them (flow/dis_next_bytes: lavapipe pays per loaded word, per lane), and again only
// when the patch moves to another whole pixel.
#import dis_search

const N: i32 = PSZ;
const COLS: i32 = PSZ + 1;
const NN: i32 = PSZ * PSZ;
// Words that hold COLS bytes from any byte offset.
const WORDS: i32 = (PSZ + 3) / 4 + 1;

// The bytes' frame, rows padded by PSZ replicated columns on each side.
@group(0) @binding(2) var<storage, read> next_bytes: array<u32>;

// Words of the PSZ + 1 rows under a patch.
const CACHE: i32 = (PSZ + 1) * WORDS;

// The words that hold the COLS bytes from padded byte `xb` of rows y0 .. y0 + PSZ (the rows
// replicated past the top and bottom edges).
fn load_rows(xb: u32, y0: i32, cache: ptr<function, array<u32, CACHE>>) {
    let last = i32(params.height) - 1;
    let col = xb >> 2u;
#unroll r N + 1
    {
        let base = u32(clamp(y0 + {r}, 0, last)) * params.byte_row_words + col;
#unroll k WORDS
        (*cache)[{r * WORDS + k}] = next_bytes[base + {k}u];
#end_unroll
    }
#end_unroll
}

// The sums (Gx, Gy, Sd, Sd2) of the patch at (j, i) against the next frame moved by u
// (bilinear, OpenCV's weights). The template `t` (the patch's packed pixels, row by row) is
// indexed by literals only, so it stays in registers (or the driver's spills) for the whole
// search instead of being loaded again at every evaluation; so do the words of the next
// frame's rows under the patch (`cache`, for the top-left pixel `key`), loaded again only
// when a step moves the patch to another whole pixel (most of a descent's steps do not).
fn evaluate(
    t: array<u32, NN>,
    j: i32,
    i: i32,
    u: vec2<f32>,
    cache: ptr<function, array<u32, CACHE>>,
    key: ptr<function, vec2<i32>>,
) -> vec4<f32> {
    let b = sample_at(j, i, u);
    let w00 = b.w.x;
    let w01 = b.w.y;
    let w10 = b.w.z;
    let w11 = b.w.w;
    // sample_at keeps x0 within 1 - PSZ .. width - 1: the padded byte is at least 1.
    let xb = u32(b.x0 + PSZ);
    let at = vec2<i32>(i32(xb), b.y0);
    if (any(at != *key)) {
        load_rows(xb, b.y0, cache);
        *key = at;
    }
    // Byte o + c of a row is in its word c / 4, or the one after where o + c % 4 passes a
    // word.
    let o = xb & 3u;
    var top: array<f32, COLS>;
#unroll c COLS
    top[{c}] = f32((select((*cache)[{c / 4}], (*cache)[{(c + 3) / 4}], o + {c % 4}u >= 4u) >> (((o + {c}u) & 3u) * 8u)) & 0xffu);
#end_unroll
    var e = vec4<f32>(0.0);
#unroll r N
    {
        var bottom: array<f32, COLS>;
#unroll c COLS
        bottom[{c}] = f32((select((*cache)[{(r + 1) * WORDS + c / 4}], (*cache)[{(r + 1) * WORDS + (c + 3) / 4}], o + {c % 4}u >= 4u) >> (((o + {c}u) & 3u) * 8u)) & 0xffu);
#end_unroll
#unroll c N
        {
            let s = w00 * top[{c}] + w01 * top[{c + 1}] + w10 * bottom[{c}] + w11 * bottom[{c + 1}];
            let tp = dis_unpack(t[{r * N + c}]);
            let d = s - tp.z;
            e += vec4<f32>(d * tp.x, d * tp.y, d, d * d);
        }
#end_unroll
        top = bottom;
    }
#end_unroll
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
            var t: array<u32, NN>;
            let top_left = u32(i) * params.width + u32(j);
#unroll r N
#unroll c N
            {
                t[{r * N + c}] = prev[top_left + {r}u * params.width + {c}u];
                let v = dis_unpack(t[{r * N + c}]).xy;
                hsum += vec3<f32>(v.x * v.x, v.x * v.y, v.y * v.y);
                gsum += v;
            }
#end_unroll
#end_unroll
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
            var cache: array<u32, CACHE>;
            // No rows loaded yet (no top-left pixel is this far out).
            var key = vec2<i32>(-1073741824);
            loop {
                let m = normalised(evaluate(t, j, i, st.probe, &cache, &key), gsum);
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
