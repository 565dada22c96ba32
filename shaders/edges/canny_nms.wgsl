// Canny, first pass: Sobel derivatives of aperture 2R+1 (replicated border, as cv2.Canny;
// aperture 7 scaled by 1/16 and rounded half to even, as OpenCV does), the gradient
// magnitude (L1 |dx| + |dy| or L2 dx^2 + dy^2, integers as OpenCV computes them for 8-bit
// input), non-maximum suppression along the quantised gradient direction, and the
// double threshold. Magnitudes outside the image count as 0, as in OpenCV.
//
// The input is taken as 8-bit: rounded and saturated to 0..255, as cv2 converts it.
//
// Writes, per pixel: state 0 (not an edge), 1 (candidate: above `low` and a local maximum) or
// 2 (strong: also above `high`); and parent = its own index for candidates, UF_NONE otherwise,
// the start of the union-find forest that the hysteresis passes link.
//
// A workgroup computes a 16x16 block: it stages the block with a halo of R + 1 pixels, takes
// the gradient of the block and a 1-pixel ring, then suppresses.
#import union_find

struct Params {
    width: u32,
    height: u32,
    low: i32,
    high: i32,
    l2: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> state: array<u32>;
@group(0) @binding(3) var<storage, read_write> parent: array<atomic<u32>>;

const TILE: u32 = 16u;
// Gradient block: the tile and a ring of one pixel.
const GS: u32 = TILE + 2u;
// Staged input: the gradient block and R more on each side.
const IS: u32 = GS + 2u * u32(R);

// tan(22.5 deg) in 15-bit fixed point, OpenCV's TG22.
const CANNY_SHIFT: u32 = 15u;
const TG22: i32 = 13573;

var<workgroup> tile_in: array<f32, IS * IS>;
var<workgroup> tile_mag: array<i32, GS * GS>;
var<workgroup> tile_dx: array<i32, GS * GS>;
var<workgroup> tile_dy: array<i32, GS * GS>;

// OpenCV's 1D Sobel kernels (binomial smoothing and its difference), by aperture radius.
fn smooth_tap(i: u32) -> f32 {
    if (R == 1) {
        var k = array<f32, 3>(1.0, 2.0, 1.0);
        return k[i];
    }
    if (R == 2) {
        var k = array<f32, 5>(1.0, 4.0, 6.0, 4.0, 1.0);
        return k[i];
    }
    var k = array<f32, 7>(1.0, 6.0, 15.0, 20.0, 15.0, 6.0, 1.0);
    return k[i];
}

fn diff_tap(i: u32) -> f32 {
    if (R == 1) {
        var k = array<f32, 3>(-1.0, 0.0, 1.0);
        return k[i];
    }
    if (R == 2) {
        var k = array<f32, 5>(-1.0, -2.0, 0.0, 2.0, 1.0);
        return k[i];
    }
    var k = array<f32, 7>(-1.0, -4.0, -5.0, 0.0, 5.0, 4.0, 1.0);
    return k[i];
}

@compute @workgroup_size(16, 16)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(local_invocation_id) lid: vec3<u32>,
) {
    let p = params;
    let w = i32(p.width);
    let h = i32(p.height);
    let ox = i32(wg.x * TILE) - 1 - R;
    let oy = i32(wg.y * TILE) - 1 - R;
    for (var i = li; i < IS * IS; i += 256u) {
        let x = clamp(ox + i32(i % IS), 0, w - 1);
        let y = clamp(oy + i32(i / IS), 0, h - 1);
        tile_in[i] = round(clamp(src[u32(y) * p.width + u32(x)], 0.0, 255.0));
    }
    workgroupBarrier();
    let n = u32(2 * R + 1);
    for (var i = li; i < GS * GS; i += 256u) {
        let gx = i % GS;
        let gy = i / GS;
        let x = ox + R + i32(gx);
        let y = oy + R + i32(gy);
        var mag = 0;
        var ix = 0;
        var iy = 0;
        if (x >= 0 && x < w && y >= 0 && y < h) {
            var sx = 0.0;
            var sy = 0.0;
            for (var j = 0u; j < n; j++) {
                var row_d = 0.0;
                var row_s = 0.0;
                for (var k = 0u; k < n; k++) {
                    let v = tile_in[(gy + j) * IS + gx + k];
                    row_d += diff_tap(k) * v;
                    row_s += smooth_tap(k) * v;
                }
                sx += smooth_tap(j) * row_d;
                sy += diff_tap(j) * row_s;
            }
            // Exact: integer pixels and integer taps stay below 2^24 (7x7: 326400); the
            // 1/16 of aperture 7 is exact too, and round() is half to even as OpenCV's.
            if (R == 3) {
                sx = round(sx * (1.0 / 16.0));
                sy = round(sy * (1.0 / 16.0));
            }
            ix = i32(sx);
            iy = i32(sy);
            if (p.l2 != 0u) {
                mag = ix * ix + iy * iy;
            } else {
                mag = abs(ix) + abs(iy);
            }
        }
        tile_mag[i] = mag;
        tile_dx[i] = ix;
        tile_dy[i] = iy;
    }
    workgroupBarrier();
    let px = wg.x * TILE + lid.x;
    let py = wg.y * TILE + lid.y;
    if (px >= p.width || py >= p.height) {
        return;
    }
    let c = (lid.y + 1u) * GS + lid.x + 1u;
    let m = tile_mag[c];
    var cls = 0u;
    if (m > p.low) {
        let xs = tile_dx[c];
        let ys = tile_dy[c];
        let ax = abs(xs);
        let ay = abs(ys) << CANNY_SHIFT;
        let tg22x = ax * TG22;
        var maximum = false;
        if (ay < tg22x) {
            maximum = m > tile_mag[c - 1u] && m >= tile_mag[c + 1u];
        } else {
            let tg67x = tg22x + (ax << (CANNY_SHIFT + 1u));
            if (ay > tg67x) {
                maximum = m > tile_mag[c - GS] && m >= tile_mag[c + GS];
            } else {
                // Diagonal: along the gradient, whose signs pick the diagonal.
                let s = select(1, -1, (xs ^ ys) < 0);
                maximum = m > tile_mag[u32(i32(c - GS) - s)] && m > tile_mag[u32(i32(c + GS) + s)];
            }
        }
        if (maximum) {
            cls = select(1u, 2u, m > p.high);
        }
    }
    let idx = py * p.width + px;
    state[idx] = cls;
    atomicStore(&parent[idx], select(UF_NONE, idx, cls != 0u));
}
