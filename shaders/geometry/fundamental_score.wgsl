// RANSAC for fundamental matrices, the scores: a workgroup per model counts the pairs whose
// OpenCV error is within the threshold: both the distance of p2 to the epipolar line F p1
// and that of p1 to F^T p2 at most the threshold (shared/ransac_count). A model is F
// row-major, validity last.
#import ransac_count

// A pair's squared distances to the epipolar lines, as fractions: p2 to F p1 (d2^2 / n2) and
// p1 to F^T p2 (d1^2 / n1).
struct Distances {
    d1: f32,
    n1: f32,
    d2: f32,
    n2: f32,
}

fn distances(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> Distances {
    // The line F p1 in the second image, and F^T p2 in the first.
    let lines = epipolar_lines(q, a, b, c);
    let l2 = lines.second;
    let l1 = lines.first;
    let d2 = q.z * l2.x + q.w * l2.y + l2.z;
    let d1 = q.x * l1.x + q.y * l1.y + l1.z;
    return Distances(d1 * d1, l1.x * l1.x + l1.y * l1.y, d2 * d2, l2.x * l2.x + l2.y * l2.y);
}

fn inlier(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> bool {
    let d = distances(q, a, b, c);
    return d.n1 > 0.0 && d.n2 > 0.0 && d.d1 <= params.t2 * d.n1 && d.d2 <= params.t2 * d.n2;
}

// The larger squared distance (MAGSAC++).
fn error2(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> f32 {
    let d = distances(q, a, b, c);
    if (d.n1 <= 0.0 || d.n2 <= 0.0) {
        return FAR;
    }
    return max(d.d1 / d.n1, d.d2 / d.n2);
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    count_inliers(wid, lane);
}
