// Hough lines, second pass, shaped for CPU adapters: what hough/lines_vote computes, one
// invocation per angle walking the points in order and adding to its own row of the
// accumulator with plain loads and stores (no atomics: no other invocation writes the row;
// every lane reads the same point, one load). A dispatch takes the points first .. first +
// chunk, so that where the driver cuts long loops the host splits them over dispatches.

struct Params {
    numangle: u32,
    numrho: u32,
    first: u32,
    chunk: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> points: array<u32>;
@group(0) @binding(2) var<storage, read> trig: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> accum: array<u32>;

@compute @workgroup_size(8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= params.numangle) {
        return;
    }
    let t = trig[n];
    let row = n * params.numrho;
    let offset = i32(params.numrho - 1u) / 2;
    let end = min(points[0], params.first + min(params.chunk, points[0]));
    for (var p = params.first; p < end; p++) {
        let packed = points[1u + p];
        let x = f32(packed & 0xffffu);
        let y = f32(packed >> 16u);
        let i = row + u32(i32(round(x * t.x + y * t.y)) + offset);
        accum[i] = accum[i] + 1u;
    }
}
