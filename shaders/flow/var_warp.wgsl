// Variational refinement, once per level: the next frame warped back by the flow W
// (bilinear, edge replicated), and the first derivatives the data terms need, all as
// OpenCV's: with A = (I0 + Jw) / 2 and Iz = Jw - I0, (Ix, Iy, Ixz, Iyz) = central differences
// [-1 0 1] (not halved) of A and Iz, the edge replicated; Iz on its own.
#import border
#import var_refine
#import dis_packed

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (Ix, Iy, I0) of the previous frame, packed (flow/dis_grad).
@group(0) @binding(1) var<storage, read> prev: array<u32>;
@group(0) @binding(2) var<storage, read> next_img: array<f32>;
@group(0) @binding(3) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> first: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> iz: array<f32>;

fn size() -> Size {
    return Size(params.width, params.height);
}

// (A, Iz) at pixel (x, y) of the frame (in range).
fn mean_and_difference(x: i32, y: i32) -> vec2<f32> {
    let sz = size();
    let i = u32(y) * params.width + u32(x);
    let hi = vec2<f32>(f32(params.width), f32(params.height));
    // Past the edge every tap reads the edge: clamping the position one pixel out is exact.
    let p = clamp(vec2<f32>(f32(x), f32(y)) + flow[i], vec2<f32>(-1.0), hi);
    let q = floor(p);
    let t = p - q;
    let qx = exact_int(q.x);
    let qy = exact_int(q.y);
    let top = mix(next_img[clamped(qx, qy, sz)], next_img[clamped(qx + 1, qy, sz)], t.x);
    let bottom = mix(next_img[clamped(qx, qy + 1, sz)], next_img[clamped(qx + 1, qy + 1, sz)], t.x);
    let jw = mix(top, bottom, t.y);
    let i0 = dis_unpack(prev[i]).z;
    return vec2<f32>(0.5 * i0 + 0.5 * jw, jw - i0);
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs), (A, Iz) of the pixel and of its left neighbour carried to the
// next pixel: three evaluations a pixel instead of five.
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    let y = i32(id.y);
    let x0 = i32(id.x * SEG);
    if (x0 >= w || y >= h) {
        return;
    }
    let end = min(x0 + i32(SEG), w);
    var left = mean_and_difference(max(x0 - 1, 0), y);
    var centre = mean_and_difference(x0, y);
    for (var x = x0; x < end; x++) {
        let right = mean_and_difference(min(x + 1, w - 1), y);
        let dx = right - left;
        let dy = mean_and_difference(x, min(y + 1, h - 1)) - mean_and_difference(x, max(y - 1, 0));
        let i = u32(y * w + x);
        first[i] = vec4<f32>(dx.x, dy.x, dx.y, dy.y);
        iz[i] = centre.y;
        left = centre;
        centre = right;
    }
}
