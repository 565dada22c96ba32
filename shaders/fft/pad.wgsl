// Copies a real image into a larger (or smaller) canvas: dst(x, y) = src(x - ox, y - oy),
// with the border mode for source coordinates up to (bx, by) outside the image and zero
// beyond. It pads images for FFT convolution (as cv2.copyMakeBorder, then zeros up to the
// transform size) and crops the result back. `bias` is subtracted from the image's own
// pixels (template matching centres the image to keep the FFT's rounding small).
#import border

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    ox: i32,
    oy: i32,
    bx: i32,
    by: i32,
    border: u32,
    border_value: f32,
    bias: f32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.dst_w || gid.y >= p.dst_h) {
        return;
    }
    let sx = i32(gid.x) - p.ox;
    let sy = i32(gid.y) - p.oy;
    let w = i32(p.src_w);
    let h = i32(p.src_h);
    var v = 0.0;
    if (sx >= -p.bx && sx < w + p.bx && sy >= -p.by && sy < h + p.by) {
        let ix = border_index(sx, w, p.border);
        let iy = border_index(sy, h, p.border);
        if (ix < 0 || iy < 0) {
            v = p.border_value;
        } else {
            v = src[u32(iy) * p.src_w + u32(ix)] - p.bias;
        }
    }
    dst[gid.y * p.dst_w + gid.x] = v;
}
