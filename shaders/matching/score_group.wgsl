// Template matching, last step, for templates 8 or more rows tall: what `score` computes,
// eight outputs down a column an invocation. The windows starting at rows y0 .. y0 + 7 (y0 a
// multiple of 8) share the whole blocks of col_blocks from y0 + 8 to e = y0 + 8 (t_h / 8);
// window j adds the segments of rows y0 + j .. y0 + 7 before them and the first R + j
// segments from e after them (R = t_h % 8, a specialisation, so that every index below is a
// literal). The sums are kept about img(x, y0 + 7), a pixel of every one of the eight windows,
// and the score takes them about that pixel (shared/match_score.wgsl). On lavapipe this reads
// 8 + TAIL segments and t_h / 8 - 1 blocks for eight outputs, against up to 14 segments and
// the blocks for each.
#import match_score

const TAIL: u32 = R + BLOCK - 1u;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x = gid.x;
    let g = gid.y;
    let y0 = g * BLOCK;
    if (x >= p.out_w || y0 >= p.out_h) {
        return;
    }
    let tw = f32(p.t_w);
    // y0 + 7 < out_h + t_h - 1, the image's height: the head is inside the image.
    let c = img[(y0 + BLOCK - 1u) * p.img_w + x];
    let nb = p.t_h / BLOCK;
    let block_n = tw * f32(BLOCK);
    var shared_part = vec2<f32>(0.0);
    for (var k = g + 1u; k < g + nb; k++) {
        let b = blocks[k * p.out_w + x];
        shared_part += shifted(b.xy, b.z, c, block_n);
    }
    // head[j]: the segments of rows y0 + j .. y0 + 7.
    var head: array<vec2<f32>, BLOCK>;
    head[7] = segment(x, y0 + 7u, c, tw);
#unroll i 7
    head[{6 - i}] = head[{7 - i}] + segment(x, y0 + {6 - i}u, c, tw);
#end_unroll
    // tail[k]: the first k segments from e (those past the image only follow a window that is
    // not written).
    let e = y0 + nb * BLOCK;
    let last = p.out_h + p.t_h - 2u;
    var tail: array<vec2<f32>, TAIL + 1u>;
    tail[0] = vec2<f32>(0.0);
#unroll k TAIL
    tail[{k + 1}] = tail[{k}] + segment(x, min(e + {k}u, last), c, tw);
#end_unroll
#unroll j 8
    if (y0 + {j}u < p.out_h) {
        let s = head[{j}] + shared_part + tail[{R + j}];
        dst[(y0 + {j}u) * p.out_w + x] = window_score(x, y0 + {j}u, s.x, s.y, c);
    }
#end_unroll
}
