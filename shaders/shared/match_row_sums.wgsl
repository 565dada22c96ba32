// The parameters and bindings of template matching's row segments (`matching/row_sums`, one
// segment an invocation, and `matching/row_sums_group`, eight of a row): for each row segment
// of the template's width starting at (x, y), the sums of (v - c) and (v - c)^2 with
// c = img(x, y), the segment's first pixel. Shifting each segment by one of its own values
// keeps the sums on the scale of the local variation, so that f32 keeps the variance of flat
// windows (OpenCV uses f64 integral images for the same reason).
#import match_window

struct Params {
    img_w: u32,
    img_h: u32,
    out_w: u32,
    t_w: u32,
    blocks_w: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;
// Eight pixels of a row at a time (row_blocks): (sum, sum of squares, shift, pixels).
@group(0) @binding(3) var<storage, read> blocks: array<vec4<f32>>;
