// Dense Lucas-Kanade's window sums: the mean over a (2r + 1)-pixel line of a four-channel
// image, along rows or along columns (reflect-101 border), two passes making the square
// window. One invocation walks `seg` pixels of a line (the whole line in the CPU shape, 16 on
// GPUs) with a running sum (one pixel in and one out per step), started afresh every 64 pixels
// so that f32 rounding does not build up along the line.

#import border

struct Params {
    width: u32,
    height: u32,
    r: i32,
    // 0: along rows; 1: along columns.
    vertical: u32,
    // Pixels per invocation, segments per line, and invocations per row of the dispatch grid.
    seg: u32,
    segments: u32,
    grid_x: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

// A power of two (the test below masks).
const RESTART: i32 = 64;

// The pixel at position p (reflected into the line) of the line starting at `base`.
fn tap(base: u32, stride: u32, len: i32, p: i32) -> vec4<f32> {
    return src[base + u32(border_index(p, len, BORDER_REFLECT101)) * stride];
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let vertical = p.vertical != 0u;
    let lines = select(p.height, p.width, vertical);
    let t = gid.y * p.grid_x + gid.x;
    if (t >= lines * p.segments) {
        return;
    }
    // Along rows a row's segments are neighbours; along columns neighbouring columns are.
    var line = 0u;
    var part = 0u;
    if (vertical) {
        part = t / lines;
        line = t - part * lines;
    } else {
        line = t / p.segments;
        part = t - line * p.segments;
    }
    let x0 = i32(part * p.seg);
    let len = i32(select(p.width, p.height, vertical));
    let end = min(len, x0 + i32(p.seg));
    let stride = select(1u, p.width, vertical);
    let base = select(line * p.width, line, vertical);
    let r = p.r;
    let inv = 1.0 / f32(2 * r + 1);
    var sum = vec4<f32>(0.0);
    for (var x = x0; x < end; x++) {
        if (x == x0 || (x & (RESTART - 1)) == 0) {
            sum = vec4<f32>(0.0);
            for (var k = -r; k <= r; k++) {
                sum += tap(base, stride, len, x + k);
            }
        } else {
            sum += tap(base, stride, len, x + r) - tap(base, stride, len, x - r - 1);
        }
        dst[base + u32(x) * stride] = sum * inv;
    }
}
