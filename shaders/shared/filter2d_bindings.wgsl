// What both shapes of filter2D share (filter/filter2d, a tile in workgroup memory, and
// filter/filter2d_stream, rows streamed through registers): the parameters, the bindings and
// the taps, row-major, in a uniform array.
#import image

// Up to 31 x 31 taps, four to a vec4 (uniform arrays have a 16-byte stride).
const MAX_TAP_VEC4: u32 = 241u;

struct Params {
    img: ImageParams,
    rx: i32,
    ry: i32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
@group(0) @binding(3) var<uniform> weights: array<vec4<f32>, MAX_TAP_VEC4>;
