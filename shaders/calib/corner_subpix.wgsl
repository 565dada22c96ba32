// cv2.cornerSubPix, an invocation a corner: from the corner's position, each step samples the
// (2 wx + 3) x (2 wy + 3) window around it bilinearly (as getRectSubPix, the image's edge
// replicated), takes central-difference gradients g at the (2 wx + 1) x (2 wy + 1) inner
// pixels, weighted by OpenCV's Gaussian mask (zero in the zero zone), and moves to the point q
// that solves sum(m g g') q = sum(m g g' p): the point every gradient's line passes nearest.
// It stops after max_iter steps, when a step is at most sqrt(eps2), or when the point leaves
// the image; a corner that ends farther than the window from where it started keeps its start.

struct Params {
    width: u32,
    height: u32,
    count: u32,
    max_iter: u32,
    // Half the window (OpenCV's winSize).
    wx: i32,
    wy: i32,
    // Half the zero zone, or -1 for none.
    zx: i32,
    zy: i32,
    eps2: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read_write> corners: array<vec2<f32>>;

fn pixel(x: i32, y: i32) -> f32 {
    let cx = clamp(x, 0, i32(params.width) - 1);
    let cy = clamp(y, 0, i32(params.height) - 1);
    return img[u32(cy) * params.width + u32(cx)];
}

// The window's sample at offset (dx, dy) from the centre, bilinear with getRectSubPix's
// weights (the centre's floor and fraction).
fn sample(base: vec2<i32>, frac: vec2<f32>, dx: i32, dy: i32) -> f32 {
    let x = base.x + dx;
    let y = base.y + dy;
    let a = frac.x;
    let b = frac.y;
    return (1.0 - a) * (1.0 - b) * pixel(x, y) + a * (1.0 - b) * pixel(x + 1, y)
        + (1.0 - a) * b * pixel(x, y + 1) + a * b * pixel(x + 1, y + 1);
}

fn weight(i: i32, j: i32) -> f32 {
    if (abs(i) <= params.zy && abs(j) <= params.zx) {
        return 0.0;
    }
    let y = f32(i) / f32(params.wy);
    let x = f32(j) / f32(params.wx);
    return exp(-y * y) * exp(-x * x);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= params.count) {
        return;
    }
    let start = corners[k];
    var c = start;
    let wx = params.wx;
    let wy = params.wy;
    for (var iter = 0u; iter < params.max_iter; iter++) {
        let fl = floor(c);
        let base = vec2<i32>(fl);
        let frac = c - fl;
        var a = 0.0;
        var b = 0.0;
        var cc = 0.0;
        var bb1 = 0.0;
        var bb2 = 0.0;
        for (var i = -wy; i <= wy; i++) {
            for (var j = -wx; j <= wx; j++) {
                let m = weight(i, j);
                let gx = sample(base, frac, j + 1, i) - sample(base, frac, j - 1, i);
                let gy = sample(base, frac, j, i + 1) - sample(base, frac, j, i - 1);
                let gxx = gx * gx * m;
                let gxy = gx * gy * m;
                let gyy = gy * gy * m;
                a += gxx;
                b += gxy;
                cc += gyy;
                bb1 += gxx * f32(j) + gxy * f32(i);
                bb2 += gxy * f32(j) + gyy * f32(i);
            }
        }
        let det = a * cc - b * b;
        if (abs(det) <= 1e-30) {
            break;
        }
        let s = 1.0 / det;
        let next = vec2<f32>(c.x + cc * s * bb1 - b * s * bb2, c.y - b * s * bb1 + a * s * bb2);
        let d = next - c;
        c = next;
        if (c.x < 0.0 || c.x >= f32(params.width) || c.y < 0.0 || c.y >= f32(params.height)) {
            break;
        }
        if (dot(d, d) <= params.eps2) {
            break;
        }
    }
    if (abs(c.x - start.x) > f32(wx) || abs(c.y - start.y) > f32(wy)) {
        c = start;
    }
    corners[k] = c;
}
