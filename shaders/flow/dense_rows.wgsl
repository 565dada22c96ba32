// Dense Lucas-Kanade, one iteration, first half: each pixel's term and its sums along rows.
// With F the current flow, e = J(x + F(x)) - I(x) (bilinear, reflect-101) and g = grad I(x),
// the term is g (g . F(x) - e). Summed over a window around x it gives G F' for the window's
// own Lucas-Kanade step from F(x), every pixel's mismatch linearised about its own flow:
// J(y + F(x)) ~ J(y + F(y)) + g(y) . (F(x) - F(y)). That keeps the window's least-squares
// solve (not each pixel's) as the fixed point, at one sample of J per pixel and iteration
// instead of a window's. One invocation walks a segment of `seg` pixels of a row (the whole
// row in the CPU shape; 16 pixels on GPUs, for enough invocations) with a running sum over the
// last 2r + 1 terms (kept in a ring; the sum is taken afresh from the ring every 64 pixels so
// that f32 rounding does not build up), writing the row means; dense_cols finishes the window.
#import border

struct Params {
    width: u32,
    height: u32,
    r: i32,
    _pad: u32,
    // Pixels per invocation, segments per row, and invocations per row of the dispatch grid.
    seg: u32,
    segments: u32,
    grid_x: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> next_img: array<f32>;
// (Ix, Iy, I, 0) of the previous frame.
@group(0) @binding(2) var<storage, read> grad: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> flow: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> rows: array<vec2<f32>>;

const RESTART: i32 = 64;

fn at(x: i32, y: i32) -> f32 {
    let xi = border_index(x, i32(params.width), BORDER_REFLECT101);
    let yi = border_index(y, i32(params.height), BORDER_REFLECT101);
    return next_img[u32(yi) * params.width + u32(xi)];
}

// The term of pixel (x, y), x reflected into the row.
fn term(xv: i32, y: i32) -> vec2<f32> {
    let x = border_index(xv, i32(params.width), BORDER_REFLECT101);
    let i = u32(y) * params.width + u32(x);
    let f = flow[i].xy;
    let g = grad[i];
    // Clamped far outside (any such position reads the reflected image the same way up to
    // rounding of its fraction), so that the floors convert exactly by exact_int.
    let p = clamp(vec2<f32>(f32(x), f32(y)) + f, vec2<f32>(-2097152.0), vec2<f32>(2097152.0));
    let q = floor(p);
    let t = p - q;
    let qx = exact_int(q.x);
    let qy = exact_int(q.y);
    let j = mix(mix(at(qx, qy), at(qx + 1, qy), t.x), mix(at(qx, qy + 1), at(qx + 1, qy + 1), t.x), t.y);
    let s = dot(g.xy, f) - (j - g.z);
    return g.xy * s;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    // Segments of one row are consecutive invocations (one division per invocation).
    let t = gid.y * params.grid_x + gid.x;
    if (t >= params.height * params.segments) {
        return;
    }
    let yu = t / params.segments;
    let y = i32(yu);
    let x0 = i32((t - yu * params.segments) * params.seg);
    let r = params.r;
    let n = 2 * r + 1;
    let inv = 1.0 / f32(n);
    let w = min(i32(params.width), x0 + i32(params.seg));
    var ring: array<vec2<f32>, 64>;
    var sum = vec2<f32>(0.0);
    for (var k = -r; k <= r; k++) {
        let v = term(x0 + k, y);
        ring[k + r] = v;
        sum += v;
    }
    let row = u32(y) * params.width;
    rows[row + u32(x0)] = sum * inv;
    var slot = n - 1;
    var restart = RESTART;
    for (var x = x0 + 1; x < w; x++) {
        // The slot of position x + r, which held x - r - 1.
        // (x + 2r) mod n, kept by a counter: integer division runs one lane at a time on CPUs.
        slot = select(slot + 1, 0, slot + 1 == n);
        let v = term(x + r, y);
        sum += v - ring[slot];
        ring[slot] = v;
        restart -= 1;
        if (restart == 0) {
            restart = RESTART;
            sum = vec2<f32>(0.0);
            for (var k = 0; k < n; k++) {
                sum += ring[k];
            }
        }
        rows[row + u32(x)] = sum * inv;
    }
}
