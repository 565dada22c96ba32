// Lucas-Kanade, per level: the previous frame's Scharr gradient (divided by 32, the true
// derivative; reflect-101 border) with the pixel itself, (Ix, Iy, I, 0), and where `products`
// is set the structure tensor's products per pixel, (Ix^2, Ix Iy, Iy^2, 0), which dense flow
// then sums over its window (the sparse tracker needs only the first).
#import scharr_bindings

fn at(x: i32, y: i32) -> f32 {
    let xi = border_index(x, i32(params.width), BORDER_REFLECT101);
    let yi = border_index(y, i32(params.height), BORDER_REFLECT101);
    return src[u32(yi) * params.width + u32(xi)];
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let ix = (3.0 * (at(x + 1, y - 1) + at(x + 1, y + 1)) + 10.0 * at(x + 1, y)
        - 3.0 * (at(x - 1, y - 1) + at(x - 1, y + 1)) - 10.0 * at(x - 1, y)) / 32.0;
    let iy = (3.0 * (at(x - 1, y + 1) + at(x + 1, y + 1)) + 10.0 * at(x, y + 1)
        - 3.0 * (at(x - 1, y - 1) + at(x + 1, y - 1)) - 10.0 * at(x, y - 1)) / 32.0;
    let i = gid.y * params.width + gid.x;
    grad[i] = vec4<f32>(ix, iy, at(x, y), 0.0);
    if (params.products != 0u) {
        tensor[i] = vec4<f32>(ix * ix, ix * iy, iy * iy, 0.0);
    }
}
