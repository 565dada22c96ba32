// Geometric warps with cv2.remap's sampling: every output pixel reads the source at a
// position given by an inverse mapping, by nearest (rounded), bilinear or bicubic
// (Keys, a = -0.75, as OpenCV) interpolation, each tap outside the source read through the
// border mode (constant taps take the border value, as OpenCV). Mappings (`mode`):
//   0  affine: (x', y') = M (x, y, 1), M the first two rows of `m`;
//   1  perspective: (X, Y, W) = M (x, y, 1), (x', y') = (X / W, Y / W) (W = 0 reads the border);
//   2  map: (x', y') = map[y][x] (cv2.remap with a two-channel float map);
//   3  camera: the ray (X, Y, W) = M (x, y, 1) (M = (K' R)^-1 for a new camera K' and a
//      rectifying rotation R), projected through the source camera with Brown-Conrady
//      distortion: x = X / W, y = Y / W, r2 = x^2 + y^2,
//      x'' = x (1 + k1 r2 + k2 r2^2 + k3 r2^3) + 2 p1 x y + p2 (r2 + 2 x^2), y'' likewise,
//      (x', y') = (fx x'' + cx, fy y'' + cy): cv2.initUndistortRectifyMap followed by remap.

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    mode: u32,
    // 0 nearest, 1 bilinear, 2 bicubic.
    interp: u32,
    border: u32,
    _pad: u32,
    value: vec4<f32>,
    // Rows of the 3x3 mapping matrix (w unused).
    m0: vec4<f32>,
    m1: vec4<f32>,
    m2: vec4<f32>,
    // Source camera: fx, fy, cx, cy; distortion k1, k2, p1, p2; k3.
    cam: vec4<f32>,
    dist: vec4<f32>,
    dist2: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
// Mode 2's map, one (x, y) per output pixel (other modes bind the source here).
@group(0) @binding(3) var<storage, read> map: array<vec2<f32>>;

#import border
#import cubic

fn tap(x: i32, y: i32) -> Px {
    let p = params;
    let xi = border_index(x, i32(p.src_w), p.border);
    let yi = border_index(y, i32(p.src_h), p.border);
    if (xi < 0 || yi < 0) {
        return px_from_vec4(p.value);
    }
    return px_load(u32(yi) * p.src_w + u32(xi));
}

fn sample(s: vec2<f32>) -> Px {
    let p = params;
    if (p.interp == 0u) {
        let q = floor(s + vec2<f32>(0.5));
        return tap(exact_int(q.x), exact_int(q.y));
    }
    let q = floor(s);
    let t = s - q;
    // |s| < far (below), so the floors convert exactly.
    let x = exact_int(q.x);
    let y = exact_int(q.y);
    if (p.interp == 1u) {
        let top = tap(x, y) * (1.0 - t.x) + tap(x + 1, y) * t.x;
        let bottom = tap(x, y + 1) * (1.0 - t.x) + tap(x + 1, y + 1) * t.x;
        return top * (1.0 - t.y) + bottom * t.y;
    }
    let wx = cubic_weights(t.x);
    let wy = cubic_weights(t.y);
    var acc = Px(0.0);
    for (var j = 0; j < 4; j++) {
        var row = Px(0.0);
        for (var i = 0; i < 4; i++) {
            row += tap(x + i - 1, y + j - 1) * wx[i];
        }
        acc += row * wy[j];
    }
    return acc;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.dst_w || gid.y >= p.dst_h) {
        return;
    }
    let o = gid.y * p.dst_w + gid.x;
    let d = vec3<f32>(f32(gid.x), f32(gid.y), 1.0);
    var s = vec2<f32>(0.0);
    var valid = true;
    switch p.mode {
        case 0u: {
            s = vec2<f32>(dot(p.m0.xyz, d), dot(p.m1.xyz, d));
        }
        case 1u: {
            let w = dot(p.m2.xyz, d);
            valid = w != 0.0;
            s = vec2<f32>(dot(p.m0.xyz, d), dot(p.m1.xyz, d)) / select(1.0, w, valid);
        }
        case 2u: {
            s = map[o];
        }
        default: {
            let w = dot(p.m2.xyz, d);
            valid = w != 0.0;
            let n = vec2<f32>(dot(p.m0.xyz, d), dot(p.m1.xyz, d)) / select(1.0, w, valid);
            let r2 = dot(n, n);
            let radial = 1.0 + r2 * (p.dist.x + r2 * (p.dist.y + r2 * p.dist2.x));
            let xy = n.x * n.y;
            let u = n.x * radial + 2.0 * p.dist.z * xy + p.dist.w * (r2 + 2.0 * n.x * n.x);
            let v = n.y * radial + p.dist.z * (r2 + 2.0 * n.y * n.y) + 2.0 * p.dist.w * xy;
            s = vec2<f32>(p.cam.x * u + p.cam.z, p.cam.y * v + p.cam.w);
        }
    }
    // Positions far outside (or not finite) read the border without overflowing the indices.
    let far = f32(max(p.src_w, p.src_h)) * 4.0 + 16.0;
    if (!valid || !(abs(s.x) < far && abs(s.y) < far)) {
        s = vec2<f32>(-far, -far);
        if (p.border != 0u) {
            s = clamp(s, vec2<f32>(-far), vec2<f32>(far));
        }
    }
    px_store(o, sample(s));
}
