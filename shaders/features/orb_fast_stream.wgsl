// ORB's FAST-9 corner score of one pyramid level (shared/fast_score.wgsl), the CPU shape
// (features/orb_fast is the GPU's): an invocation owns four adjacent columns and BH rows and
// streams its source rows down once, each row's ten pixels (c0 - 3 .. c0 + 6) read once into a
// window of the last seven rows, and scores its four pixels together (one a component). The
// window is indexed by constants only, so it stays in registers: each pixel is read about
// (BH + 6) / BH x 10 / 4 times instead of 17. Pixels within 3 of the edge score 0.
#import fast_score

alias V = vec4<f32>;

const BH: i32 = 32;

struct Params {
    width: u32,
    height: u32,
    threshold: i32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> level: array<f32>;
@group(0) @binding(2) var<storage, read_write> score: array<f32>;

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let c0 = 4 * i32(gid.x);
    let y0 = i32(gid.y) * BH;
    if (c0 >= w || y0 >= h) {
        return;
    }
    let y1 = min(y0 + BH, h);
    // Source rows y - 6 .. y, columns c0 - 3 .. c0 + 6 (clamped: only pixels that score 0
    // read past the edge).
    var ring: array<array<f32, 10>, 7>;
    for (var y = y0 - 3; y < y1 + 3; y++) {
#unroll r 6
        ring[{r}] = ring[{r + 1}];
#end_unroll
        let row = u32(clamp(y, 0, h - 1)) * params.width;
#unroll t 10
        ring[6][{t}] = round(level[row + u32(clamp(c0 - 3 + {t}, 0, w - 1))]);
#end_unroll
        let r = y - 3;
        if (r < y0) {
            continue;
        }
        let centre = V(ring[3][3], ring[3][4], ring[3][5], ring[3][6]);
        var d: array<V, 16>;
        d[0] = centre - V(ring[6][3], ring[6][4], ring[6][5], ring[6][6]);
        d[1] = centre - V(ring[6][4], ring[6][5], ring[6][6], ring[6][7]);
        d[2] = centre - V(ring[5][5], ring[5][6], ring[5][7], ring[5][8]);
        d[3] = centre - V(ring[4][6], ring[4][7], ring[4][8], ring[4][9]);
        d[4] = centre - V(ring[3][6], ring[3][7], ring[3][8], ring[3][9]);
        d[5] = centre - V(ring[2][6], ring[2][7], ring[2][8], ring[2][9]);
        d[6] = centre - V(ring[1][5], ring[1][6], ring[1][7], ring[1][8]);
        d[7] = centre - V(ring[0][4], ring[0][5], ring[0][6], ring[0][7]);
        d[8] = centre - V(ring[0][3], ring[0][4], ring[0][5], ring[0][6]);
        d[9] = centre - V(ring[0][2], ring[0][3], ring[0][4], ring[0][5]);
        d[10] = centre - V(ring[1][1], ring[1][2], ring[1][3], ring[1][4]);
        d[11] = centre - V(ring[2][0], ring[2][1], ring[2][2], ring[2][3]);
        d[12] = centre - V(ring[3][0], ring[3][1], ring[3][2], ring[3][3]);
        d[13] = centre - V(ring[4][0], ring[4][1], ring[4][2], ring[4][3]);
        d[14] = centre - V(ring[5][1], ring[5][2], ring[5][3], ring[5][4]);
        d[15] = centre - V(ring[6][2], ring[6][3], ring[6][4], ring[6][5]);
        // An arc of 9 holds one pixel of each of the 8 opposite pairs: where some pair has
        // neither beyond the threshold on a side, no arc is on that side (OpenCV's quick
        // test); the score runs only where some pixel of the group passes it.
        let t = V(f32(params.threshold));
        var dark = vec4<bool>(true);
        var bright = vec4<bool>(true);
#unroll k 8
        dark = dark & ((d[{k}] > t) | (d[{k + 8}] > t));
        bright = bright & ((d[{k}] < -t) | (d[{k + 8}] < -t));
#end_unroll
        var s = V(0.0);
        if (any(dark | bright)) {
            s = fast_score(d, f32(params.threshold));
        }
        let cols = vec4<i32>(c0) + vec4<i32>(0, 1, 2, 3);
        let inside = (cols >= vec4<i32>(3)) & (cols < vec4<i32>(w - 3)) & vec4<bool>(r >= 3 && r < h - 3);
        s = select(V(0.0), s, inside);
        let at = u32(r) * params.width + u32(c0);
        for (var j = 0; j < 4; j++) {
            if (c0 + j < w) {
                score[at + u32(j)] = s[j];
            }
        }
    }
}
