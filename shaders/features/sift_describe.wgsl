// SIFT orientations and descriptors of one octave's candidates, as cv2.SIFT's
// calcOrientationHist and calcSIFTDescriptor: a workgroup of WG invocations takes one candidate
// at a time (a grid-stride loop over the candidates of features/sift_refine).
//
// Orientation: a 36-bin histogram of gradient directions (fastAtan2, degrees) weighted by
// magnitude and a Gaussian of sigma 1.5 scl over a square of radius round(4.5 scl) in the
// candidate's Gaussian layer, smoothed by (1 4 6 4 1)/16; every local peak of at least 0.8 the
// highest gives a keypoint, its bin refined by a parabola, angle = 360 - 10 bin.
//
// Descriptor, per keypoint: gradients over the square of radius round(3 scl sqrt(2) 5 / 2)
// rotated by the keypoint's angle, weighted by exp(-(u^2 + v^2) / 8) in cell units, spread
// trilinearly into 4 x 4 cells of 8 orientation bins; the 128 values are clamped at 0.2 their
// norm, scaled to a norm of 512 and rounded to 0..255 as OpenCV does. With ROOT the rounded
// values are divided by their sum and square-rooted (RootSIFT).
//
// The invocations accumulate both histograms in workgroup memory by atomic adds of fixed-point
// values, scaled per candidate so that no bin can overflow 32 bits (WGSL has no float atomics);
// the rounding, under 1 part in 10^6 of a bin, is far below the final rounding to integers.
#import workgroup_sum
#import border

const ORI_BINS: u32 = 36u;
// (4 + 2) x (4 + 2) cells x (8 + 2) bins: OpenCV's padded histogram.
const DESC_SLOTS: u32 = 360u;
// Header words before a keypoint's 128 descriptor values.
const HEADER: u32 = 8u;
const STRIDE: u32 = 136u;
const FLT_EPSILON: f32 = 1.1920929e-7;
const PI: f32 = 3.14159265358979;

struct Params {
    width: u32,
    height: u32,
    sigma: f32,
    capacity: u32,
    groups: u32,
    root: u32,
    // The layer whose candidates this dispatch describes.
    layer: u32,
    // The candidate list's capacity (its count may exceed it when it overflowed).
    cand_capacity: u32,
    // The candidates' first word in the point list.
    cand_offset: u32,
    // 1: the candidates are given keypoints (SIFT's compute): (0, 0, layer, x, y, scl, index,
    // angle) in octave pixels, described at their own angle, no orientation histogram.
    given: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
    _pad4: u32,
    _pad5: u32,
    _pad6: u32,
}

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

#import fast_atan

fn pixel(y: i32, x: i32) -> f32 {
    return gauss[u32(y) * params.width + u32(x)];
}

// OpenCV's gradient: dx = I(x+1) - I(x-1), dy = I(y-1) - I(y+1) (y up).
fn gradient(y: i32, x: i32) -> vec2<f32> {
    return vec2<f32>(pixel(y, x + 1) - pixel(y, x - 1), pixel(y - 1, x) - pixel(y + 1, x));
}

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
    let w = i32(params.width);
    let h = i32(params.height);
    if (lane < ORI_BINS) {
        atomicStore(&ori_hist[lane], 0u);
    }
    workgroupBarrier();
    let radius = exact_int(4.5 * scl);
    let sig = 1.5 * scl;
    let exp_scale = -1.0 / (2.0 * sig * sig);
    let side = u32(2 * radius + 1);
    let samples = side * side;
    let scale = fixed_scale(samples);
    for (var s = lane; s < samples; s += WG) {
        let q = floor_div(i32(s), i32(side));
        let i = q - radius;
        let j = i32(s) - q * i32(side) - radius;
        let y = r + i;
        let x = c + j;
        if (y <= 0 || y >= h - 1 || x <= 0 || x >= w - 1) {
            continue;
        }
        let g = gradient(y, x);
        let weight = exp(f32(i * i + j * j) * exp_scale);
        let mag = sqrt(g.x * g.x + g.y * g.y);
        var bin = exact_int(f32(ORI_BINS) / 360.0 * fast_atan2_deg(g.y, g.x));
        if (bin >= i32(ORI_BINS)) {
            bin -= i32(ORI_BINS);
        }
        if (bin < 0) {
            bin += i32(ORI_BINS);
        }
        atomicAdd(&ori_hist[bin], fixed(weight * mag, scale));
    }
    workgroupBarrier();
    if (lane == 0u) {
        var raw: array<f32, 36>;
        for (var k = 0u; k < ORI_BINS; k++) {
            raw[k] = f32(atomicLoad(&ori_hist[k])) / scale;
        }
        var hist: array<f32, 36>;
        var top = 0.0;
        for (var k = 0u; k < ORI_BINS; k++) {
            let m2 = raw[(k + ORI_BINS - 2u) % ORI_BINS];
            let m1 = raw[(k + ORI_BINS - 1u) % ORI_BINS];
            let p1 = raw[(k + 1u) % ORI_BINS];
            let p2 = raw[(k + 2u) % ORI_BINS];
            hist[k] = (m2 + p2) * (1.0 / 16.0) + (m1 + p1) * (4.0 / 16.0) + raw[k] * (6.0 / 16.0);
            top = max(top, hist[k]);
        }
        let threshold = top * 0.8;
        var n = 0u;
        for (var k = 0u; k < ORI_BINS; k++) {
            let left = hist[(k + ORI_BINS - 1u) % ORI_BINS];
            let right = hist[(k + 1u) % ORI_BINS];
            let v = hist[k];
            if (v > left && v > right && v >= threshold) {
                var bin = f32(k) + 0.5 * (left - right) / (left - 2.0 * v + right);
                if (bin < 0.0) {
                    bin += f32(ORI_BINS);
                } else if (bin >= f32(ORI_BINS)) {
                    bin -= f32(ORI_BINS);
                }
                var angle = 360.0 - (360.0 / f32(ORI_BINS)) * bin;
                if (abs(angle - 360.0) < FLT_EPSILON) {
                    angle = 0.0;
                }
                peak_angles[n] = angle;
                n++;
            }
        }
        peak_count = n;
    }
}

