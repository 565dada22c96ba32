// SIFT orientations and descriptors of one octave's candidates, as cv2.SIFT's
// calcOrientationHist and calcSIFTDescriptor: a workgroup of WG invocations takes one candidate
// at a time (a grid-stride loop over the candidates of features/sift_refine).
//
// The samples and their arithmetic are shared/sift_samples.wgsl's; with ROOT the rounded values
// are divided by their sum and square-rooted (RootSIFT).
//
// The invocations accumulate both histograms in workgroup memory by atomic adds of fixed-point
// values, scaled per candidate so that no bin can overflow 32 bits (WGSL has no float atomics);
// the rounding, under 1 part in 10^6 of a bin, is far below the final rounding to integers.
// This is the GPU shape; features/sift_orient_lane and features/sift_descriptor_lane are the
// CPU adapters' (no barriers, no atomics).
#import workgroup_sum
#import sift_samples

@group(0) @binding(0) var<uniform> params: Params;
// The octave's Gaussian image of `params.layer`: a dispatch takes the candidates of one layer.
@group(0) @binding(1) var<storage, read> gauss: array<f32>;
// The octave's point list (shared/sift_points.wgsl): [1] the candidates of features/sift_refine,
// 8 words each from cand_offset on: (c, r, layer, xc, xr, xi, contrast, 0); or, with `given`,
// the host's list of keypoints in the same place.
@group(0) @binding(2) var<storage, read> candidates: array<u32>;
// [0]: keypoints found (may exceed the capacity); then STRIDE words a keypoint: the
// candidate's first 7 words, the angle, the 128 descriptor values.
@group(0) @binding(3) var<storage, read_write> out: array<atomic<u32>>;

var<workgroup> ori_hist: array<atomic<u32>, 36>;
var<workgroup> desc_hist: array<atomic<u32>, 360>;
var<workgroup> peak_angles: array<f32, 36>;
var<workgroup> peak_count: u32;
var<workgroup> item_count: u32;
var<workgroup> slot: u32;

// A histogram weight in fixed point (exact_int rounds without a float-to-int conversion,
// which CPU back ends run one lane at a time; every product stays below its 2^22 limit).
fn fixed(v: f32, scale: f32) -> u32 {
    return u32(exact_int(v * scale));
}

// Fixed-point scale for `samples` gradients of magnitude < 362 (255 sqrt 2) each: one weight
// below 2^22 and a bin's total below 2^32.
fn fixed_scale(samples: u32) -> f32 {
    return min(11000.0, 4.0e9 / (f32(samples) * 362.0));
}

// The orientation histogram of the candidate at (c, r), its angles into
// peak_angles and peak_count (every invocation calls it).
fn orientations(lane: u32, c: i32, r: i32, scl: f32) {
    if (lane < ORI_BINS) {
        atomicStore(&ori_hist[lane], 0u);
    }
    workgroupBarrier();
    let win = orientation_window(scl);
    let scale = fixed_scale(win.samples);
    for (var s = lane; s < win.samples; s += WG) {
        let sample = orientation_sample(win, c, r, s);
        if (sample.x >= 0.0) {
            atomicAdd(&ori_hist[u32(sample.x)], fixed(sample.y, scale));
        }
    }
    workgroupBarrier();
    if (lane == 0u) {
        var raw: array<f32, 36>;
        for (var k = 0u; k < ORI_BINS; k++) {
            raw[k] = f32(atomicLoad(&ori_hist[k])) / scale;
        }
        var angles: array<f32, 36>;
        let n = orientation_peaks(&raw, &angles);
        for (var k = 0u; k < n; k++) {
            peak_angles[k] = angles[k];
        }
        peak_count = n;
    }
}

// The descriptor of the keypoint at `pt` with the given angle: invocation `lane`
// returns values lane and lane + WG of the 128 (every invocation calls it).
fn descriptor(lane: u32, ptf: vec2<f32>, angle: f32, scl: f32) -> vec2<f32> {
    for (var k = lane; k < DESC_SLOTS; k += WG) {
        atomicStore(&desc_hist[k], 0u);
    }
    workgroupBarrier();
    let window = descriptor_patch(ptf, angle, scl);
    let scale = fixed_scale(window.samples);
    var shares: array<f32, 8>;
    for (var s = lane; s < window.samples; s += WG) {
        let first = descriptor_sample(window, s, &shares);
        if (first < 0) {
            continue;
        }
        for (var k = 0u; k < 8u; k++) {
            atomicAdd(&desc_hist[u32(first) + SHARE_SLOT[k]], fixed(shares[k], scale));
        }
    }
    workgroupBarrier();
    var v = vec2<f32>(0.0);
    for (var half = 0u; half < 2u; half++) {
        let k = lane + half * WG;
        let at = descriptor_slot(k);
        var raw = f32(atomicLoad(&desc_hist[at]));
        if (k % 8u < 2u) {
            raw += f32(atomicLoad(&desc_hist[at + 8u]));
        }
        v[half] = raw / scale;
    }
    let norm = sqrt(reduce(lane, vec4<f32>(dot(v, v), 0.0, 0.0, 0.0)).x);
    v = min(v, vec2<f32>(norm * 0.2));
    let clamped = sqrt(reduce(lane, vec4<f32>(dot(v, v), 0.0, 0.0, 0.0)).x);
    v = clamp(round(v * (512.0 / max(clamped, FLT_EPSILON))), vec2<f32>(0.0), vec2<f32>(255.0));
    if (params.root != 0u) {
        let total = reduce(lane, vec4<f32>(v.x + v.y, 0.0, 0.0, 0.0)).x;
        v = sqrt(v / max(total, FLT_EPSILON));
    }
    return v;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lane: u32) {
    if (lane == 0u) {
        item_count = min(candidates[1], params.cand_capacity);
    }
    let count = workgroupUniformLoad(&item_count);
    for (var item = wid.x; item < count; item += params.stride) {
        let at = params.cand_offset + 8u * item;
        let c = i32(candidates[at]);
        let r = i32(candidates[at + 1u]);
        let layer = candidates[at + 2u];
        if (layer != params.layer) {
            continue;
        }
        let xc = bitcast<f32>(candidates[at + 3u]);
        let xr = bitcast<f32>(candidates[at + 4u]);
        let xi = bitcast<f32>(candidates[at + 5u]);
        // The keypoint's scale in octave pixels: cv2's size / 2 in this octave.
        var scl = params.sigma * pow(2.0, (f32(layer) + xi) / f32(LAYERS));
        var peaks = 1u;
        if (params.given != 0u) {
            scl = xi;
        } else {
            orientations(lane, c, r, scl);
            peaks = workgroupUniformLoad(&peak_count);
        }
        for (var p = 0u; p < peaks; p++) {
            var angle = bitcast<f32>(candidates[at + 7u]);
            if (params.given == 0u) {
                angle = peak_angles[p];
            }
            let v = descriptor(lane, vec2<f32>(f32(c) + xc, f32(r) + xr), angle, scl);
            if (lane == 0u) {
                slot = atomicAdd(&out[0], 1u);
            }
            let k = workgroupUniformLoad(&slot);
            if (k < params.capacity) {
                let base = 1u + STRIDE * k;
                if (lane < 7u) {
                    atomicStore(&out[base + lane], candidates[at + lane]);
                }
                if (lane == 7u) {
                    atomicStore(&out[base + 7u], bitcast<u32>(angle));
                }
                atomicStore(&out[base + HEADER + lane], bitcast<u32>(v.x));
                atomicStore(&out[base + HEADER + WG + lane], bitcast<u32>(v.y));
            }
        }
    }
}
