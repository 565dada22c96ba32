// Window statistics for template matching, step 0: each row cut into blocks of eight pixels.
// Block b of row y covers pixels 8b .. 8b + 7 (fewer at the right edge) and holds the sums of
// (v - c) and (v - c)^2 with c = img(8b, y), the block's first pixel, so that `row_sums` reads
// a segment's whole blocks instead of its pixels (8 times fewer reads) and flat blocks are
// exactly zero.

struct Params {
    img_w: u32,
    img_h: u32,
    blocks_w: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
// (sum (v - c), sum (v - c)^2, c, pixels in the block).
@group(0) @binding(2) var<storage, read_write> blocks: array<vec4<f32>>;

const BLOCK: u32 = 8u;

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x0 = gid.x * BLOCK;
    if (x0 >= p.img_w || gid.y >= p.img_h) {
        return;
    }
    let base = gid.y * p.img_w + x0;
    let c = img[base];
    let n = min(BLOCK, p.img_w - x0);
    var s1 = 0.0;
    var s2 = 0.0;
    for (var i = 1u; i < n; i++) {
        let d = img[base + i] - c;
        s1 += d;
        s2 += d * d;
    }
    blocks[gid.y * p.blocks_w + gid.x] = vec4<f32>(s1, s2, c, f32(n));
}
