// RANSAC for homographies, the scores: a workgroup per hypothesis counts the pairs whose
// reprojection error |H src - dst| is within the threshold, as cv2.findHomography's RANSAC
// scores (shared/ransac_count). A hypothesis is H row-major (h22 = 1), validity last.
#import ransac_count

// The reprojection error's squared length, or FAR where H maps the point to infinity.
fn error2(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> f32 {
    let w = b.z * q.x + b.w * q.y + c.x;
    if (w == 0.0) {
        return FAR;
    }
    let x = (a.x * q.x + a.y * q.y + a.z) / w - q.z;
    let y = (a.w * q.x + b.x * q.y + b.y) / w - q.w;
    return x * x + y * y;
}

fn inlier(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> bool {
    return error2(q, a, b, c) <= params.t2;
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    count_inliers(wid, lane);
}
