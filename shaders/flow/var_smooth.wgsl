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

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs), the right neighbour's W + dW carried to the next pixel.
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let y = id.y;
    let x0 = id.x * SEG;
    if (x0 >= w || y >= params.height) {
        return;
    }
    let row = y * w;
    let down = y + 1u < params.height;
    let end = min(x0 + SEG, w);
    var c = flow[row + x0] + inc[row + x0];
    for (var x = x0; x < end; x++) {
        let i = row + x;
        var dx = vec2<f32>(0.0);
        var right = vec2<f32>(0.0);
        if (x + 1u < w) {
            right = flow[i + 1u] + inc[i + 1u];
            dx = right - c;
        }
        var dy = vec2<f32>(0.0);
        if (down) {
            dy = flow[i + w] + inc[i + w] - c;
        }
        weight[i] = 0.5 * params.alpha / sqrt(dot(dx, dx) + dot(dy, dy) + params.eps2);
        c = right;
    }
}
