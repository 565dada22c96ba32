// cv2.pyrDown for CPU adapters: the sums of pyramid/pyr_down (rows first, then the column,
// in the same order, so the same results), with an invocation owning four adjacent outputs
// of BH rows. It maps the 11 source columns they read through the border once, then streams
// the 2 BH + 3 source rows down: each row is filtered horizontally at the four outputs'
// columns into a window of the last five (indexed by constants, so kept in registers), and
// every second row completes an output row. Each source pixel is read about once, against
// 25 times by the one-output-per-invocation kernel that GPUs run.
// Specialisation: BH (the rows of the pass's block, see WholeImage::block).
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
    let ox = 4u * gid.x;
    let oy0 = BH * gid.y;
    if (ox >= p.dst_w || oy0 >= p.dst_h) {
        return;
    }
    let w = i32(p.src_w);
    let h = i32(p.src_h);
    // Source columns 2 ox - 2 .. 2 ox + 8.
    let cx = 2 * i32(ox) - 2;
    var xs: array<u32, 11>;
#unroll i 11
    xs[{i}] = u32(max(border_index(cx + {i}, w, p.border), 0));
#end_unroll
    let cy = 2 * i32(oy0) - 2;
    var ring: array<Px4, 5>;
    for (var r = 0u; r < 2u * BH + 3u; r++) {
        let base = u32(max(border_index(cy + i32(r), h, p.border), 0)) * p.src_w;
        var v: array<Px, 11>;
#unroll i 11
        v[{i}] = px_load(base + xs[{i}]);
#end_unroll
#unroll j 4
        ring[{j}] = ring[{j + 1}];
#end_unroll
        var row = Px4();
#unroll q 4
        row[{q}] = (v[{2 * q}] + v[{2 * q + 4}]) + 4.0 * (v[{2 * q + 1}] + v[{2 * q + 3}])
            + 6.0 * v[{2 * q + 2}];
#end_unroll
        ring[4] = row;
        // Output row oy reads source rows 2 oy - 2 .. 2 oy + 2: complete at r = 2 m + 4.
        if (r < 4u || (r & 1u) != 0u) {
            continue;
        }
        let oy = oy0 + (r - 4u) / 2u;
        if (oy >= p.dst_h) {
            break;
        }
        let out = (ring[0] + ring[4]) + 4.0 * (ring[1] + ring[3]) + 6.0 * ring[2];
        for (var q = 0u; q < 4u; q++) {
            if (ox + q < p.dst_w) {
                px_store(oy * p.dst_w + ox + q, out[q] * (1.0 / 256.0));
            }
        }
    }
}
