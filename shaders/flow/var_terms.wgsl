// Variational refinement, each fixed-point iteration: every pixel's 2x2 system for the
// increment dW (OpenCV's ComputeDataTerm and smoothness passes, as a gather). The data terms
// are linearised about the current dW with the robust weights of Psi', normalised by the
// gradients plus zeta^2 (which also regularises the diagonal); a pixel's smoothness weight
// (flow/var_smooth) belongs to its edges to the right and down. Writes (A11, A12, A22, b1)
// and (b2, left edge weight, upper edge weight, own weight).

struct Params {
    width: u32,
    height: u32,
    alpha: f32,
    gamma: f32,
    delta: f32,
    // epsilon^2 and zeta^2.
    eps2: f32,
    zeta2: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (Ix, Iy, Ixz, Iyz) and (Iz, Ixx, Ixy, Iyy).
@group(0) @binding(1) var<storage, read> first: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> second: array<vec4<f32>>;
// The flow W being refined, the increment dW and the smoothness weights.
@group(0) @binding(3) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> inc: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read> weight: array<f32>;
@group(0) @binding(6) var<storage, read_write> lhs: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> rhs: array<vec4<f32>>;

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let w = i32(params.width);
    let h = i32(params.height);
    let i = gid.y * params.width + gid.x;
    let f = first[i];
    let s = second[i];
    let ix = f.x;
    let iy = f.y;
    let ixz = f.z;
    let iyz = f.w;
    let iz = s.x;
    let ixx = s.y;
    let ixy = s.z;
    let iyy = s.w;
    let d = inc[i];
    let z2 = params.zeta2;
    // Brightness constancy.
    let n_i = ix * ix + iy * iy + z2;
    let k = iz + ix * d.x + iy * d.y;
    let w_i = 0.5 * params.delta / sqrt(k * k / n_i + params.eps2) / n_i;
    var a11 = w_i * ix * ix + z2;
    var a12 = w_i * ix * iy;
    var a22 = w_i * iy * iy + z2;
    var b1 = -w_i * iz * ix;
    var b2 = -w_i * iz * iy;
    // Gradient constancy.
    let n1 = ixx * ixx + ixy * ixy + z2;
    let n2 = iyy * iyy + ixy * ixy + z2;
    let kx = ixz + ixx * d.x + ixy * d.y;
    let ky = iyz + ixy * d.x + iyy * d.y;
    let w_g = 0.5 * params.gamma / sqrt(kx * kx / n1 + ky * ky / n2 + params.eps2);
    a11 += w_g * (ixx * ixx / n1 + ixy * ixy / n2);
    a12 += w_g * (ixx * ixy / n1 + ixy * iyy / n2);
    a22 += w_g * (ixy * ixy / n1 + iyy * iyy / n2);
    b1 -= w_g * (ixx * ixz / n1 + ixy * iyz / n2);
    b2 -= w_g * (ixy * ixz / n1 + iyy * iyz / n2);
    // Smoothness, with the edges to the four neighbours inside the frame.
    let own = weight[i];
    let c = flow[i];
    var pull = vec2<f32>(0.0);
    var total = 0.0;
    var left = 0.0;
    var up = 0.0;
    if (x > 0) {
        left = weight[i - 1u];
        pull += left * (flow[i - 1u] - c);
    }
    if (y > 0) {
        up = weight[i - params.width];
        pull += up * (flow[i - params.width] - c);
    }
    total = left + up;
    if (x + 1 < w) {
        pull += own * (flow[i + 1u] - c);
        total += own;
    }
    if (y + 1 < h) {
        pull += own * (flow[i + params.width] - c);
        total += own;
    }
    lhs[i] = vec4<f32>(a11 + total, a12, a22 + total, b1 + pull.x);
    rhs[i] = vec4<f32>(b2 + pull.y, left, up, own);
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
