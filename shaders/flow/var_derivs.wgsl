// Variational refinement, once per level: the second derivatives, central differences of the
// first (edge replicated, as OpenCV's): (Iz, Ixx, Ixy, Iyy) with Ixx = Dx(Ix), Ixy = Dy(Ix),
// Iyy = Dy(Iy).
#import var_refine

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (Ix, Iy, Ixz, Iyz) from flow/var_warp.
@group(0) @binding(1) var<storage, read> first: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> iz: array<f32>;
@group(0) @binding(3) var<storage, read_write> second: array<vec4<f32>>;

fn pixel(gid: vec3<u32>) {
    if (gid.x >= params.width || gid.y >= params.height) {
        return;
    }
    let sz = Size(params.width, params.height);
    let x = i32(gid.x);
    let y = i32(gid.y);
    let dx = first[clamped(x + 1, y, sz)].xy - first[clamped(x - 1, y, sz)].xy;
    let dy = first[clamped(x, y + 1, sz)].xy - first[clamped(x, y - 1, sz)].xy;
    let i = gid.y * params.width + gid.x;
    second[i] = vec4<f32>(iz[i], dx.x, dy.x, dy.y);
}

// SEG pixels along a row an invocation (a specialisation: 1 on GPUs, more on CPU adapters,
// where each invocation costs).
@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    for (var k = 0u; k < SEG; k++) {
        pixel(vec3<u32>(id.x * SEG + k, id.y, 0u));
    }
}
