// Template matching, step 1, for templates 8 or more pixels wide: what `row_sums` computes,
// eight segments of a row an invocation. The segments starting at x0 .. x0 + 7 (x0 a multiple
// of 8) share the whole blocks of row_blocks from x0 + 8 to e = x0 + 8 (t_w / 8); segment j
// adds the pixels x0 + j .. x0 + 7 before them and the first R + j pixels from e after them
// (R = t_w % 8, a specialisation, so that every index below is a literal). The sums are kept
// about pixel x0 + 7, which every one of the eight segments holds, and each is shifted to its
// own first pixel at the end. On lavapipe this reads 8 + TAIL pixels and t_w / 8 - 1 blocks for
// eight segments, against up to 14 pixels and the blocks for each.
#import match_row_sums

const TAIL: u32 = R + BLOCK - 1u;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let g = gid.x;
    let x0 = g * BLOCK;
    let y = gid.y;
    if (x0 >= p.out_w || y >= p.img_h) {
        return;
    }
    let row = y * p.img_w;
    let tw = f32(p.t_w);
    // x0 + 7 < out_w + t_w - 1 = img_w: the head is inside the row.
    var v: array<f32, BLOCK>;
#unroll i 8
    v[{i}] = img[row + x0 + {i}u];
#end_unroll
    let c = v[7];
    let nb = p.t_w / BLOCK;
    var shared_part = vec2<f32>(0.0);
    let brow = y * p.blocks_w;
    for (var k = g + 1u; k < g + nb; k++) {
        let b = blocks[brow + k];
        shared_part += shifted(b.xy, b.z, c, f32(BLOCK));
    }
    // head[j]: pixels x0 + j .. x0 + 7 (pixel 7 is c itself).
    var head: array<vec2<f32>, BLOCK>;
    head[7] = vec2<f32>(0.0);
#unroll i 7
    {
        let d = v[{6 - i}] - c;
        head[{6 - i}] = head[{7 - i}] + vec2<f32>(d, d * d);
    }
#end_unroll
    // tail[k]: the first k pixels from e (those past the row only follow a segment that is
    // not written).
    let e = x0 + nb * BLOCK;
    let last = p.img_w - 1u;
    var tail: array<vec2<f32>, TAIL + 1u>;
    tail[0] = vec2<f32>(0.0);
#unroll k TAIL
    {
        let d = img[row + min(e + {k}u, last)] - c;
        tail[{k + 1}] = tail[{k}] + vec2<f32>(d, d * d);
    }
#end_unroll
    let out = y * p.out_w + x0;
#unroll j 8
    if (x0 + {j}u < p.out_w) {
        dst[out + {j}u] = shifted(head[{j}] + shared_part + tail[{R + j}], c, v[{j}], tw);
    }
#end_unroll
}
