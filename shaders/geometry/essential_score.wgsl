// RANSAC for essential matrices, the scores: a workgroup per model (solved on the host by the
// 5-point method) counts the pairs whose squared Sampson distance under E, in coordinates
// through K^-1 (the threshold in those units), is within the threshold, as OpenCV's
// EMEstimatorCallback error (shared/ransac_count). A model is E row-major, validity last.
#import ransac_count

// A pair's squared Sampson error as a fraction r^2 / d: the epipolar constraint's residual
// squared over the squared gradient of E x1 and E^T x2 (their first two entries).
fn sampson(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> vec2<f32> {
    let lines = epipolar_lines(q, a, b, c);
    let ea = lines.second;
    let eb = lines.first.xy;
    let r = q.z * ea.x + q.w * ea.y + ea.z;
    return vec2<f32>(r * r, ea.x * ea.x + ea.y * ea.y + eb.x * eb.x + eb.y * eb.y);
}

fn inlier(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> bool {
    let s = sampson(q, a, b, c);
    return s.y > 0.0 && s.x <= params.t2 * s.y;
}

// The squared Sampson error (MAGSAC++).
fn error2(q: vec4<f32>, a: vec4<f32>, b: vec4<f32>, c: vec4<f32>) -> f32 {
    let s = sampson(q, a, b, c);
    return select(FAR, s.x / s.y, s.y > 0.0);
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    count_inliers(wid, lane);
}
