// RGBA8 packed in u32 (R in the low byte) to grey, in fixed point as OpenCV 5's
// cv2.cvtColor(COLOR_RGB2GRAY) on 8-bit input: Y = (wr R + wg G + wb B + 2^14) >> 15, with
// 15-bit weights that sum to 2^15 (Rec. 601: 9798, 19235, 3735), so the result is the
// integer OpenCV gives, bit for bit.
#import image

struct Params {
    img: ImageParams,
    weights: vec4<u32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<u32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    let p = src[src_index(img, i32(gid.x), i32(y))];
    let w = params.weights;
    let sum = w.x * (p & 0xffu) + w.y * ((p >> 8u) & 0xffu) + w.z * ((p >> 16u) & 0xffu);
    dst[dst_index(img, gid.x, y)] = f32((sum + 16384u) >> 15u);
}
