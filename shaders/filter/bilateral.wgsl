// Bilateral filter as cv2.bilateralFilter: over the disc of pixels within `radius`,
//   w = exp(-r^2 / (2 sigma_space^2)) * exp(-c^2 / (2 sigma_color^2)),
// where c is |dI| (grey) or |dR| + |dG| + |dB| (colour); dst = sum(w I) / sum(w).
#import load_src

struct Params {
    img: ImageParams,
    radius: i32,
    // -1 / (2 sigma^2) for the spatial and the colour term.
    space_coeff: f32,
    color_coeff: f32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(img.dst_row0 + gid.y);
    let r = params.radius;
    let center = load_src(x, y);
    // One test for the whole workgroup's footprint keeps the branch uniform.
    let gx = i32(wg.x * 16u);
    let gy = i32(img.dst_row0 + wg.y * 16u);
    let inside = rect_inside(gx - r, gy - r, gx + 16 + r, gy + 16 + r);
    var sum = Px(0.0);
    var wsum = 0.0;
    for (var j = -r; j <= r; j++) {
        for (var i = -r; i <= r; i++) {
            let d2 = f32(i * i + j * j);
            if (d2 > f32(r * r)) {
                continue;
            }
            var p: Px;
            if (inside) {
                p = load_inside(x + i, y + j);
            } else {
                p = load_src(x + i, y + j);
            }
            let c = px_l1(p - center);
            let w = exp(d2 * params.space_coeff + c * c * params.color_coeff);
            sum += w * p;
            wsum += w;
        }
    }
    px_store(dst_index(img, gid.x, u32(y)), sum / wsum);
}
