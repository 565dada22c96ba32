// RANSAC scores, the part the geometry/*_score kernels share: a workgroup per model (three
// RGBA values, the last one's w nonzero where the model is valid) counts the pairs that the
// importing kernel's `inlier(q, a, b, c)` accepts, 64 lanes over the pairs, one atomic add
// each. Invalid models score 0. The kernel's entry point calls `count_inliers`.

struct Params {
    models: u32,
    pairs: u32,
    // Workgroups per row of the dispatch (models beyond 65,535 take more rows).
    row_groups: u32,
    // The threshold squared.
    t2: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (first x, y, second x, y) per pair.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> hyp: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;

var<workgroup> total: atomic<u32>;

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
    if (c.w != 0.0) {
        for (var i = lane; i < p.pairs; i += 64u) {
            n += select(0u, 1u, inlier(pairs[i], a, b, c));
        }
    }
    atomicAdd(&total, n);
    workgroupBarrier();
    if (lane == 0u) {
        counts[s] = atomicLoad(&total);
    }
}
