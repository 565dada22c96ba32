// RANSAC for essential matrices, the scores: a workgroup per model (solved on the host by the
// 5-point method) counts the pairs whose squared Sampson distance under E, in coordinates
// through K^-1, is within the threshold (OpenCV's EMEstimatorCallback error; 64 lanes over
// the pairs, one atomic add each). Invalid models score 0.

struct Params {
    models: u32,
    pairs: u32,
    // Workgroups per row of the dispatch (models beyond 65,535 take more rows).
    row_groups: u32,
    // The threshold squared, in normalised units.
    t2: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (first x, y, second x, y), normalised.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
// Three values a model: E row-major, then 0, 0 and 1 where the model is valid.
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
            // E x1 and E^T x2.
            let ea = vec3<f32>(
                a.x * q.x + a.y * q.y + a.z,
                a.w * q.x + b.x * q.y + b.y,
                b.z * q.x + b.w * q.y + c.x,
            );
            let eb = vec2<f32>(
                a.x * q.z + a.w * q.w + b.z,
                a.y * q.z + b.x * q.w + b.w,
            );
            let r = q.z * ea.x + q.w * ea.y + ea.z;
            let d = ea.x * ea.x + ea.y * ea.y + eb.x * eb.x + eb.y * eb.y;
            n += select(0u, 1u, d > 0.0 && r * r <= p.t2 * d);
        }
    }
    atomicAdd(&total, n);
    workgroupBarrier();
    if (lane == 0u) {
        counts[s] = atomicLoad(&total);
    }
}
