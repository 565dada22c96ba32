// RANSAC for fundamental matrices, the scores: a workgroup per model counts the pairs whose
// OpenCV error is within the threshold: both the distance of p2 to the epipolar line F p1
// and that of p1 to F^T p2 at most the threshold (shared/ransac_count). A model is F
// row-major, validity last.
#import ransac_count

fn inlier(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> bool {
    // The line F p1 in the second image, and F^T p2 in the first.
    let lines = epipolar_lines(q, a, b, c);
    let l2 = lines.second;
    let l1 = lines.first;
    let d2 = q.z * l2.x + q.w * l2.y + l2.z;
    let d1 = q.x * l1.x + q.y * l1.y + l1.z;
    let n2 = l2.x * l2.x + l2.y * l2.y;
    let n1 = l1.x * l1.x + l1.y * l1.y;
    return n1 > 0.0 && n2 > 0.0 && d1 * d1 <= params.t2 * n1 && d2 * d2 <= params.t2 * n2;
}

// The larger squared distance of a pair's points to the other's epipolar line (MAGSAC++).
fn error2(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> f32 {
    let lines = epipolar_lines(q, a, b, c);
    let l2 = lines.second;
    let l1 = lines.first;
    let d2 = q.z * l2.x + q.w * l2.y + l2.z;
    let d1 = q.x * l1.x + q.y * l1.y + l1.z;
    let n2 = l2.x * l2.x + l2.y * l2.y;
    let n1 = l1.x * l1.x + l1.y * l1.y;
    if (n1 <= 0.0 || n2 <= 0.0) {
        return FAR;
    }
    return max(d1 * d1 / n1, d2 * d2 / n2);
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    count_inliers(wid, lane);
}
