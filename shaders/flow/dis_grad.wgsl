// Dense inverse search, each level: the previous frame with its unscaled 3x3 Sobel
// derivatives (reflect-101), as OpenCV's spatialGradient gives them to DIS: (Ix, Iy, I0)
// per pixel, packed in a u32 (shared/dis_packed). The patch search, the densification and the
// refinement's warp read the frame from here.
#import border
#import dis_packed

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

fn at(x: i32, y: i32) -> f32 {
    let xi = border_index(x, i32(params.width), BORDER_REFLECT101);
    let yi = border_index(y, i32(params.height), BORDER_REFLECT101);
    return img[u32(yi) * params.width + u32(xi)];
}

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let gx = (at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1))
        - (at(x - 1, y - 1) + 2.0 * at(x - 1, y) + at(x - 1, y + 1));
    let gy = (at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1))
        - (at(x - 1, y - 1) + 2.0 * at(x, y - 1) + at(x + 1, y - 1));
    dst[gid.y * params.width + gid.x] = dis_pack(gx, gy, at(x, y));
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
