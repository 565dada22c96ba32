// Stitching's normalisation of premultiplied sums (stitch/accumulate). Mode 0 divides by the
// summed weight, all four channels: a feathered average, or one multi-band level. Mode 1
// (`cover`) ends a blend: the colour divided by its alpha (the views' coverage) and clamped to
// 0..255, alpha 255 where `acc_w` (some view's weight) is positive, and transparent black
// where no view reaches.

struct Params {
    count: u32,
    cover: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> acc: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> acc_w: array<f32>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * 256u;
    if (i >= params.count) {
        return;
    }
    let w = acc_w[i];
    if (!(w > 0.0)) {
        dst[i] = vec4<f32>(0.0);
        return;
    }
    let v = acc[i];
    if (params.cover == 0u) {
        dst[i] = v / w;
        return;
    }
    if (!(v.a > 1e-3)) {
        dst[i] = vec4<f32>(0.0);
        return;
    }
    dst[i] = vec4<f32>(clamp(v.rgb * (255.0 / v.a), vec3<f32>(0.0), vec3<f32>(255.0)), 255.0);
}
