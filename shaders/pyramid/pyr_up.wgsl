// cv2.pyrUp: upsampling by two with the binomial filter times four. Along each axis an even
// output 2i is (s[i-1] + 6 s[i] + s[i+1]) / 8 and an odd one 2i+1 is (4 s[i] + 4 s[i+1]) / 8.
// Like OpenCV, a source index s outside [0, n) reads reflect-101 of 2s on an axis of 2n,
// halved: s = -1 reads 1, s = n reads n - 1.
// Modes fuse the Laplacian pyramid's arithmetic into the same pass: 0 writes the upsampled
// level, 1 writes base - up (a Laplacian level), 2 writes base + up (collapsing one level).

struct Params {
    src_w: u32,
    src_h: u32,
    dst_w: u32,
    dst_h: u32,
    mode: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
// The level the result is added to or subtracted from, dst's size (mode 0 binds src here).
@group(0) @binding(3) var<storage, read> base: array<vec4<f32>>;

fn base_load(i: u32) -> Px {
    if (PX_CHANNELS == 1u) {
        return px_from_vec4(vec4<f32>(base[i >> 2u][i & 3u]));
    }
    return px_from_vec4(base[i]);
}

fn up_index(s: i32, n: i32) -> u32 {
    if (s < 0) {
        return u32(min(-s, n - 1));
    }
    if (s >= n) {
        return u32(n - 1);
    }
    return u32(s);
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.dst_w || gid.y >= p.dst_h) {
        return;
    }
    let w = i32(p.src_w);
    let h = i32(p.src_h);
    let ix = i32(gid.x >> 1u);
    let iy = i32(gid.y >> 1u);
    let odd_x = (gid.x & 1u) == 1u;
    let odd_y = (gid.y & 1u) == 1u;
    // Taps at source offsets -1, 0, +1 along each axis.
    let wx = select(vec3<f32>(1.0, 6.0, 1.0), vec3<f32>(0.0, 4.0, 4.0), odd_x);
    let wy = select(vec3<f32>(1.0, 6.0, 1.0), vec3<f32>(0.0, 4.0, 4.0), odd_y);
    let x0 = up_index(ix - 1, w);
    let x1 = up_index(ix, w);
    let x2 = up_index(ix + 1, w);
    var acc = Px(0.0);
    for (var j = 0; j < 3; j++) {
        let row = up_index(iy + j - 1, h) * p.src_w;
        let r = wx.x * px_load(row + x0) + wx.y * px_load(row + x1) + wx.z * px_load(row + x2);
        acc += wy[j] * r;
    }
    let i = gid.y * p.dst_w + gid.x;
    let up = acc * (1.0 / 64.0);
    switch p.mode {
        case 1u: {
            px_store(i, base_load(i) - up);
        }
        case 2u: {
            px_store(i, base_load(i) + up);
        }
        default: {
            px_store(i, up);
        }
    }
}
