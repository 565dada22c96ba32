// What the resize kernels share (`geometry/resize`, one output an invocation, and
// `geometry/resize_linear_stream`, the CPU shape of the bilinear modes): the parameters, the
// bindings, clamped reads and the bilinear axis positions of cv2.resize.
#import border

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    mode: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

fn at(x: i32, y: i32) -> Px {
    let xi = clamp(x, 0, i32(params.src_w) - 1);
    let yi = clamp(y, 0, i32(params.src_h) - 1);
    return px_load(u32(yi) * params.src_w + u32(xi));
}

// The position (d + 0.5) n / m - 0.5 of output pixel d (of m) on a source axis of n pixels,
// as (floor, fraction), from exact integers: ((2d + 1) n - m) / 2m.
fn centre_pos(d: u32, n: u32, m: u32) -> vec2<f32> {
    let num = i32((2u * d + 1u) * n) - i32(m);
    let den = i32(2u * m);
    let s = floor_div(num, den);
    return vec2<f32>(f32(s), f32(num - s * den) / f32(den));
}

// Bilinear position and weight along one axis (OpenCV's clamping at the edges).
fn linear_axis(d: u32, n: u32, m: u32, area: bool) -> vec2<f32> {
    var s: i32;
    var t: f32;
    if (area) {
        // s = floor(d n / m), t = frac((d + 1) - (s + 1) m / n), 0 when <= 0.
        s = floor_div(i32(d * n), i32(m));
        let num = i32((d + 1u) * n) - (s + 1) * i32(m);
        t = select(f32(num - floor_div(num, i32(n)) * i32(n)) / f32(n), 0.0, num <= 0);
    } else {
        let c = centre_pos(d, n, m);
        s = exact_int(c.x);
        t = c.y;
    }
    if (s < 0) {
        s = 0;
        t = 0.0;
    }
    if (s >= i32(n) - 1) {
        s = i32(n) - 1;
        t = 0.0;
    }
    return vec2<f32>(f32(s), t);
}
