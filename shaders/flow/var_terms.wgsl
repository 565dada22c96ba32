// Variational refinement, each fixed-point iteration: every pixel's 2x2 system for the
// increment dW (OpenCV's ComputeDataTerm and smoothness passes, as a gather). The data terms
// are linearised about the current dW with the robust weights of Psi', normalised by the
// gradients plus zeta^2 (which also regularises the diagonal). A pixel's smoothness weight,
// (alpha / 2) Psi' of the squared forward differences of the current flow W + dW (0 past the
// last column and row), as OpenCV's, belongs to its edges to the right and down; each is
// computed where it is needed (the pixel's own and the one above it, the left one carried
// along the row). Writes (A11, A12, A22, b1) and (b2, left edge weight, upper edge weight,
// own weight).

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
// The flow W being refined and the increment dW.
@group(0) @binding(3) var<storage, read> flow: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> inc: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> lhs: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> rhs: array<vec4<f32>>;

// The smoothness weight of a pixel whose W + dW is c, that of its right neighbour `right` and
// of the one below `down` (each difference 0 where the neighbour is outside the frame).
fn smoothness(c: vec2<f32>, right: vec2<f32>, down: vec2<f32>, has_right: bool, has_down: bool) -> f32 {
    var dx = vec2<f32>(0.0);
    if (has_right) {
        dx = right - c;
    }
    var dy = vec2<f32>(0.0);
    if (has_down) {
        dy = down - c;
    }
    return 0.5 * params.alpha / sqrt(dot(dx, dx) + dot(dy, dy) + params.eps2);
}

// The data terms of pixel i with increment d: (A11, A12, A22, b1) and b2.
fn data_terms(i: u32, d: vec2<f32>) -> array<vec4<f32>, 2> {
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
// where each invocation costs): W and dW of the pixel, of the one above it and of the left
// one's weight carried to the next, the right neighbour's as the next pixel's own (and the
// upper right one's as its upper one). The smoothness terms take the edges to the four
// neighbours inside the frame.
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
    let has_up = y > 0u;
    let has_down = y + 1u < params.height;
    var c = flow[row + x0];
    var c_inc = inc[row + x0];
    var up_flow = vec2<f32>(0.0);
    var up_sum = vec2<f32>(0.0);
    if (has_up) {
        up_flow = flow[row + x0 - w];
        up_sum = up_flow + inc[row + x0 - w];
    }
    var left_flow = vec2<f32>(0.0);
    var left = 0.0;
    if (x0 > 0u) {
        let i = row + x0 - 1u;
        left_flow = flow[i];
        var down_left = vec2<f32>(0.0);
        if (has_down) {
            down_left = flow[i + w] + inc[i + w];
        }
        left = smoothness(left_flow + inc[i], c + c_inc, down_left, true, has_down);
    }
    for (var x = x0; x < end; x++) {
        let i = row + x;
        let has_right = x + 1u < w;
        let t = data_terms(i, c_inc);
        let sum = c + c_inc;
        var right = vec2<f32>(0.0);
        var right_inc = vec2<f32>(0.0);
        if (has_right) {
            right = flow[i + 1u];
            right_inc = inc[i + 1u];
        }
        var down = vec2<f32>(0.0);
        var down_sum = vec2<f32>(0.0);
        if (has_down) {
            down = flow[i + w];
            down_sum = down + inc[i + w];
        }
        let own = smoothness(sum, right + right_inc, down_sum, has_right, has_down);
        var pull = vec2<f32>(0.0);
        if (x > 0u) {
            pull += left * (left_flow - c);
        }
        var up = 0.0;
        var up_right_flow = vec2<f32>(0.0);
        var up_right_sum = vec2<f32>(0.0);
        if (has_up) {
            if (has_right) {
                up_right_flow = flow[i + 1u - w];
                up_right_sum = up_right_flow + inc[i + 1u - w];
            }
            up = smoothness(up_sum, up_right_sum, sum, has_right, true);
            pull += up * (up_flow - c);
        }
        // 0 at the first column.
        let left_edge = select(0.0, left, x > 0u);
        var total = left_edge + up;
        if (has_right) {
            pull += own * (right - c);
            total += own;
        }
        if (has_down) {
            pull += own * (down - c);
            total += own;
        }
        let a = t[0];
        lhs[i] = vec4<f32>(a.x + total, a.y, a.z + total, a.w + pull.x);
        rhs[i] = vec4<f32>(t[1].x + pull.y, left_edge, up, own);
        left_flow = c;
        left = own;
        c = right;
        c_inc = right_inc;
        up_flow = up_right_flow;
        up_sum = up_right_sum;
    }
}
