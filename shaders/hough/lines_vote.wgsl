// Hough lines, second pass: every edge point votes once per angle n for the distance bin
// r = round(x cos(theta_n) / rho + y sin(theta_n) / rho) + (numrho - 1) / 2, as
// cv2.HoughLines (the table holds OpenCV's f32 (cos, sin) / rho; round is half to even, as
// cvRound). Invocations stride over the points (a few a lane at 1080p) and loop over the
// angles, adding to the accumulator (numangle rows of numrho bins) with atomics.

struct Params {
    numangle: u32,
    numrho: u32,
    // Invocations launched: the stride over the points.
    lanes: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> points: array<u32>;
@group(0) @binding(2) var<storage, read> trig: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> accum: array<atomic<u32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = points[0];
    let lane = gid.x;
    let offset = i32(params.numrho - 1u) / 2;
    for (var p = lane; p < count; p += params.lanes) {
        let packed = points[1u + p];
        let x = f32(packed & 0xffffu);
        let y = f32(packed >> 16u);
        for (var n = 0u; n < params.numangle; n++) {
            let t = trig[n];
            let r = i32(round(x * t.x + y * t.y)) + offset;
            atomicAdd(&accum[n * params.numrho + u32(r)], 1u);
        }
    }
}
