// SIFT keypoint interpolation of one octave, as cv2.SIFT's adjustLocalExtrema: from each
// extremum of features/sift_extrema up to 5 Newton steps on the quadratic fit of the DoG
// (derivatives by central differences on the 0..1 scale) move the point by the rounded offset
// until every offset is below half a pixel (or layer); points that leave the layers or the
// border, or do not converge, are dropped. Kept are those whose interpolated contrast times
// LAYERS reaches the contrast threshold and whose 2x2 spatial Hessian has tr^2 / det below
// (edge + 1)^2 / edge. Survivors are appended to the list's candidates: (c, r, layer, xc, xr,
// xi, |contrast|, 0) of the converged pixel and its sub-pixel offsets.
//
// One invocation an extremum, in a grid-stride loop over the list.
#import sift_points

const MAX_STEPS: u32 = 5u;

struct Fit {
    // dD/dx, dD/dy, dD/ds on the 0..1 scale.
    grad: vec3<f32>,
    // Hessian rows (x, y, s).
    h0: vec3<f32>,
    h1: vec3<f32>,
    h2: vec3<f32>,
}

fn fit_at(layer: i32, r: i32, c: i32) -> Fit {
    let img_scale = 1.0 / 255.0;
    let deriv_scale = img_scale * 0.5;
    let second_scale = img_scale;
    let cross_scale = img_scale * 0.25;
    let v2 = dog(layer, r, c) * 2.0;
    var f: Fit;
    f.grad = vec3<f32>(
        (dog(layer, r, c + 1) - dog(layer, r, c - 1)) * deriv_scale,
        (dog(layer, r + 1, c) - dog(layer, r - 1, c)) * deriv_scale,
        (dog(layer + 1, r, c) - dog(layer - 1, r, c)) * deriv_scale,
    );
    let dxx = (dog(layer, r, c + 1) + dog(layer, r, c - 1) - v2) * second_scale;
    let dyy = (dog(layer, r + 1, c) + dog(layer, r - 1, c) - v2) * second_scale;
    let dss = (dog(layer + 1, r, c) + dog(layer - 1, r, c) - v2) * second_scale;
    let dxy = (dog(layer, r + 1, c + 1) - dog(layer, r + 1, c - 1)
        - dog(layer, r - 1, c + 1) + dog(layer, r - 1, c - 1)) * cross_scale;
    let dxs = (dog(layer + 1, r, c + 1) - dog(layer + 1, r, c - 1)
        - dog(layer - 1, r, c + 1) + dog(layer - 1, r, c - 1)) * cross_scale;
    let dys = (dog(layer + 1, r + 1, c) - dog(layer + 1, r - 1, c)
        - dog(layer - 1, r + 1, c) + dog(layer - 1, r - 1, c)) * cross_scale;
    f.h0 = vec3<f32>(dxx, dxy, dxs);
    f.h1 = vec3<f32>(dxy, dyy, dys);
    f.h2 = vec3<f32>(dxs, dys, dss);
    return f;
}

// H x = b by Cramer's rule, as OpenCV solves 3x3 systems (zero when H is singular).
fn solve3(h0: vec3<f32>, h1: vec3<f32>, h2: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let det = h0.x * (h1.y * h2.z - h1.z * h2.y) - h0.y * (h1.x * h2.z - h1.z * h2.x)
        + h0.z * (h1.x * h2.y - h1.y * h2.x);
    if (det == 0.0) {
        return vec3<f32>(0.0);
    }
    let d = 1.0 / det;
    return vec3<f32>(
        d * (b.x * (h1.y * h2.z - h1.z * h2.y) - h0.y * (b.y * h2.z - h1.z * b.z)
            + h0.z * (b.y * h2.y - h1.y * b.z)),
        d * (h0.x * (b.y * h2.z - h1.z * b.z) - b.x * (h1.x * h2.z - h1.z * h2.x)
            + h0.z * (h1.x * b.z - b.y * h2.x)),
        d * (h0.x * (h1.y * b.z - b.y * h2.y) - h0.y * (h1.x * b.z - b.y * h2.x)
            + b.x * (h1.x * h2.y - h1.y * h2.x)),
    );
}

// A keypoint from the extremum at (c, r) in `layer`, or none: the Newton steps, contrast and
// edge tests, and the append.
fn refine(c0: i32, r0: i32, layer0: i32) {
    let w = i32(params.width);
    let h = i32(params.height);
    var c = c0;
    var r = r0;
    var layer = layer0;
    var offset = vec3<f32>(0.0);
    var step = 0u;
    for (; step < MAX_STEPS; step++) {
        let f = fit_at(layer, r, c);
        offset = -solve3(f.h0, f.h1, f.h2, f.grad);
        if (all(abs(offset) < vec3<f32>(0.5))) {
            break;
        }
        if (any(abs(offset) > vec3<f32>(715827882.0))) {
            return;
        }
        c += i32(round(offset.x));
        r += i32(round(offset.y));
        layer += i32(round(offset.z));
        if (layer < 1 || layer > LAYERS || c < BORDER || c >= w - BORDER || r < BORDER
            || r >= h - BORDER) {
            return;
        }
    }
    if (step >= MAX_STEPS) {
        return;
    }
    let f = fit_at(layer, r, c);
    let contrast = dog(layer, r, c) / 255.0 + dot(f.grad, offset) * 0.5;
    if (abs(contrast) * f32(LAYERS) < params.contrast) {
        return;
    }
    let tr = f.h0.x + f.h1.y;
    let det = f.h0.x * f.h1.y - f.h0.y * f.h0.y;
    let e = params.edge;
    if (det <= 0.0 || tr * tr * e >= (e + 1.0) * (e + 1.0) * det) {
        return;
    }
    let slot = atomicAdd(&points[1], 1u);
    if (slot < params.capacity) {
        let at = params.cand_offset + 8u * slot;
        atomicStore(&points[at], u32(c));
        atomicStore(&points[at + 1u], u32(r));
        atomicStore(&points[at + 2u], u32(layer));
        atomicStore(&points[at + 3u], bitcast<u32>(offset.x));
        atomicStore(&points[at + 4u], bitcast<u32>(offset.y));
        atomicStore(&points[at + 5u], bitcast<u32>(offset.z));
        atomicStore(&points[at + 6u], bitcast<u32>(abs(contrast)));
        atomicStore(&points[at + 7u], 0u);
    }
}


@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let count = min(atomicLoad(&points[0]), params.raw_capacity);
    for (var k = gid.x; k < count; k += groups.x * 64u) {
        let cr = atomicLoad(&points[4u + 2u * k]);
        let layer = i32(atomicLoad(&points[5u + 2u * k]));
        refine(i32(cr & 0xffffu), i32(cr >> 16u), layer);
    }
}
