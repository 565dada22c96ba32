// Gaussian frequency-domain filters on half spectra (rfft2 layout: `height` rows of
// `width / 2 + 1` frequencies of a `width` x `height` image):
//
//   dst = mask_a * a + mask_b * b
//
// where each mask is one of: off (0), all-pass (1), Gaussian low-pass, or high-pass
// (1 - low-pass). The low-pass is the transfer function of a Gaussian of standard deviation
// sigma pixels, exp(-2 pi^2 sigma^2 (fx^2 + fy^2)) with fx, fy in cycles per pixel: filtering
// with it is a circular Gaussian blur. A hybrid image is a low-passed `a` plus a high-passed `b`.

const MASK_OFF: u32 = 0u;
const MASK_ALL: u32 = 1u;
const MASK_LOW: u32 = 2u;
const MASK_HIGH: u32 = 3u;

struct Params {
    width: u32,
    height: u32,
    half: u32,
    mode_a: u32,
    mode_b: u32,
    sigma_a: f32,
    sigma_b: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> a: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> b: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec2<f32>>;

const TWO_PI_SQ: f32 = 19.739208802178716;

fn mask(mode: u32, sigma: f32, f2: f32) -> f32 {
    switch mode {
        case MASK_ALL: {
            return 1.0;
        }
        case MASK_LOW: {
            return exp(-TWO_PI_SQ * sigma * sigma * f2);
        }
        case MASK_HIGH: {
            return 1.0 - exp(-TWO_PI_SQ * sigma * sigma * f2);
        }
        default: {
            return 0.0;
        }
    }
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.half || gid.y >= p.height) {
        return;
    }
    // Signed frequencies in cycles per pixel.
    let fx = f32(gid.x) / f32(p.width);
    let vy = select(i32(gid.y), i32(gid.y) - i32(p.height), gid.y > p.height / 2u);
    let fy = f32(vy) / f32(p.height);
    let f2 = fx * fx + fy * fy;
    let i = gid.y * p.half + gid.x;
    var v = vec2<f32>(0.0);
    if (p.mode_a != MASK_OFF) {
        v += mask(p.mode_a, p.sigma_a, f2) * a[i];
    }
    if (p.mode_b != MASK_OFF) {
        v += mask(p.mode_b, p.sigma_b, f2) * b[i];
    }
    dst[i] = v;
}
