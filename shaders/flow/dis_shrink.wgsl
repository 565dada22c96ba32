// Dense inverse search: a pyramid level at exactly 1 / F of the size of the one below (F = 2
// or 4, a specialisation), as flow/dis_round leaves cv2.resize's INTER_AREA of it: each pixel
// the mean of its F x F block, summed in geometry/resize's order (along each row, then the
// rows; its area weights are powers of two, so the sums are the same to the bit), rounded as
// OpenCV's 8-bit levels (halving rounds halves up, (sum + 2) >> 2; quartering to even, as
// its cvRound) and saturated to 0..255. One dispatch instead of a resize and a rounding pass,
// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).

struct Params {
    // The output's size (the source is F times it).
    width: u32,
    height: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// The source row by pairs (its width, F times the output's, is even).
@group(0) @binding(1) var<storage, read> src: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let y = id.y;
    let x0 = id.x * SEG;
    if (x0 >= w || y >= params.height) {
        return;
    }
    let end = min(x0 + SEG, w);
    // Pairs in a source row.
    let sw = F * w / 2u;
    let top = F * y * sw;
    for (var x = x0; x < end; x++) {
        var acc = 0.0;
#unroll r F
        {
            let base = top + {r}u * sw + F / 2u * x;
            let p = src[base];
            var row = p.x + p.y;
#unroll c F / 2 - 1
            {
                let q = src[base + {c + 1}u];
                row += q.x;
                row += q.y;
            }
#end_unroll
            acc += row;
        }
#end_unroll
        let v = acc / f32(F * F);
        var rounded = round(v);
        if (F == 2u) {
            rounded = floor(v + 0.5);
        }
        dst[y * w + x] = clamp(rounded, 0.0, 255.0);
    }
}
