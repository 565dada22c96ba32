// Variational refinement, each fixed-point iteration: every pixel's smoothness weight,
// (alpha / 2) Psi' of the squared forward differences of the current flow W + dW (0 past the
// last column and row), as OpenCV's.

struct Params {
    width: u32,
    height: u32,
    alpha: f32,
    eps2: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> inc: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> weight: array<f32>;

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let c = flow[i] + inc[i];
    var dx = vec2<f32>(0.0);
    var dy = vec2<f32>(0.0);
    if (gid.x + 1u < params.width) {
        dx = flow[i + 1u] + inc[i + 1u] - c;
    }
    if (gid.y + 1u < params.height) {
        dy = flow[i + params.width] + inc[i + params.width] - c;
    }
    weight[i] = 0.5 * params.alpha / sqrt(dot(dx, dx) + dot(dy, dy) + params.eps2);
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
