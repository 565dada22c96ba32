// Census transform: each pixel becomes a bit string, one bit per neighbour in a
// (2 RX + 1) x (2 RY + 1) window saying whether the neighbour is darker than the centre
// (raster order, the centre skipped), or, centre-symmetric, whether the pixel at +o is darker
// than the pixel at -o for each offset o in the window's first half. Up to 64 bits, packed in
// two u32 words (bit i of the string is bit i % 32 of word i / 32). Neighbours outside the
// image repeat the edge pixel.

struct Params {
    width: u32,
    height: u32,
    rx: i32,
    ry: i32,
    symmetric: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<u32>>;

fn at(x: i32, y: i32) -> f32 {
    let cx = clamp(x, 0, i32(params.width) - 1);
    let cy = clamp(y, 0, i32(params.height) - 1);
    return src[u32(cy) * params.width + u32(cx)];
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let c = at(x, y);
    var bits = vec2<u32>(0u, 0u);
    var n = 0u;
    // Offsets in raster order; the centre-symmetric form stops at the centre.
    for (var dy = -p.ry; dy <= p.ry; dy++) {
        for (var dx = -p.rx; dx <= p.rx; dx++) {
            if (dx == 0 && dy == 0) {
                if (p.symmetric != 0u) {
                    dst[gid.y * p.width + gid.x] = bits;
                    return;
                }
                continue;
            }
            var bit = false;
            if (p.symmetric != 0u) {
                bit = at(x + dx, y + dy) < at(x - dx, y - dy);
            } else {
                bit = at(x + dx, y + dy) < c;
            }
            if (bit) {
                if (n < 32u) {
                    bits.x |= 1u << n;
                } else {
                    bits.y |= 1u << (n - 32u);
                }
            }
            n += 1u;
        }
    }
    dst[gid.y * p.width + gid.x] = bits;
}
