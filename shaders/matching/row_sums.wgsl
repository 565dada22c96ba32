// Template matching, step 1, one segment an invocation (templates narrower than 8 pixels;
// `row_sums_group` is the shape for the others): each row segment of the template's width
// from the pixels at its ends and the blocks of row_blocks between (shared/match_row_sums.wgsl).
#import match_row_sums

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.out_w || gid.y >= p.img_h) {
        return;
    }
    let row = gid.y * p.img_w;
    let c = img[row + gid.x];
    var s1 = 0.0;
    var s2 = 0.0;
    // Pixels x + 1 .. x + t_w - 1: those before the first whole block of eight and after the
    // last one singly, the blocks between as a whole (re-shifted to c).
    let x_end = gid.x + p.t_w;
    let first_block = (gid.x + BLOCK) / BLOCK;
    let end_block = max(x_end / BLOCK, first_block);
    let head_end = min(first_block * BLOCK, x_end);
    for (var x = gid.x + 1u; x < head_end; x++) {
        let d = img[row + x] - c;
        s1 += d;
        s2 += d * d;
    }
    let brow = gid.y * p.blocks_w;
    for (var k = first_block; k < end_block; k++) {
        let b = blocks[brow + k];
        let s = shifted(b.xy, b.z, c, f32(BLOCK));
        s1 += s.x;
        s2 += s.y;
    }
    for (var x = max(end_block * BLOCK, head_end); x < x_end; x++) {
        let d = img[row + x] - c;
        s1 += d;
        s2 += d * d;
    }
    dst[gid.y * p.out_w + gid.x] = vec2<f32>(s1, s2);
}
