// Census transform, the CPU shape: what `stereo/census` computes (each pixel becomes a bit
// string, one bit per neighbour of a (2 RX + 1) x (2 RY + 1) window comparing it with the
// centre under the noise threshold, `census_bit`, raster order, the centre skipped; or,
// centre-symmetric, the pixel at +o with the pixel at -o for each offset o of the window's
// first half; bit i in bit i % 32 of word i / 32; neighbours outside the image repeat the
// edge pixel).
//
// An invocation owns 4 columns and BH rows and streams the window's rows through registers:
// each source row it needs is read once, 4 + 2 RX pixels, and every comparison indexes the
// window with literals (RX, RY, SYM and BH are specialisations; see `#unroll`).

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    threshold: f32,
    _pad3: u32,
    _pad4: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<u32>>;

#import census_bit

const SPAN: u32 = 4u;
const WX: u32 = 2u * RX + 1u;
const COLS: u32 = SPAN + 2u * RX;

fn load_row(y: i32, x0: i32) -> array<f32, COLS> {
    let row = u32(clamp(y, 0, i32(params.height) - 1)) * params.width;
    let last = i32(params.width) - 1;
    var r: array<f32, COLS>;
#unroll j COLS
    r[{j}] = src[row + u32(clamp(x0 - i32(RX) + {j}, 0, last))];
#end_unroll
    return r;
}

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x0 = gid.x * SPAN;
    let y0 = gid.y * BH;
    if (x0 >= p.width || y0 >= p.height) {
        return;
    }
    var win: array<array<f32, COLS>, 2 * RY + 1>;
#unroll r 2 * RY
    win[{r + 1}] = load_row(i32(y0) - i32(RY) + {r}, i32(x0));
#end_unroll
    let rows = min(BH, p.height - y0);
    for (var t = 0u; t < rows; t++) {
#unroll r 2 * RY
        win[{r}] = win[{r + 1}];
#end_unroll
        win[2u * RY] = load_row(i32(y0 + t + RY), i32(x0));
        let out = (y0 + t) * p.width + x0;
#unroll k SPAN
        if (x0 + {k}u < p.width) {
            var bits = vec2<u32>(0u, 0u);
            let thr = p.threshold;
            // Only the branch of this specialisation is unrolled (the other has no lines).
            if (SYM != 0u) {
                // Offsets i before the centre, RY * WX + RX of them, against their mirror.
#unroll i SYM * (RY * (2 * RX + 1) + RX)
                bits[{i / 32}] |= select(0u, 1u << {i % 32}u, census_bit(win[{i / (2 * RX + 1)}][{i % (2 * RX + 1) + k}], win[{2 * RY - i / (2 * RX + 1)}][{2 * RX - i % (2 * RX + 1) + k}], {i}u, thr));
#end_unroll
            } else {
                let c = win[RY][RX + {k}u];
                // Window index i; bit i, less one past the centre (the centre itself compares
                // false and leaves its neighbour's bit as it is).
#unroll i (1 - SYM) * (2 * RX + 1) * (2 * RY + 1)
                bits[{(i - (i + (2 * RX + 1) * (RY + 1) - RX) / ((2 * RX + 1) * (2 * RY + 1))) / 32}] |= select(0u, 1u << {(i - (i + (2 * RX + 1) * (RY + 1) - RX) / ((2 * RX + 1) * (2 * RY + 1))) % 32}u, census_bit(win[{i / (2 * RX + 1)}][{i % (2 * RX + 1) + k}], c, {i - (i + (2 * RX + 1) * (RY + 1) - RX) / ((2 * RX + 1) * (2 * RY + 1))}u, thr));
#end_unroll
            }
            dst[out + {k}u] = bits;
        }
#end_unroll
    }
}
