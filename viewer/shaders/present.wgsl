// The viewer's display pass: a gpucv image (grey f32, RGBA f32 or packed RGBA8) into the
// Rgba8Unorm storage texture that egui draws, value * scale + offset on the 0..255 scale,
// saturated. Non-finite grey values (invalid disparities) are drawn black.

struct Params {
    width: u32,
    height: u32,
    // 0 grey f32, 1 RGBA f32, 2 RGBA8 packed in a u32 (R in the low byte).
    mode: u32,
    _pad: u32,
    scale: f32,
    offset: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var dst: texture_storage_2d<rgba8unorm, write>;

fn finite(v: f32) -> bool {
    let bits = bitcast<u32>(v) & 0x7f800000u;
    return bits != 0x7f800000u;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    let i = gid.y * p.width + gid.x;
    var c = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    switch p.mode {
        case 0u: {
            let v = src[i];
            if (finite(v)) {
                let g = clamp((v * p.scale + p.offset) / 255.0, 0.0, 1.0);
                c = vec4<f32>(g, g, g, 1.0);
            }
        }
        case 1u: {
            let v = vec3<f32>(src[4u * i], src[4u * i + 1u], src[4u * i + 2u]);
            c = vec4<f32>(clamp((v * p.scale + p.offset) / 255.0, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
        }
        default: {
            c = vec4<f32>(unpack4x8unorm(bitcast<u32>(src[i])).rgb, 1.0);
        }
    }
    textureStore(dst, vec2<i32>(i32(gid.x), i32(gid.y)), c);
}
