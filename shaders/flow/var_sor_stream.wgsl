// Variational refinement, one half of a red-black SOR sweep, shaped for CPU adapters: what
// flow/var_sor computes, one invocation taking SEG pixels of one colour along a row (every
// other pixel of 2 SEG columns) in order, so that the right neighbour it reads for one pixel
// is the left neighbour of the next (lavapipe pays per invocation, and per load).

struct Params {
    width: u32,
    height: u32,
    parity: u32,
    omega: f32,
}

const SEG: u32 = 16u;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lhs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> rhs: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> inc: array<vec2<f32>>;

// Invocation n takes segment n % segments of row n / segments, so that lanes are not left
// idle on narrow levels (a row of 32 pixels is one segment).
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = params.width;
    let segments = (w + 2u * SEG - 1u) / (2u * SEG);
    let y = gid.x / segments;
    let x0 = 2u * SEG * (gid.x % segments) + ((y + params.parity) & 1u);
    if (x0 >= w || y >= params.height) {
        return;
    }
    let row = y * w;
    let up_ok = y > 0u;
    let down_ok = y + 1u < params.height;
    var left = vec2<f32>(0.0);
    if (x0 > 0u) {
        left = inc[row + x0 - 1u];
    }
    let end = min(x0 + 2u * SEG, w);
    for (var x = x0; x < end; x += 2u) {
        let i = row + x;
        let a = lhs[i];
        let b = rhs[i];
        var right = vec2<f32>(0.0);
        if (x + 1u < w) {
            right = inc[i + 1u];
        }
        // The left edge weight is 0 at the first column (flow/var_terms), the right one
        // past the last.
        var sigma = b.y * left + b.w * right;
        if (up_ok) {
            sigma += b.z * inc[i - w];
        }
        if (down_ok) {
            sigma += b.w * inc[i + w];
        }
        let d = inc[i];
        let du = d.x + params.omega * ((sigma.x + a.w - a.y * d.y) / a.x - d.x);
        let dv = d.y + params.omega * ((sigma.y + b.x - a.y * du) / a.z - d.y);
        inc[i] = vec2<f32>(du, dv);
        left = right;
    }
}
