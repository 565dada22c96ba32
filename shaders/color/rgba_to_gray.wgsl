// Colour to grey: Y = kr R + kg G + kb B (Rec. 601: 0.299, 0.587, 0.114 as cv2.cvtColor;
// Rec. 709: 0.2126, 0.7152, 0.0722).
#import image

struct Params {
    img: ImageParams,
    coeffs: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    let c = src[src_index(img, i32(gid.x), i32(y))];
    let k = params.coeffs;
    dst[dst_index(img, gid.x, y)] = k.x * c.x + k.y * c.y + k.z * c.z;
}
