// Dense inverse search, the patch search on GPUs: one workgroup of 64 invocations per patch
// row, walking its patches in order (left to right on the first pass, right to left on the
// second), the invocations sharing the patch's pixels (taps lane, lane + 64, ...) and the
// sums coming from a tree reduction in workgroup memory. Spatial propagation as OpenCV's
// along the row; across rows the second pass also tries the first pass's flow of the patch
// below (the rows run in parallel, so a row cannot wait for the one before it as the CPU
// shape's stripes do). Decisions are taken on reduced values that every invocation reads
// through `workgroupUniformLoad`, so control stays uniform.
#import dis_search
#import workgroup_sum

@group(0) @binding(2) var<storage, read> next_img: array<f32>;

const NN: u32 = u32(PSZ * PSZ);
// Taps per invocation at most.
const TAPS: u32 = (NN + WG - 1u) / WG;

fn next_at(x: i32, y: i32) -> f32 {
    let xi = clamp(x, 0, i32(params.width) - 1);
    let yi = clamp(y, 0, i32(params.height) - 1);
    return next_img[u32(yi) * params.width + u32(xi)];
}

// This invocation's part of the sums (Gx, Gy, Sd, Sd2) of the patch at (j, i) against the
// next frame moved by u, reduced over the workgroup.
fn evaluate(lane: u32, t: array<vec3<f32>, TAPS>, j: i32, i: i32, u: vec2<f32>) -> vec4<f32> {
    let b = sample_at(j, i, u);
    let w00 = b.w.x;
    let w01 = b.w.y;
    let w10 = b.w.z;
    let w11 = b.w.w;
    let x0 = b.x0;
    let y0 = b.y0;
    var e = vec4<f32>(0.0);
    for (var m = 0u; m < TAPS; m++) {
        let tap = lane + m * WG;
        if (tap < NN) {
            let r = i32(tap / u32(PSZ));
            let c = i32(tap % u32(PSZ));
            let x = x0 + c;
            let y = y0 + r;
            let s = w00 * next_at(x, y) + w01 * next_at(x + 1, y) + w10 * next_at(x, y + 1)
                + w11 * next_at(x + 1, y + 1);
            let d = s - t[m].z;
            e += vec4<f32>(d * t[m].x, d * t[m].y, d, d * d);
        }
    }
    return reduce(lane, e);
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    let is = i32(wid.x);
    let ws = i32(params.ws);
    let hs = i32(params.hs);
    if (is >= hs) {
        return;
    }
    let st = i32(params.stride);
    let dir = params.dir;
    let first_col = select(ws - 1, 0, dir > 0);
    let end_col = select(-1, ws, dir > 0);
    var before = vec2<f32>(0.0);
    for (var js = first_col; js != end_col; js += dir) {
        let idx = u32(is * ws + js);
        let i = is * st;
        let j = js * st;
        var t: array<vec3<f32>, TAPS>;
        var sums = vec4<f32>(0.0);
        var grads = vec4<f32>(0.0);
        for (var m = 0u; m < TAPS; m++) {
            let tap = lane + m * WG;
            if (tap < NN) {
                let r = i32(tap / u32(PSZ));
                let c = i32(tap % u32(PSZ));
                let v = dis_unpack(prev[u32(i + r) * params.width + u32(j + c)]);
                t[m] = v;
                sums += vec4<f32>(v.x * v.x, v.x * v.y, v.y * v.y, 0.0);
                grads += vec4<f32>(v.xy, 0.0, 0.0);
            }
        }
        let hsum = reduce(lane, sums).xyz;
        let gsum = reduce(lane, grads).xy;
        let ih = inverse_hessian(hsum);
        var s: vec2<f32>;
        if (params.first != 0u) {
            s = dense[u32(i + PSZ / 2) * params.width + u32(j + PSZ / 2)].xy;
        } else {
            s = src[idx].xy;
        }
        // The patch before this one in its row, and the first pass's flow of the patch below.
        let below = params.first == 0u && is + 1 < hs;
        var near = array<vec2<f32>, 2>(before, vec2<f32>(0.0));
        if (below) {
            near[1] = src[u32((is + 1) * ws + js)].xy;
        }
        let has = vec2<bool>(js != first_col, below);
        var st = search_start(s);
        loop {
            let m = normalised(evaluate(lane, t, j, i, st.probe), gsum);
            if (search_step(&st, m, ih, near, has)) {
                break;
            }
        }
        s = settle(st.s, st.u);
        if (lane == 0u) {
            dst[idx] = vec4<f32>(s, 0.0, 0.0);
        }
        before = s;
    }
}
