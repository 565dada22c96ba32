// Dense inverse search: a level of the previous frame and its unscaled 3x3 Sobel
// derivatives, packed in one u32 per pixel by flow/dis_grad and read by the patch search, the
// densification and the refinement's warp. The levels are integers 0..255 (OpenCV's 8-bit
// levels), so the derivatives are integers within +-1020 and the packing is exact: Ix + 1024
// in bits 0-10, Iy + 1024 in bits 11-21, I0 in bits 22-29. One load a pixel instead of three
// (lavapipe pays per loaded word, per lane).

fn dis_pack(ix: f32, iy: f32, i0: f32) -> u32 {
    let gx = u32(i32(ix) + 1024);
    let gy = u32(i32(iy) + 1024);
    return gx | (gy << 11u) | (u32(i0) << 22u);
}

// (Ix, Iy, I0) of a packed pixel.
fn dis_unpack(v: u32) -> vec3<f32> {
    return vec3<f32>(
        f32(i32(v & 0x7ffu) - 1024),
        f32(i32((v >> 11u) & 0x7ffu) - 1024),
        f32(v >> 22u),
    );
}
