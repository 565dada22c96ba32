// Census transform: each pixel becomes a bit string, one bit per neighbour in a
// (2 RX + 1) x (2 RY + 1) window comparing the neighbour with the centre (raster order, the
// centre skipped), or, centre-symmetric, the pixel at +o with the pixel at -o for each offset o
// in the window's first half, under the noise threshold (`census_bit`). Up to 64 bits, packed in
// two u32 words (bit i of the string is bit i % 32 of word i / 32). Neighbours outside the
// image repeat the edge pixel.
//
// A 16x16 workgroup first stages its tile and the window's halo in workgroup memory (edge
// pixels repeated), so that each source pixel is read from the image once per tile rather than
// once per window it falls in. Every window of at most 129 pixels (the symmetric census's
// largest) fits: the tile is at most 16 x 144 = 2,304 values.

struct Params {
    width: u32,
    height: u32,
    rx: i32,
    ry: i32,
    symmetric: u32,
    threshold: f32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec2<u32>>;

#import census_bit

const TILE: u32 = 16u;
var<workgroup> tile: array<f32, 2304>;

@compute @workgroup_size(16, 16)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wid: vec3<u32>,
) {
    let p = params;
    let tw = TILE + 2u * u32(p.rx);
    let th = TILE + 2u * u32(p.ry);
    // The tile's top-left source pixel; rows and columns clamp to the image.
    let ox = i32(wid.x * TILE) - p.rx;
    let oy = i32(wid.y * TILE) - p.ry;
    let w1 = i32(p.width) - 1;
    let h1 = i32(p.height) - 1;
    // Row by row: each row of the tile is loaded by the 256 invocations in turn.
    let flat = lid.y * TILE + lid.x;
    for (var ty = 0u; ty < th; ty++) {
        let row = u32(clamp(oy + i32(ty), 0, h1)) * p.width;
        for (var tx = flat; tx < tw; tx += TILE * TILE) {
            tile[ty * tw + tx] = src[row + u32(clamp(ox + i32(tx), 0, w1))];
        }
    }
    workgroupBarrier();
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    // The centre in tile coordinates.
    let cx = i32(lid.x) + p.rx;
    let cy = i32(lid.y) + p.ry;
    let itw = i32(tw);
    let c = tile[cy * itw + cx];
    var bits = vec2<u32>(0u, 0u);
    var n = 0u;
    // Offsets in raster order; the centre-symmetric form stops at the centre.
    for (var dy = -p.ry; dy <= p.ry; dy++) {
        let above = (cy + dy) * itw + cx;
        let below = (cy - dy) * itw + cx;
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
                bit = census_bit(tile[above + dx], tile[below - dx], n, p.threshold);
            } else {
                bit = census_bit(tile[above + dx], c, n, p.threshold);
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
