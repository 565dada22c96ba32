// The PCA family's dense matrix product, tiled in workgroup memory:
//   C = scale * op(A - offA) * op(B - offB) + offC
// with op() a transposition or none (the flags), offA / offB subtracted per *stored* column of
// A / B, and offC added per column of C. C is m x n, the inner dimension k; A is stored with
// rows of `lda` values, B with rows of `ldb`. One pass takes the inner indices
// k_begin..k_end (the host splits long products where the driver ends long loops) and adds
// to C unless it is the first. With `upper` only the tiles on or above the diagonal are
// computed (a symmetric product; the host mirrors them). Each workgroup makes one 16 x 16 tile
// of C; every load of A and B is along a stored row, so lanes read consecutive words.

const TILE: u32 = 16u;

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

// tile_a[i][kk] = op(A)(row0 + i, k0 + kk); tile_b[kk][j] = op(B)(k0 + kk, col0 + j); a
// column of padding keeps the transposed stores off one bank.
var<workgroup> tile_a: array<array<f32, 17>, 16>;
var<workgroup> tile_b: array<array<f32, 17>, 16>;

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

@compute @workgroup_size(16, 16)
fn main(
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wid: vec3<u32>,
) {
    let tile_row = wid.y + params.tile_row0;
    if (params.upper == 1u && tile_row > wid.x) {
        return;
    }
    let row0 = tile_row * TILE;
    let col0 = wid.x * TILE;
    let x = lid.x;
    let y = lid.y;
    var acc = 0.0;
    for (var k0 = params.k_begin; k0 < params.k_end; k0 += TILE) {
        if (params.trans_a == 0u) {
            // A stored m x k: lane (x, y) reads A[row0 + y][k0 + x].
            let inside = row0 + y < params.m && k0 + x < params.k_end;
            tile_a[y][x] = load_a(row0 + y, k0 + x, inside);
        } else {
            // A stored k x m: lane (x, y) reads A[k0 + y][row0 + x].
            let inside = row0 + x < params.m && k0 + y < params.k_end;
            tile_a[x][y] = load_a(k0 + y, row0 + x, inside);
        }
        if (params.trans_b == 0u) {
            // B stored k x n: lane (x, y) reads B[k0 + y][col0 + x].
            let inside = col0 + x < params.n && k0 + y < params.k_end;
            tile_b[y][x] = load_b(k0 + y, col0 + x, inside);
        } else {
            // B stored n x k: lane (x, y) reads B[col0 + y][k0 + x].
            let inside = col0 + y < params.n && k0 + x < params.k_end;
            tile_b[x][y] = load_b(col0 + y, k0 + x, inside);
        }
        workgroupBarrier();
        // A tile's 16 terms are summed apart, then added: the rounding grows with the
        // number of sums, not of terms (the covariance's small eigenvalues need it).
        var part = 0.0;
#unroll kk 16
        part = fma(tile_a[y][{kk}], tile_b[{kk}][x], part);
#end_unroll
        acc += part;
        workgroupBarrier();
    }
    let row = row0 + y;
    let col = col0 + x;
    if (row >= params.m || col >= params.n) {
        return;
    }
    let at = row * params.n + col;
    var v = acc * params.scale;
    if (params.first == 1u) {
        if ((params.offsets & 4u) != 0u) {
            v += off_c[col];
        }
    } else {
        v += c[at];
    }
    c[at] = v;
}
