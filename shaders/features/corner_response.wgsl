// Corner response (cv2.cornerMinEigenVal / cv2.cornerHarris, float input): Sobel 3x3
// derivatives scaled by 1 / (4 block) with the reflect-101 border, the structure tensor
// summed over a block x block window (the products' border reflected too, as OpenCV's
// boxFilter), then the smaller eigenvalue (mode 0) or Harris' det - k trace^2 (mode 1).
// Each workgroup also folds its largest response into `max_key` (an order-preserving u32
// key), for the quality threshold of goodFeaturesToTrack.
#import border

struct Params {
    width: u32,
    height: u32,
    // Half the block side (block = 2 r + 1).
    r: i32,
    mode: u32,
    k: f32,
    scale: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;
@group(0) @binding(3) var<storage, read_write> max_key: array<atomic<u32>>;

const TILE: u32 = 16u;
const MAX_R: u32 = 3u;
// Products region: the tile and r on each side; input: one more.
const PS: u32 = TILE + 2u * MAX_R;
const IS: u32 = PS + 2u;

var<workgroup> tile_in: array<f32, IS * IS>;
var<workgroup> tile_xx: array<f32, PS * PS>;
var<workgroup> tile_xy: array<f32, PS * PS>;
var<workgroup> tile_yy: array<f32, PS * PS>;
var<workgroup> group_max: atomic<u32>;

// (i % n, i / n) of a tile loop, through the shared floor_div (no integer division).
fn split(i: u32, n: u32) -> vec2<u32> {
    let q = u32(floor_div(i32(i), i32(n)));
    return vec2<u32>(i - q * n, q);
}

// Floats in an order-preserving u32 (negative values flipped).
fn order_key(v: f32) -> u32 {
    let b = bitcast<u32>(v);
    return select(b | 0x80000000u, ~b, (b & 0x80000000u) != 0u);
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
    let r = p.r;
    let ps = TILE + 2u * u32(r);
    let is = ps + 2u;
    // Image coordinate of products-region position 0 and input-region position 0.
    let px0 = i32(wg.x * TILE) - r;
    let py0 = i32(wg.y * TILE) - r;
    if (li == 0u) {
        atomicStore(&group_max, 0u);
    }
    for (var i = li; i < is * is; i += 256u) {
        let q = split(i, is);
        let x = border_index(px0 - 1 + i32(q.x), w, BORDER_REFLECT101);
        let y = border_index(py0 - 1 + i32(q.y), h, BORDER_REFLECT101);
        tile_in[i] = src[u32(y) * p.width + u32(x)];
    }
    workgroupBarrier();
    // Products at the image pixels of the region (positions outside the image are read
    // through the border below, never computed).
    for (var i = li; i < ps * ps; i += 256u) {
        let q = split(i, ps);
        let qx = q.x;
        let qy = q.y;
        let c = (qy + 1u) * is + qx + 1u;
        let dx = (tile_in[c - is + 1u] + 2.0 * tile_in[c + 1u] + tile_in[c + is + 1u])
            - (tile_in[c - is - 1u] + 2.0 * tile_in[c - 1u] + tile_in[c + is - 1u]);
        let dy = (tile_in[c + is - 1u] + 2.0 * tile_in[c + is] + tile_in[c + is + 1u])
            - (tile_in[c - is - 1u] + 2.0 * tile_in[c - is] + tile_in[c - is + 1u]);
        let sx = dx * p.scale;
        let sy = dy * p.scale;
        tile_xx[i] = sx * sx;
        tile_xy[i] = sx * sy;
        tile_yy[i] = sy * sy;
    }
    workgroupBarrier();
    let x = wg.x * TILE + lid.x;
    let y = wg.y * TILE + lid.y;
    var resp = 0.0;
    let inside = x < p.width && y < p.height;
    if (inside) {
        var sxx = 0.0;
        var sxy = 0.0;
        var syy = 0.0;
        for (var j = -r; j <= r; j++) {
            // The window pixel's image row, reflected, as a row of the region.
            let ry = u32(border_index(i32(y) + j, h, BORDER_REFLECT101) - py0);
            for (var i = -r; i <= r; i++) {
                let rx = u32(border_index(i32(x) + i, w, BORDER_REFLECT101) - px0);
                let q = ry * ps + rx;
                sxx += tile_xx[q];
                sxy += tile_xy[q];
                syy += tile_yy[q];
            }
        }
        if (p.mode == 0u) {
            let a = sxx * 0.5;
            let c = syy * 0.5;
            resp = (a + c) - sqrt((a - c) * (a - c) + sxy * sxy);
        } else {
            let t = sxx + syy;
            resp = sxx * syy - sxy * sxy - p.k * t * t;
        }
        dst[y * p.width + x] = resp;
        atomicMax(&group_max, order_key(resp));
    }
    workgroupBarrier();
    if (li == 0u) {
        atomicMax(&max_key[0], atomicLoad(&group_max));
    }
}
