// Window statistics for template matching, step 2: the row segments of `row_sums` gathered
// eight rows at a time. Block k of column x covers the segments starting at (x, 8k) ..
// (x, 8k + 7) (fewer at the bottom) and holds the sums of (v - c) and (v - c)^2 over their
// pixels with c = img(x, 8k), the block's first pixel; a segment shifted by its own c_j
// contributes r1 + w d and r2 + 2 d r1 + w d^2 with d = c_j - c. The score step then reads a
// window's whole blocks instead of its rows (8 times fewer reads); shifting by one of the
// block's own pixels keeps flat blocks exactly zero, as the segments are.

struct Params {
    img_w: u32,
    img_h: u32,
    out_w: u32,
    t_w: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read> rows: array<vec2<f32>>;
// (sum (v - c), sum (v - c)^2, c, rows in the block).
@group(0) @binding(3) var<storage, read_write> blocks: array<vec4<f32>>;

const BLOCK: u32 = 8u;

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let y0 = gid.y * BLOCK;
    if (gid.x >= p.out_w || y0 >= p.img_h) {
        return;
    }
    let tw = f32(p.t_w);
    let c = img[y0 * p.img_w + gid.x];
    let n = min(BLOCK, p.img_h - y0);
    var s1 = 0.0;
    var s2 = 0.0;
    for (var j = 0u; j < n; j++) {
        let y = y0 + j;
        let d = img[y * p.img_w + gid.x] - c;
        let r = rows[y * p.out_w + gid.x];
        s1 += r.x + tw * d;
        s2 += r.y + 2.0 * d * r.x + tw * d * d;
    }
    blocks[gid.y * p.out_w + gid.x] = vec4<f32>(s1, s2, c, f32(n));
}
