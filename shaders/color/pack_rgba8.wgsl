// Four f32 channels to RGBA8 packed in u32: rounded half to even and saturated to 0..255,
// as OpenCV's saturate_cast<uchar>.
#import image

struct Params {
    img: ImageParams,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    let v = vec4<u32>(clamp(round(src[src_index(img, i32(gid.x), i32(y))]), vec4<f32>(0.0), vec4<f32>(255.0)));
    dst[dst_index(img, gid.x, y)] = v.x | (v.y << 8u) | (v.z << 16u) | (v.w << 24u);
}
