// SIFT's difference of Gaussians: dst = upper - lower for two successive Gaussian images of
// one octave, as cv2.SIFT's buildDoGPyramid (`subtract(g[i+1], g[i])`), four pixels an
// invocation.

struct Params {
    quads: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lower: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> upper: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * 256u;
    if (i >= params.quads) {
        return;
    }
    dst[i] = upper[i] - lower[i];
}
