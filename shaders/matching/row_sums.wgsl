// Window statistics for template matching, step 1: for each row segment of the template's
// width starting at (x, y), the sums of (v - c) and (v - c)^2 with c = img(x, y), the
// segment's first pixel, from the pixels at its ends and the blocks of row_blocks between. Shifting each segment by one of its own values keeps the sums on
// the scale of the local variation, so that f32 keeps the variance of flat windows (OpenCV
// uses f64 integral images for the same reason).

struct Params {
    img_w: u32,
    img_h: u32,
    out_w: u32,
    t_w: u32,
    blocks_w: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;
// Eight pixels of a row at a time (row_blocks): (sum, sum of squares, shift, pixels).
@group(0) @binding(3) var<storage, read> blocks: array<vec4<f32>>;

const BLOCK: u32 = 8u;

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
    // last one singly, the blocks between as a whole (re-shifted: a block of n pixels
    // shifted by c_b contributes b1 + n d and b2 + 2 d b1 + n d^2 with d = c_b - c).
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
        let d = b.z - c;
        s1 += b.x + f32(BLOCK) * d;
        s2 += b.y + 2.0 * d * b.x + f32(BLOCK) * d * d;
    }
    for (var x = max(end_block * BLOCK, head_end); x < x_end; x++) {
        let d = img[row + x] - c;
        s1 += d;
        s2 += d * d;
    }
    dst[gid.y * p.out_w + gid.x] = vec2<f32>(s1, s2);
}
