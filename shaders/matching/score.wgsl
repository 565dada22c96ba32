// Template matching, last step, one output an invocation (small templates; `score_group` is
// the shape for templates of 8 rows or more): the window sums from `row_sums` and
// `col_blocks` (segments and blocks re-shifted to the window's first pixel C), the cross term
// cc, and the score of the method (shared/match_score.wgsl).
#import match_score

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.out_w || gid.y >= p.out_h) {
        return;
    }
    let tw = f32(p.t_w);
    let big_c = img[gid.y * p.img_w + gid.x];
    var s = vec2<f32>(0.0);
    // Rows gid.y .. gid.y + t_h - 1: the segments before the first whole block of 8 rows and
    // after the last one singly, the blocks between as a whole (see col_blocks).
    let y_end = gid.y + p.t_h;
    let first_block = (gid.y + BLOCK - 1u) / BLOCK;
    let end_block = max(y_end / BLOCK, first_block);
    let head_end = min(first_block * BLOCK, y_end);
    for (var y = gid.y; y < head_end; y++) {
        s += segment(gid.x, y, big_c, tw);
    }
    let block_n = tw * f32(BLOCK);
    for (var k = first_block; k < end_block; k++) {
        let b = blocks[k * p.out_w + gid.x];
        s += shifted(b.xy, b.z, big_c, block_n);
    }
    for (var y = max(end_block * BLOCK, head_end); y < y_end; y++) {
        s += segment(gid.x, y, big_c, tw);
    }
    dst[gid.y * p.out_w + gid.x] = window_score(gid.x, gid.y, s.x, s.y, big_c);
}
