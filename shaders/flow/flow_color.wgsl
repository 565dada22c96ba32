// The Middlebury colour coding of a flow field on the GPU (flow::flow_to_color's twin): hue by
// direction on the 55-colour wheel (ramps red-yellow 15, yellow-green 6, green-cyan 4,
// cyan-blue 11, blue-magenta 13, magenta-red 6), saturation by length over `max_radius`,
// longer vectors dimmed to 3/4, non-finite ones black. Output RGBA on the 0..255 scale,
// rounded as the host version rounds.
#import float_bits

struct Params {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    max_radius: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> flow: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

// Colour k (0..54) of the wheel.
fn wheel(k: u32) -> vec3<f32> {
    if (k < 15u) {
        return vec3<f32>(255.0, 255.0 * f32(k) / 15.0, 0.0);
    }
    if (k < 21u) {
        return vec3<f32>(255.0 - 255.0 * f32(k - 15u) / 6.0, 255.0, 0.0);
    }
    if (k < 25u) {
        return vec3<f32>(0.0, 255.0, 255.0 * f32(k - 21u) / 4.0);
    }
    if (k < 36u) {
        return vec3<f32>(0.0, 255.0 - 255.0 * f32(k - 25u) / 11.0, 255.0);
    }
    if (k < 49u) {
        return vec3<f32>(255.0 * f32(k - 36u) / 13.0, 0.0, 255.0);
    }
    return vec3<f32>(255.0, 0.0, 255.0 - 255.0 * f32(k - 49u) / 6.0);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * 65535u * 256u;
    if (i >= params.count) {
        return;
    }
    let f = flow[i].xy;
    if (is_non_finite(f.x) || is_non_finite(f.y)) {
        dst[i] = vec4<f32>(0.0, 0.0, 0.0, 255.0);
        return;
    }
    let uv = f / params.max_radius;
    let rad = length(uv);
    let a = atan2(-uv.y, -uv.x) / 3.14159265358979;
    let fk = (a + 1.0) / 2.0 * 54.0;
    let k0 = u32(floor(fk)) % 55u;
    let k1 = (k0 + 1u) % 55u;
    let t = fk - floor(fk);
    var col = ((1.0 - t) * wheel(k0) + t * wheel(k1)) / 255.0;
    if (rad <= 1.0) {
        col = 1.0 - rad * (1.0 - col);
    } else {
        col = col * 0.75;
    }
    dst[i] = vec4<f32>(clamp(round(255.0 * col), vec3<f32>(0.0), vec3<f32>(255.0)), 255.0);
}
