// Mean-shift filtering (cv2.pyrMeanShiftFiltering) of one pyramid level, an invocation a
// pixel. From the pixel's position and colour, each step takes the pixels of the source
// level within the window (x0 +- sp, y0 +- sp, the bounds rounded as OpenCV's cvRound) whose
// colour is within sr of the current colour (squared distance <= isr2), and moves to their
// mean position and colour, each rounded as OpenCV's cvRound(sum * (1. / count)) in
// doubles rounds it (round_div); it stops after
// max_iter steps, when the position stays, or when |dx| + |dy| + the squared colour change
// is at most eps. The pixel gets the last colour.
// Below the top level only the pixels near a colour edge of the level above are filtered
// (OpenCV's mask: coarse pixel (j, i), 1 <= i, j <= size - 2, marks fine pixel
// (2j - 1, 2i + 1) when one of its 8 neighbours' colours differs by a squared distance of
// isr22 or more, and the mask is dilated by 3x3); the others keep the level above, pyrUp'ed.
// Colours are packed RGBA8 (any 3-channel order; alpha is kept at 255).

struct Params {
    width: u32,
    height: u32,
    // The level above (0 x 0 at the top).
    coarse_w: u32,
    coarse_h: u32,
    sp: f32,
    isr2: i32,
    isr22: i32,
    max_iter: u32,
    // floor(epsilon): the stop test is on integers.
    eps: i32,
    // 1: the top level (every pixel filtered).
    top: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<u32>;
// The filtered level above (the top binds src).
@group(0) @binding(2) var<storage, read> coarse: array<u32>;
// The level above pyrUp'ed to this size and rounded (the top binds src).
@group(0) @binding(3) var<storage, read> up: array<u32>;
@group(0) @binding(4) var<storage, read_write> dst: array<u32>;
// For each count n of a window: the error D of the double 1. / n and its exponent's shift
// (see round_div).
@group(0) @binding(5) var<storage, read> ties: array<vec2<i32>>;

fn rgb(p: u32) -> vec3<i32> {
    return vec3<i32>(i32(p & 255u), i32((p >> 8u) & 255u), i32((p >> 16u) & 255u));
}

fn dist2(a: vec3<i32>, b: vec3<i32>) -> i32 {
    let d = a - b;
    return dot(d, d);
}

// The 64-bit product of a and b, (low, high) words.
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let lo = (p00 & 0xffffu) | (mid << 16u);
    let hi = a1 * b1 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(lo, hi);
}

// cvRound(s * (1. / n)) for s >= 0, n > 0, as OpenCV computes it in doubles. Off the halves
// that is s / n rounded to the nearest; at an exact half k + 1/2 the double 1. / n = M 2^-p
// (D = n M - 2^p, its error, and p - 52 are ties[n]) makes the product k + 1/2 itself (then
// rounded to even) unless (2k + 1) |D| > 2^(p - 52 + e), with 2^e <= k + 1/2 < 2^(e + 1),
// when it is the next double up (D > 0) or down.
fn round_div(s: i32, n: i32) -> i32 {
    let q = s / n;
    let r2 = 2 * (s - q * n);
    if (r2 != n) {
        return select(q, q + 1, r2 > n);
    }
    let t = ties[n];
    let odd = u32(2 * q + 1);
    let sh = u32(t.y + i32(firstLeadingBit(odd)) - 1);
    let p = mul_wide(odd, u32(abs(t.x)));
    var above: bool;
    if (sh >= 32u) {
        let h = 1u << (sh - 32u);
        above = p.y > h || (p.y == h && p.x > 0u);
    } else {
        above = p.y > 0u || p.x > (1u << sh);
    }
    if (above) {
        return select(q, q + 1, t.x > 0);
    }
    return q + (q & 1);
}

// Coarse pixel (j, i) differs from one of its 8 neighbours by isr22 or more.
fn coarse_edge(j: i32, i: i32) -> bool {
    let cw = i32(params.coarse_w);
    let c = rgb(coarse[u32(i * cw + j)]);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            if ((dx != 0 || dy != 0) && dist2(c, rgb(coarse[u32((i + dy) * cw + j + dx)])) >= params.isr22) {
                return true;
            }
        }
    }
    return false;
}

// OpenCV's mask, dilated, at fine pixel (x, y).
fn masked(x: i32, y: i32) -> bool {
    let w = i32(params.width);
    let h = i32(params.height);
    let cw = i32(params.coarse_w);
    let ch = i32(params.coarse_h);
    for (var dy = -1; dy <= 1; dy++) {
        let r = y + dy;
        if (r < 0 || r >= h || (r & 1) == 0) {
            continue;
        }
        let i = (r - 1) / 2;
        if (i < 1 || i > ch - 2) {
            continue;
        }
        for (var dx = -1; dx <= 1; dx++) {
            let c = x + dx;
            if (c < 0 || c >= w || (c & 1) == 0) {
                continue;
            }
            let j = (c + 1) / 2;
            if (j >= 1 && j <= cw - 2 && coarse_edge(j, i)) {
                return true;
            }
        }
    }
    return false;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let w = i32(params.width);
    let h = i32(params.height);
    let at = gid.y * params.width + gid.x;
    if (params.top == 0u && !masked(i32(gid.x), i32(gid.y))) {
        dst[at] = up[at];
        return;
    }
    var x0 = i32(gid.x);
    var y0 = i32(gid.y);
    var c = rgb(src[at]);
    let sp = params.sp;
    for (var iter = 0u; iter < params.max_iter; iter++) {
        let minx = max(i32(round(f32(x0) - sp)), 0);
        let miny = max(i32(round(f32(y0) - sp)), 0);
        let maxx = min(i32(round(f32(x0) + sp)), w - 1);
        let maxy = min(i32(round(f32(y0) + sp)), h - 1);
        var count = 0;
        var sc = vec3<i32>(0);
        var sx = 0;
        var sy = 0;
        for (var y = miny; y <= maxy; y++) {
            let row = u32(y * w);
            var row_count = 0;
            for (var x = minx; x <= maxx; x++) {
                let t = rgb(src[row + u32(x)]);
                if (dist2(t, c) <= params.isr2) {
                    sc += t;
                    sx += x;
                    row_count++;
                }
            }
            count += row_count;
            sy += y * row_count;
        }
        if (count == 0) {
            break;
        }
        let x1 = round_div(sx, count);
        let y1 = round_div(sy, count);
        let s = vec3<i32>(round_div(sc.x, count), round_div(sc.y, count), round_div(sc.z, count));
        let stop = (x0 == x1 && y0 == y1)
            || abs(x1 - x0) + abs(y1 - y0) + dist2(s, c) <= params.eps;
        x0 = x1;
        y0 = y1;
        c = s;
        if (stop) {
            break;
        }
    }
    dst[at] = u32(c.x) | (u32(c.y) << 8u) | (u32(c.z) << 16u) | (255u << 24u);
}
