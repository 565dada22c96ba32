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

// The data terms of pixel i: (A11, A12, A22, b1) and b2.
fn data_terms(i: u32) -> array<vec4<f32>, 2> {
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
    return array<vec4<f32>, 2>(vec4<f32>(a11, a12, a22, b1), vec4<f32>(b2, 0.0, 0.0, 0.0));
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs), the flow and weight of a pixel carried to the next as its
// left neighbour's, the right neighbour's flow as the next pixel's own. The smoothness terms
// take the edges to the four neighbours inside the frame.
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let y = id.y;
    let x0 = id.x * SEG;
    if (x0 >= w || y >= params.height) {
        return;
    }
    let row = y * w;
    let end = min(x0 + SEG, w);
    var c = flow[row + x0];
    var left_flow = vec2<f32>(0.0);
    var left = 0.0;
    if (x0 > 0u) {
        left_flow = flow[row + x0 - 1u];
        left = weight[row + x0 - 1u];
    }
    for (var x = x0; x < end; x++) {
        let i = row + x;
        let t = data_terms(i);
        let own = weight[i];
        var pull = vec2<f32>(0.0);
        if (x > 0u) {
            pull += left * (left_flow - c);
        }
        var up = 0.0;
        if (y > 0u) {
            up = weight[i - w];
            pull += up * (flow[i - w] - c);
        }
        // 0 at the first column.
        let left_edge = select(0.0, left, x > 0u);
        var total = left_edge + up;
        var right = vec2<f32>(0.0);
        if (x + 1u < w) {
            right = flow[i + 1u];
            pull += own * (right - c);
            total += own;
        }
        if (y + 1u < params.height) {
            pull += own * (flow[i + w] - c);
            total += own;
        }
        let a = t[0];
        lhs[i] = vec4<f32>(a.x + total, a.y, a.z + total, a.w + pull.x);
        rhs[i] = vec4<f32>(t[1].x + pull.y, left_edge, up, own);
        left_flow = c;
        left = own;
        c = right;
    }
}
