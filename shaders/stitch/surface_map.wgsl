// Stitching on a cylinder or a sphere (OpenCV's CylindricalWarper and SphericalWarper): for
// each canvas pixel, the position in one view that it shows, for stitch's remap. Canvas pixel
// (x, y) is the surface point (u, v) = ((x + u0) / s, (y + v0) / s), s the panorama's scale
// (the views' focal length, pixels per radian); its ray is (sin u, v, cos u) on the cylinder,
// (sin(pi - v) sin u, cos(pi - v), sin(pi - v) cos u) on the sphere. The view's camera turns
// the ray by R (world to camera) and projects it with focal f about the centre (cx, cy).
// Rays behind the camera map far outside the view (transparent after the remap).

struct Params {
    width: u32,
    height: u32,
    // 0: cylinder, 1: sphere.
    surface: u32,
    _pad: u32,
    // R's rows in xyz; w of the first: the scale s; of the second: f; of the third: unused.
    r0: vec4<f32>,
    r1: vec4<f32>,
    r2: vec4<f32>,
    // (u0, v0, cx, cy).
    place: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> map: array<vec2<f32>>;

const PI: f32 = 3.14159265358979;
const OUTSIDE: vec2<f32> = vec2<f32>(-1.0e6, -1.0e6);

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    let s = p.r0.w;
    let f = p.r1.w;
    let u = (f32(gid.x) + p.place.x) / s;
    let v = (f32(gid.y) + p.place.y) / s;
    var ray: vec3<f32>;
    if (p.surface == 0u) {
        ray = vec3<f32>(sin(u), v, cos(u));
    } else {
        let sv = sin(PI - v);
        ray = vec3<f32>(sv * sin(u), cos(PI - v), sv * cos(u));
    }
    let cam = vec3<f32>(dot(p.r0.xyz, ray), dot(p.r1.xyz, ray), dot(p.r2.xyz, ray));
    var q = OUTSIDE;
    if (cam.z > 1e-6) {
        q = vec2<f32>(f * cam.x / cam.z + p.place.z, f * cam.y / cam.z + p.place.w);
    }
    map[gid.y * p.width + gid.x] = q;
}
