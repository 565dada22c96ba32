// RANSAC scores, the part the geometry/*_score kernels share: a workgroup per model (three
// RGBA values, the last one's w nonzero where the model is valid) counts the pairs that the
// importing kernel's `inlier(q, a, b, c)` accepts, 64 lanes over the pairs, one atomic add
// each. Invalid models score 0. With MAGSAC++ (`max2` > 0) it also sums the pairs' losses at
// the kernel's squared error `error2(q, a, b, c)`, read from the loss table with linear
// interpolation (1 beyond `max2`; invalid models cost one per pair), a workgroup reduction.
// The kernel's entry point calls `count_inliers`.

struct Params {
    models: u32,
    pairs: u32,
    // Workgroups per row of the dispatch (models beyond 65,535 take more rows).
    row_groups: u32,
    // The threshold squared.
    t2: f32,
    // MAGSAC++'s largest threshold squared (0: no losses), and the table's intervals.
    max2: f32,
    table_n: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (first x, y, second x, y) per pair.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> hyp: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;
// MAGSAC++'s loss at table_n + 1 squared errors from 0 to max2, and each model's summed loss.
@group(0) @binding(4) var<storage, read> loss_table: array<f32>;
@group(0) @binding(5) var<storage, read_write> costs: array<f32>;

var<workgroup> total: atomic<u32>;
var<workgroup> partial: array<f32, 64>;

// A squared error for "no error" (a degenerate line or projection): beyond any threshold.
const FAR: f32 = 3.0e38;

fn loss(e2: f32) -> f32 {
    let p = params;
    if (!(e2 < p.max2)) {
        return 1.0;
    }
    let x = max(e2, 0.0) / p.max2 * f32(p.table_n);
    let i = min(u32(x), p.table_n - 1u);
    let f = x - f32(i);
    return loss_table[i] + (loss_table[i + 1u] - loss_table[i]) * f;
}

// For the epipolar models (F, E: row-major a.xyzw b.xyzw c.x): the line M p1 in the second
// view and M^T p2 in the first, of pair q = (p1, p2).
struct EpipolarLines {
    second: vec3<f32>,
    first: vec3<f32>,
}

fn epipolar_lines(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> EpipolarLines {
    return EpipolarLines(
        vec3<f32>(
            a.x * q.x + a.y * q.y + a.z,
            a.w * q.x + b.x * q.y + b.y,
            b.z * q.x + b.w * q.y + c.x,
        ),
        vec3<f32>(
            a.x * q.z + a.w * q.w + b.z,
            a.y * q.z + b.x * q.w + b.w,
            a.z * q.z + b.y * q.w + c.x,
        ),
    );
}

fn count_inliers(wid: vec3<u32>, lane: u32) {
    let p = params;
    let s = wid.y * p.row_groups + wid.x;
    if (s >= p.models) {
        return;
    }
    if (lane == 0u) {
        atomicStore(&total, 0u);
    }
    workgroupBarrier();
    let a = hyp[3u * s];
    let b = hyp[3u * s + 1u];
    let c = hyp[3u * s + 2u];
    var n = 0u;
    var cost = 0.0;
    let magsac = p.max2 > 0.0;
    if (c.w != 0.0) {
        for (var i = lane; i < p.pairs; i += 64u) {
            let q = pairs[i];
            n += select(0u, 1u, inlier(q, a, b, c));
            if (magsac) {
                cost += loss(error2(q, a, b, c));
            }
        }
    } else {
        cost = f32((p.pairs + 63u - lane) / 64u);
    }
    atomicAdd(&total, n);
    // The losses' reduction only with MAGSAC++ (a uniform branch: max2 is a parameter).
    if (magsac) {
        partial[lane] = cost;
        workgroupBarrier();
        for (var half = 32u; half > 0u; half /= 2u) {
            if (lane < half) {
                partial[lane] += partial[lane + half];
            }
            workgroupBarrier();
        }
    } else {
        workgroupBarrier();
    }
    if (lane == 0u) {
        counts[s] = atomicLoad(&total);
        costs[s] = select(0.0, partial[0], magsac);
    }
}
