// The PCA family's dense matrix product, tiled in workgroup memory:
//   C = scale * op(A - offA) * op(B - offB) + offC
// with op() a transposition or none (the flags), offA / offB subtracted per *stored* column of
// A / B, and offC added per column of C. C is m x n, the inner dimension k; A is stored with
// rows of `lda` values, B with rows of `ldb`. One pass takes the inner indices
// k_begin..k_end (the host splits long products where the driver ends long loops) and adds
// to C unless it is the first. With `upper` only the blocks on or above the diagonal are
// computed (a symmetric product; the host mirrors them).

// The inner dimension a step takes, and the side of a workgroup's block of C.
const TILE: u32 = 16u;
const BLOCK: u32 = 64u;

struct Params {
    m: u32,
    n: u32,
    trans_a: u32,
    trans_b: u32,
    lda: u32,
    ldb: u32,
    k_begin: u32,
    k_end: u32,
    // 1: this pass writes C (and adds offC); 0: it adds to C.
    first: u32,
    upper: u32,
    // bit 0: subtract offA, bit 1: subtract offB, bit 2: add offC.
    offsets: u32,
    // The first tile row of this dispatch (dispatches are split where rows are many).
    tile_row0: u32,
    scale: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> a: array<f32>;
@group(0) @binding(2) var<storage, read> b: array<f32>;
@group(0) @binding(3) var<storage, read> off_a: array<f32>;
@group(0) @binding(4) var<storage, read> off_b: array<f32>;
@group(0) @binding(5) var<storage, read> off_c: array<f32>;
@group(0) @binding(6) var<storage, read_write> c: array<f32>;

// tile_a[kk][i] = op(A)(row0 + i, k0 + kk), tile_b[kk][j] = op(B)(k0 + kk, col0 + j): a
// 64 x 16 slice of each operand a step.
var<workgroup> tile_a: array<array<f32, 64>, 16>;
var<workgroup> tile_b: array<array<f32, 64>, 16>;

// A stored element, offA subtracted, or 0 outside A.
fn load_a(stored_row: u32, stored_col: u32, inside: bool) -> f32 {
    if (!inside) {
        return 0.0;
    }
    var v = a[stored_row * params.lda + stored_col];
    if ((params.offsets & 1u) != 0u) {
        v -= off_a[stored_col];
    }
    return v;
}

fn load_b(stored_row: u32, stored_col: u32, inside: bool) -> f32 {
    if (!inside) {
        return 0.0;
    }
    var v = b[stored_row * params.ldb + stored_col];
    if ((params.offsets & 2u) != 0u) {
        v -= off_b[stored_col];
    }
    return v;
}

// Each workgroup makes a 64 x 64 block of C, each invocation 4 x 4 of it (rows
// row0 + y + 16 i, columns col0 + x + 16 j): 8 loads from workgroup memory a step of k for 16
// multiply-adds. The 256 invocations load each 64 x 16 slice 4 words apiece, along stored rows.
@compute @workgroup_size(16, 16)
fn main(
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wid: vec3<u32>,
) {
    let tile_row = wid.y + params.tile_row0;
    if (params.upper == 1u && tile_row > wid.x) {
        return;
    }
    let row0 = tile_row * BLOCK;
    let col0 = wid.x * BLOCK;
    let x = lid.x;
    let y = lid.y;
    let lane = y * 16u + x;
    var acc: array<f32, 16>;
    for (var k0 = params.k_begin; k0 < params.k_end; k0 += TILE) {
#unroll e 4
        {
            let idx = lane + {e * 256}u;
            if (params.trans_a == 0u) {
                // A stored m x k: 16 consecutive k of a row.
                let mm = idx / 16u;
                let kk = idx % 16u;
                tile_a[kk][mm] = load_a(row0 + mm, k0 + kk, row0 + mm < params.m && k0 + kk < params.k_end);
            } else {
                // A stored k x m: 64 consecutive m of a row.
                let kk = idx / 64u;
                let mm = idx % 64u;
                tile_a[kk][mm] = load_a(k0 + kk, row0 + mm, row0 + mm < params.m && k0 + kk < params.k_end);
            }
            if (params.trans_b == 0u) {
                // B stored k x n.
                let kk = idx / 64u;
                let nn = idx % 64u;
                tile_b[kk][nn] = load_b(k0 + kk, col0 + nn, col0 + nn < params.n && k0 + kk < params.k_end);
            } else {
                // B stored n x k.
                let nn = idx / 16u;
                let kk = idx % 16u;
                tile_b[kk][nn] = load_b(col0 + nn, k0 + kk, col0 + nn < params.n && k0 + kk < params.k_end);
            }
        }
#end_unroll
        workgroupBarrier();
        // A step's 16 terms are summed apart, then added: the rounding grows with the number
        // of steps, not of terms (the covariance's small eigenvalues need it).
        var part: array<f32, 16>;
        for (var kk = 0u; kk < TILE; kk++) {
#unroll i 4
            let a{i} = tile_a[kk][y + {i * 16}u];
#end_unroll
#unroll j 4
            let b{j} = tile_b[kk][x + {j * 16}u];
#end_unroll
#unroll i 4
#unroll j 4
            part[{i * 4 + j}] = fma(a{i}, b{j}, part[{i * 4 + j}]);
#end_unroll
#end_unroll
        }
#unroll q 16
        acc[{q}] += part[{q}];
#end_unroll
        workgroupBarrier();
    }
#unroll i 4
#unroll j 4
    {
        let row = row0 + y + {i * 16}u;
        let col = col0 + x + {j * 16}u;
        if (row < params.m && col < params.n) {
            let at = row * params.n + col;
            var v = acc[{i * 4 + j}] * params.scale;
            if (params.first == 1u) {
                if ((params.offsets & 4u) != 0u) {
                    v += off_c[col];
                }
            } else {
                v += c[at];
            }
            c[at] = v;
        }
    }
#end_unroll
#end_unroll
}
