// Semi-global matching, the CPU shape's matching costs, stored once for every direction to
// read: C(p, d), the Hamming distance between the left census at p and the right census at
// x - d_min - d (the number of census bits, `invalid_cost`, where that pixel does not exist),
// one byte per disparity, MAX_D bytes (a multiple of 16) per pixel of the band: byte d % 4 of
// word d / 4. Disparities from num_d to MAX_D get costs too; the aggregation ignores them.
//
// An invocation owns 16 pixels of a row and walks the disparities 16 at a time, keeping the 31
// right census values they need in registers (every index below is a literal, see `#unroll`):
// each right value is read once per invocation and group instead of once per cost, and each
// pixel's 16 costs are written as one vec4.

struct Params {
    width: u32,
    // First row of the band, its rows.
    y0: u32,
    rows: u32,
    d_min: i32,
    _pad0: u32,
    invalid_cost: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> census_l: array<vec2<u32>>;
@group(0) @binding(2) var<storage, read> census_r: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read_write> costs: array<vec4<u32>>;

const SPAN: u32 = 16u;
const G: u32 = MAX_D / 16u;

fn hamming(a: vec2<u32>, b: vec2<u32>) -> u32 {
    let h = a ^ b;
    return countOneBits(h.x) + countOneBits(h.y);
}

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let x0 = gid.x * SPAN;
    if (x0 >= p.width || gid.y >= p.rows) {
        return;
    }
    let row = (p.y0 + gid.y) * p.width;
    let last = p.width - 1u;
    var cl: array<vec2<u32>, 16>;
#unroll i 16
    cl[{i}] = census_l[row + min(x0 + {i}u, last)];
#end_unroll
    // win[k] is the right census at base + k, base = x0 - d_min - d0 - 15 for the group of
    // disparities d0 .. d0 + 15; pixel x0 + i at disparity d0 + e reads win[i - e + 15].
    var win: array<vec2<u32>, 31>;
    var inside: array<bool, 31>;
    var base = i32(x0) - p.d_min - 15;
#unroll k 15
    inside[{k + 16}] = u32(base + {k + 16}) < p.width;
    win[{k + 16}] = census_r[row + u32(clamp(base + {k + 16}, 0, i32(last)))];
#end_unroll
    let out0 = (gid.y * p.width + x0) * G;
    for (var g = 0u; g < G; g++) {
#unroll k 16
        inside[{k}] = u32(base + {k}) < p.width;
        win[{k}] = census_r[row + u32(clamp(base + {k}, 0, i32(last)))];
#end_unroll
#unroll i 16
        if (x0 + {i}u <= last) {
            var words = vec4<u32>(0u);
#unroll e 16
            words[{e / 4}] |= select(p.invalid_cost, hamming(cl[{i}], win[{i - e + 15}]), inside[{i - e + 15}]) << {e % 4 * 8}u;
#end_unroll
            costs[out0 + {i}u * G + g] = words;
        }
#end_unroll
        // The next group's window starts 16 pixels further left: its upper half is this
        // window's lower half.
#unroll k 15
        inside[{30 - k}] = inside[{14 - k}];
        win[{30 - k}] = win[{14 - k}];
#end_unroll
        base -= 16;
    }
}
