// cv2.pyrDown: the 5x5 binomial filter (1 4 6 4 1)^2 / 256, then every other pixel:
// dst(x, y) = sum k(i) k(j) src(2x + i - 2, 2y + j - 2) / 256, the source extended by the
// border mode (reflect-101 as OpenCV's default). Rows first, then the column, as OpenCV sums.
#import border

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    border: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.dst_w || gid.y >= p.dst_h) {
        return;
    }
    let w = i32(p.src_w);
    let h = i32(p.src_h);
    let cx = 2 * i32(gid.x);
    let cy = 2 * i32(gid.y);
    var xs: array<u32, 5>;
    for (var i = 0; i < 5; i++) {
        xs[i] = u32(max(border_index(cx + i - 2, w, p.border), 0));
    }
    var rows: array<Px, 5>;
    for (var j = 0; j < 5; j++) {
        let base = u32(max(border_index(cy + j - 2, h, p.border), 0)) * p.src_w;
        let r0 = px_load(base + xs[0]);
        let r1 = px_load(base + xs[1]);
        let r2 = px_load(base + xs[2]);
        let r3 = px_load(base + xs[3]);
        let r4 = px_load(base + xs[4]);
        rows[j] = (r0 + r4) + 4.0 * (r1 + r3) + 6.0 * r2;
    }
    let v = (rows[0] + rows[4]) + 4.0 * (rows[1] + rows[3]) + 6.0 * rows[2];
    px_store(gid.y * p.dst_w + gid.x, v * (1.0 / 256.0));
}
