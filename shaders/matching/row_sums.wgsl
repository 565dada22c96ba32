// Window statistics for template matching, step 1: for each row segment of the template's
// width starting at (x, y), the sums of (v - c) and (v - c)^2 with c = img(x, y), the
// segment's first pixel. Shifting each segment by one of its own values keeps the sums on
// the scale of the local variation, so that f32 keeps the variance of flat windows (OpenCV
// uses f64 integral images for the same reason).

struct Params {
    img_w: u32,
    img_h: u32,
    out_w: u32,
    t_w: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<f32>>;

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.out_w || gid.y >= p.img_h) {
        return;
    }
    let base = gid.y * p.img_w + gid.x;
    let c = img[base];
    var s1 = 0.0;
    var s2 = 0.0;
    for (var i = 1u; i < p.t_w; i++) {
        let d = img[base + i] - c;
        s1 += d;
        s2 += d * d;
    }
    dst[gid.y * p.out_w + gid.x] = vec2<f32>(s1, s2);
}
