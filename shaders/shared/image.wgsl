// The header every image kernel's parameters start with, and index helpers.
//
// A dispatch computes output rows [dst_row0, dst_row0 + rows). Each image is bound as a range
// of rows of its buffer (so that images larger than one storage binding are processed band by
// band); `*_base` is the element index, inside the bound range, of that range's first row.
#import border

// Set when rows start on 16-byte boundaries (width a multiple of 4): grey kernels may then
// read and write four pixels at once.
const FLAG_QUAD_ROWS: u32 = 1u;
// Set when the kernel's reach is smaller than the image in both directions, so that borders
// take border_index_near.
const FLAG_NEAR_BORDER: u32 = 2u;

fn border_map(p: i32, len: u32, img: ImageParams) -> i32 {
    if ((img.flags & FLAG_NEAR_BORDER) != 0u) {
        return border_index_near(p, i32(len), img.border);
    }
    return border_index(p, i32(len), img.border);
}

struct ImageParams {
    width: u32,
    height: u32,
    dst_row0: u32,
    dst_base: u32,
    src_row0: u32,
    src_base: u32,
    border: u32,
    rows: u32,
    flags: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    border_value: vec4<f32>,
}

fn src_index(img: ImageParams, x: i32, y: i32) -> u32 {
    return img.src_base + u32(y - i32(img.src_row0)) * img.width + u32(x);
}

fn dst_index(img: ImageParams, x: u32, y: u32) -> u32 {
    return img.dst_base + (y - img.dst_row0) * img.width + x;
}
