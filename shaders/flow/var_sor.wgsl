// Variational refinement, one half of a red-black SOR sweep (omega over-relaxation) of the
// systems flow/var_terms assembled: the pixels with (x + y) % 2 == parity, each from its
// four neighbours' increments (the other colour), du first, then dv with the new du.

struct Params {
    width: u32,
    height: u32,
    parity: u32,
    omega: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lhs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> rhs: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> inc: array<vec2<f32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let y = gid.y;
    let x = 2u * gid.x + ((y + params.parity) & 1u);
    if (x >= params.width || y >= params.height) {
        return;
    }
    let i = y * params.width + x;
    let a = lhs[i];
    let b = rhs[i];
    var sigma = vec2<f32>(0.0);
    if (x > 0u) {
        sigma += b.y * inc[i - 1u];
    }
    if (y > 0u) {
        sigma += b.z * inc[i - params.width];
    }
    if (x + 1u < params.width) {
        sigma += b.w * inc[i + 1u];
    }
    if (y + 1u < params.height) {
        sigma += b.w * inc[i + params.width];
    }
    let d = inc[i];
    let du = d.x + params.omega * ((sigma.x + a.w - a.y * d.y) / a.x - d.x);
    let dv = d.y + params.omega * ((sigma.y + b.x - a.y * du) / a.z - d.y);
    inc[i] = vec2<f32>(du, dv);
}
