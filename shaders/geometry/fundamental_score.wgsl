// RANSAC for fundamental matrices, the scores: a workgroup per model counts the pairs whose
// OpenCV error is within the threshold: both the distance of p2 to the epipolar line F p1
// and that of p1 to F^T p2 at most the threshold (64 lanes over the pairs, one atomic add
// each). Invalid models score 0.

struct Params {
    models: u32,
    pairs: u32,
    // Workgroups per row of the dispatch (models beyond 65,535 take more rows).
    row_groups: u32,
    // The threshold squared.
    t2: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> hyp: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;

var<workgroup> total: atomic<u32>;

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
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
            let q = pairs[i];
            // The line F p1 in the second image, and F^T p2 in the first.
            let l2 = vec3<f32>(
                a.x * q.x + a.y * q.y + a.z,
                a.w * q.x + b.x * q.y + b.y,
                b.z * q.x + b.w * q.y + c.x,
            );
            let l1 = vec3<f32>(
                a.x * q.z + a.w * q.w + b.z,
                a.y * q.z + b.x * q.w + b.w,
                a.z * q.z + b.y * q.w + c.x,
            );
            let d2 = q.z * l2.x + q.w * l2.y + l2.z;
            let d1 = q.x * l1.x + q.y * l1.y + l1.z;
            let n2 = l2.x * l2.x + l2.y * l2.y;
            let n1 = l1.x * l1.x + l1.y * l1.y;
            let inside = n1 > 0.0 && n2 > 0.0 && d1 * d1 <= p.t2 * n1 && d2 * d2 <= p.t2 * n2;
            n += select(0u, 1u, inside);
        }
    }
    atomicAdd(&total, n);
    workgroupBarrier();
    if (lane == 0u) {
        counts[s] = atomicLoad(&total);
    }
}
