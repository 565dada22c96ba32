// RANSAC for homographies, the scores: a workgroup per hypothesis counts the pairs whose
// reprojection error |H src - dst| is within the threshold (64 lanes over the pairs, one
// atomic add each), as cv2.findHomography's RANSAC scores. Invalid hypotheses score 0.

struct Params {
    samples: u32,
    pairs: u32,
    // Workgroups per row of the dispatch (samples beyond 65,535 take more rows).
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
    if (s >= p.samples) {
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
            let w = b.z * q.x + b.w * q.y + c.x;
            if (w != 0.0) {
                let x = (a.x * q.x + a.y * q.y + a.z) / w - q.z;
                let y = (a.w * q.x + b.x * q.y + b.y) / w - q.w;
                n += select(0u, 1u, x * x + y * y <= p.t2);
            }
        }
    }
    atomicAdd(&total, n);
    workgroupBarrier();
    if (lane == 0u) {
        counts[s] = atomicLoad(&total);
    }
}