// The descriptor of the keypoint at `pt` with the given angle: invocation `lane`
// returns values lane and lane + WG of the 128 (every invocation calls it).
fn descriptor(lane: u32, ptf: vec2<f32>, angle: f32, scl: f32) -> vec2<f32> {
    let w = i32(params.width);
    let h = i32(params.height);
    for (var k = lane; k < DESC_SLOTS; k += WG) {
        atomicStore(&desc_hist[k], 0u);
    }
    workgroupBarrier();
    var ori = 360.0 - angle;
    if (abs(ori - 360.0) < FLT_EPSILON) {
        ori = 0.0;
    }
    let pt = vec2<i32>(i32(round(ptf.x)), i32(round(ptf.y)));
    let hist_width = 3.0 * scl;
    var radius = i32(round(hist_width * 1.4142135623730951 * 5.0 * 0.5));
    radius = min(radius, i32(sqrt(f32(w) * f32(w) + f32(h) * f32(h))));
    let cos_t = cos(ori * (PI / 180.0)) / hist_width;
    let sin_t = sin(ori * (PI / 180.0)) / hist_width;
    let bins_per_deg = 8.0 / 360.0;
    let exp_scale = -1.0 / (4.0 * 4.0 * 0.5);
    let side = u32(2 * radius + 1);
    let samples = side * side;
    let scale = fixed_scale(samples);
    for (var s = lane; s < samples; s += WG) {
        let q = floor_div(i32(s), i32(side));
        let di = q - radius;
        let dj = i32(s) - q * i32(side) - radius;
        let i = f32(di);
        let j = f32(dj);
        let c_rot = j * cos_t - i * sin_t;
        let r_rot = j * sin_t + i * cos_t;
        var rbin = r_rot + 2.0 - 0.5;
        var cbin = c_rot + 2.0 - 0.5;
        let y = pt.y + di;
        let x = pt.x + dj;
        if (!(rbin > -1.0 && rbin < 4.0 && cbin > -1.0 && cbin < 4.0 && y > 0 && y < h - 1
            && x > 0 && x < w - 1)) {
            continue;
        }
        let g = gradient(y, x);
        let mag = sqrt(g.x * g.x + g.y * g.y) * exp((c_rot * c_rot + r_rot * r_rot) * exp_scale);
        var obin = (fast_atan2_deg(g.y, g.x) - ori) * bins_per_deg;
        let r0 = exact_int(floor(rbin));
        let c0 = exact_int(floor(cbin));
        var o0 = exact_int(floor(obin));
        rbin -= f32(r0);
        cbin -= f32(c0);
        obin -= f32(o0);
        if (o0 < 0) {
            o0 += 8;
        }
        if (o0 >= 8) {
            o0 -= 8;
        }
        let v_r1 = mag * rbin;
        let v_r0 = mag - v_r1;
        let v_rc11 = v_r1 * cbin;
        let v_rc10 = v_r1 - v_rc11;
        let v_rc01 = v_r0 * cbin;
        let v_rc00 = v_r0 - v_rc01;
        let v_rco111 = v_rc11 * obin;
        let v_rco110 = v_rc11 - v_rco111;
        let v_rco101 = v_rc10 * obin;
        let v_rco100 = v_rc10 - v_rco101;
        let v_rco011 = v_rc01 * obin;
        let v_rco010 = v_rc01 - v_rco011;
        let v_rco001 = v_rc00 * obin;
        let v_rco000 = v_rc00 - v_rco001;
        let idx = u32(((r0 + 1) * 6 + c0 + 1) * 10 + o0);
        atomicAdd(&desc_hist[idx], fixed(v_rco000, scale));
        atomicAdd(&desc_hist[idx + 1u], fixed(v_rco001, scale));
        atomicAdd(&desc_hist[idx + 10u], fixed(v_rco010, scale));
        atomicAdd(&desc_hist[idx + 11u], fixed(v_rco011, scale));
        atomicAdd(&desc_hist[idx + 60u], fixed(v_rco100, scale));
        atomicAdd(&desc_hist[idx + 61u], fixed(v_rco101, scale));
        atomicAdd(&desc_hist[idx + 70u], fixed(v_rco110, scale));
        atomicAdd(&desc_hist[idx + 71u], fixed(v_rco111, scale));
    }
    workgroupBarrier();
    // Values k = lane and lane + 64: cell (k / 32, k / 8 % 4), bin k % 8; bins 0 and 1 take
    // the wrapped-around bins 8 and 9.
    var v = vec2<f32>(0.0);
    for (var half = 0u; half < 2u; half++) {
        let k = lane + half * WG;
        let cell = ((k / 32u + 1u) * 6u + (k / 8u) % 4u + 1u) * 10u;
        let o = k % 8u;
        var raw = f32(atomicLoad(&desc_hist[cell + o]));
        if (o < 2u) {
            raw += f32(atomicLoad(&desc_hist[cell + o + 8u]));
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
    for (var item = wid.x; item < count; item += params.groups) {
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
