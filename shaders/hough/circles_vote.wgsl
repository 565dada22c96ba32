// Hough circles (cv2.HoughCircles, HOUGH_GRADIENT), the votes: every edge point (the list of
// hough/lines_points over the Canny edges) takes the unscaled 3x3 Sobel gradient of the
// image at it (replicated border, the image rounded and saturated to 8 bits as OpenCV's
// CV_16S derivatives of the uint8 image), and where the gradient is not zero walks the
// centres it may belong to along the gradient, both ways, from min_radius to max_radius, in
// OpenCV's 22.10 fixed point at the accumulator's resolution (1 / dp), adding a vote to each
// cell it passes until it leaves the accumulator. Points with a gradient are also appended
// to `support` (words: [0] the count, [1 + k] x | y << 16), which the radii are estimated
// from. Invocations stride over the points.

struct Params {
    width: u32,
    height: u32,
    // The accumulator's columns and rows in use (ceil(size / dp)); its rows are acols + 2
    // apart, as OpenCV's.
    acols: i32,
    arows: i32,
    min_radius: i32,
    max_radius: i32,
    // 1 / dp.
    idp: f32,
    lanes: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read> points: array<u32>;
@group(0) @binding(3) var<storage, read_write> accum: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> support: array<atomic<u32>>;

fn at(x: i32, y: i32) -> f32 {
    let xi = clamp(x, 0, i32(params.width) - 1);
    let yi = clamp(y, 0, i32(params.height) - 1);
    return clamp(round(img[u32(yi) * params.width + u32(xi)]), 0.0, 255.0);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = points[0];
    let astep = params.acols + 2;
    for (var p = gid.x; p < count; p += params.lanes) {
        let packed = points[1u + p];
        let x = i32(packed & 0xffffu);
        let y = i32(packed >> 16u);
        let vx = (at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1))
            - (at(x - 1, y - 1) + 2.0 * at(x - 1, y) + at(x - 1, y + 1));
        let vy = (at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1))
            - (at(x - 1, y - 1) + 2.0 * at(x, y - 1) + at(x + 1, y - 1));
        if (vx == 0.0 && vy == 0.0) {
            continue;
        }
        // Integer derivatives: the magnitude is at least 1.
        let mag = sqrt(vx * vx + vy * vy);
        let k = atomicAdd(&support[0], 1u);
        atomicStore(&support[1u + k], packed);
        var sx = i32(round(vx * params.idp * 1024.0 / mag));
        var sy = i32(round(vy * params.idp * 1024.0 / mag));
        let x0 = i32(round(f32(x) * params.idp * 1024.0));
        let y0 = i32(round(f32(y) * params.idp * 1024.0));
        for (var side = 0; side < 2; side++) {
            var x1 = x0 + params.min_radius * sx;
            var y1 = y0 + params.min_radius * sy;
            for (var r = params.min_radius; r <= params.max_radius; r++) {
                let x2 = x1 >> 10u;
                let y2 = y1 >> 10u;
                if (x2 < 0 || x2 >= params.acols || y2 < 0 || y2 >= params.arows) {
                    break;
                }
                atomicAdd(&accum[u32(y2 * astep + x2)], 1u);
                x1 += sx;
                y1 += sy;
            }
            sx = -sx;
            sy = -sy;
        }
    }
}
