// SIFT keypoint candidates of one octave, as cv2.SIFT's findScaleSpaceExtrema and
// adjustLocalExtrema: a pixel of DoG layer 1..LAYERS, at least SIFT_IMG_BORDER (5) pixels from
// the edges, whose |value| passes the threshold and which is >= (maximum) or <= (minimum) all
// 26 neighbours in space and scale. From there up to 5 Newton steps on the quadratic fit of
// the DoG (derivatives by central differences on the 0..1 scale) move the point by the
// rounded offset until every offset is below half a pixel (or layer); points that leave the
// layers or the border, or do not converge, are dropped. Kept are those whose interpolated
// contrast times LAYERS reaches the contrast threshold and whose 2x2 spatial Hessian has
// tr^2 / det below (edge + 1)^2 / edge. Survivors are appended through an atomic counter:
// (c, r, layer, xc, xr, xi, |contrast|) of the converged pixel and its sub-pixel offsets.
//
// The octave's LAYERS + 2 DoG images are separate bindings (an upsampled 1080p octave holds
// 33 MB each, more than one binding takes together); a dispatch binds 7, repeating the last
// where LAYERS < 5. One invocation is one pixel of one layer (z = layer - 1).

const BORDER: i32 = 5;
const MAX_STEPS: u32 = 5u;

struct Params {
    width: u32,
    height: u32,
    // cv2's integer pre-threshold, floor(0.5 contrast / LAYERS * 255).
    threshold: f32,
    contrast: f32,
    edge: f32,
    capacity: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> dog0: array<f32>;
@group(0) @binding(2) var<storage, read> dog1: array<f32>;
@group(0) @binding(3) var<storage, read> dog2: array<f32>;
@group(0) @binding(4) var<storage, read> dog3: array<f32>;
@group(0) @binding(5) var<storage, read> dog4: array<f32>;
@group(0) @binding(6) var<storage, read> dog5: array<f32>;
@group(0) @binding(7) var<storage, read> dog6: array<f32>;
// [0]: candidates found (may exceed the capacity); then 8 words a candidate.
@group(0) @binding(8) var<storage, read_write> out: array<atomic<u32>>;

fn dog(layer: i32, r: i32, c: i32) -> f32 {
    let i = u32(r) * params.width + u32(c);
    switch (layer) {
        case 0: { return dog0[i]; }
        case 1: { return dog1[i]; }
        case 2: { return dog2[i]; }
        case 3: { return dog3[i]; }
        case 4: { return dog4[i]; }
        case 5: { return dog5[i]; }
        default: { return dog6[i]; }
    }
}

// Whether v is >= (v > 0) or <= (v < 0) every value of the 3x3 block of `layer` at (r, c).
fn beats_block(v: f32, layer: i32, r: i32, c: i32) -> bool {
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let n = dog(layer, r + dy, c + dx);
            if ((v > 0.0 && n > v) || (v < 0.0 && n < v)) {
                return false;
            }
        }
    }
    return true;
}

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

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    var c = i32(gid.x);
    var r = i32(gid.y);
    var layer = i32(gid.z) + 1;
    if (c < BORDER || c >= w - BORDER || r < BORDER || r >= h - BORDER || layer > LAYERS) {
        return;
    }
    let v = dog(layer, r, c);
    if (!(abs(v) > params.threshold)) {
        return;
    }
    // The own layer first: it rejects most pixels.
    if (!beats_block(v, layer, r, c) || !beats_block(v, layer - 1, r, c)
        || !beats_block(v, layer + 1, r, c)) {
        return;
    }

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
    let slot = atomicAdd(&out[0], 1u);
    if (slot < params.capacity) {
        let at = 1u + 8u * slot;
        atomicStore(&out[at], u32(c));
        atomicStore(&out[at + 1u], u32(r));
        atomicStore(&out[at + 2u], u32(layer));
        atomicStore(&out[at + 3u], bitcast<u32>(offset.x));
        atomicStore(&out[at + 4u], bitcast<u32>(offset.y));
        atomicStore(&out[at + 5u], bitcast<u32>(offset.z));
        atomicStore(&out[at + 6u], bitcast<u32>(abs(contrast)));
        atomicStore(&out[at + 7u], 0u);
    }
}
