// RGBA8 packed in u32 (R in the low byte) to four f32 channels in 0..255.
#import image

struct Params {
    img: ImageParams,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    let p = src[src_index(img, i32(gid.x), i32(y))];
    let v = vec4<u32>(p & 0xffu, (p >> 8u) & 0xffu, (p >> 16u) & 0xffu, p >> 24u);
    dst[dst_index(img, gid.x, y)] = vec4<f32>(v);
}
