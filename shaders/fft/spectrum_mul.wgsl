// Pointwise product of two spectra of the same size: a * b, or a * conj(b) (correlation).

struct Params {
    count: u32,
    conjugate: u32,
    row_stride: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> a: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> b: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec2<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let x = a[i];
    var y = b[i];
    if (params.conjugate != 0u) {
        y.y = -y.y;
    }
    dst[i] = vec2<f32>(x.x * y.x - x.y * y.y, x.x * y.y + x.y * y.x);
}
