// The magnitude of one spectrum with the phase of another: dst = |mag| * phase / |phase|
// (where the phase spectrum is zero its phase is taken as zero).

struct Params {
    count: u32,
    row_stride: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> phase: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> mag: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec2<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let p = phase[i];
    let r = length(p);
    let m = length(mag[i]);
    dst[i] = select(vec2<f32>(m, 0.0), p * (m / r), r > 0.0);
}
