// Dense inverse search on CPU adapters, each level: the next frame (integers 0..255) as
// bytes, four to a u32, each row padded by `pad` replicated columns on both sides, so that
// flow/dis_search reads the PSZ + 1 pixels under a patch row in a few words and without
// clamping. Byte X of a padded row holds the pixel at column clamp(X - pad, 0, width - 1).

struct Params {
    width: u32,
    height: u32,
    pad: u32,
    // Words of a padded row.
    row_words: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.row_words || gid.y >= params.height) {
        return;
    }
    let row = gid.y * params.width;
    let last = i32(params.width) - 1;
    var word = 0u;
    for (var b = 0u; b < 4u; b++) {
        let x = clamp(i32(4u * gid.x + b) - i32(params.pad), 0, last);
        word |= u32(img[row + u32(x)]) << (8u * b);
    }
    dst[gid.y * params.row_words + gid.x] = word;
}
