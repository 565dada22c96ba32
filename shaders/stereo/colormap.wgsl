// A scalar image to colour through the turbo colour map (Mikhailov 2019, in its published
// polynomial approximation): lo maps to dark blue, hi to dark red; +inf (invalid) and NaN
// are black. Packed RGBA8 (R in the low byte), alpha 255.

struct Params {
    count: u32,
    row_stride: u32,
    lo: f32,
    hi: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<u32>;

#import float_bits

fn turbo(t: f32) -> vec3<f32> {
    let r = 0.13572138 + t * (4.6153926 + t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
    let g = 0.09140261 + t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
    let b = 0.1066733 + t * (12.64194608 + t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
    return clamp(vec3<f32>(r, g, b), vec3<f32>(0.0), vec3<f32>(1.0));
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let v = src[i];
    var rgb = vec3<u32>(0u);
    if (!is_non_finite(v)) {
        let span = max(params.hi - params.lo, 1e-20);
        let c = turbo(clamp((v - params.lo) / span, 0.0, 1.0));
        rgb = vec3<u32>(round(c * 255.0));
    }
    dst[i] = rgb.x | (rgb.y << 8u) | (rgb.z << 16u) | (255u << 24u);
}
