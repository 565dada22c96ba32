// The samples of cv2.SIFT's calcOrientationHist and calcSIFTDescriptor, shared by the two shapes
// of SIFT's description (features/sift_describe: a workgroup a candidate, histograms in
// workgroup memory; features/sift_orient_lane and features/sift_descriptor_lane: an invocation
// a point, histograms in its own memory), and their parameters. The importer binds `params`
// (Params, below) and the octave layer's Gaussian image `gauss`.
//
// Orientation: a 36-bin histogram of gradient directions (fastAtan2, degrees) weighted by
// magnitude and a Gaussian of sigma 1.5 scl over a square of radius round(4.5 scl), smoothed
// by (1 4 6 4 1)/16; every local peak of at least 0.8 the highest gives a keypoint, its bin
// refined by a parabola, angle = 360 - 10 bin.
//
// Descriptor: gradients over the square of radius round(3 scl sqrt(2) 5 / 2) rotated by the
// keypoint's angle, weighted by exp(-(u^2 + v^2) / 8) in cell units, spread trilinearly into
// 4 x 4 cells of 8 orientation bins of OpenCV's padded (4 + 2) x (4 + 2) x (8 + 2) histogram;
// the 128 values are clamped at 0.2 their norm, scaled to a norm of 512 and rounded to 0..255.
// Samples are numbered row by row (OpenCV's order), so that one invocation summing them in
// order sums as OpenCV does.
#import border
#import fast_atan

// The description kernels' parameters (the importer binds `params` of this type).
struct Params {
    width: u32,
    height: u32,
    sigma: f32,
    // Keypoints the list has room for.
    capacity: u32,
    // Workgroups (features/sift_describe) or invocations (the lane kernels) dispatched: the
    // grid-stride step.
    stride: u32,
    root: u32,
    // The layer whose points this dispatch describes.
    layer: u32,
    // The candidate list's capacity (its count may exceed it when it overflowed).
    cand_capacity: u32,
    // The candidates' first word in the point list.
    cand_offset: u32,
    // 1: the candidates are given keypoints (SIFT's compute): (0, 0, layer, x, y, scl, index,
    // angle) in octave pixels, described at their own angle, no orientation histogram.
    given: u32,
    // Candidate numbers per layer in features/sift_layer_index's lists (the lane kernels).
    seg_capacity: u32,
    _pad1: u32,
    _pad2: u32,
    _pad3: u32,
    _pad4: u32,
    _pad5: u32,
}

const ORI_BINS: u32 = 36u;
const DESC_SLOTS: u32 = 360u;
// Header words before a keypoint's 128 descriptor values, and the words of a keypoint.
const HEADER: u32 = 8u;
const STRIDE: u32 = 136u;
const FLT_EPSILON: f32 = 1.1920929e-7;
const PI: f32 = 3.14159265358979;
// Where a sample's eight trilinear shares go, from its first slot: (row, column, bin) + 0/1.
const SHARE_SLOT = array<u32, 8>(0u, 1u, 10u, 11u, 60u, 61u, 70u, 71u);

fn pixel(y: i32, x: i32) -> f32 {
    return gauss[u32(y) * params.width + u32(x)];
}

// OpenCV's gradient: dx = I(x+1) - I(x-1), dy = I(y-1) - I(y+1) (y up).
fn gradient(y: i32, x: i32) -> vec2<f32> {
    return vec2<f32>(pixel(y, x + 1) - pixel(y, x - 1), pixel(y - 1, x) - pixel(y + 1, x));
}

// The square an orientation histogram samples.
struct Window {
    radius: i32,
    side: u32,
    samples: u32,
    exp_scale: f32,
}

fn orientation_window(scl: f32) -> Window {
    let radius = exact_int(4.5 * scl);
    let sig = 1.5 * scl;
    let side = u32(2 * radius + 1);
    return Window(radius, side, side * side, -1.0 / (2.0 * sig * sig));
}

// Sample `s` of the orientation histogram about (c, r): (bin, weighted magnitude), bin -1
// where the sample lies on or past the image's edge.
fn orientation_sample(win: Window, c: i32, r: i32, s: u32) -> vec2<f32> {
    let q = floor_div(i32(s), i32(win.side));
    return orientation_sample_at(win, c, r, q - win.radius, i32(s) - q * i32(win.side) - win.radius);
}

// The sample at (c + j, r + i), as orientation_sample.
fn orientation_sample_at(win: Window, c: i32, r: i32, i: i32, j: i32) -> vec2<f32> {
    let y = r + i;
    let x = c + j;
    if (y <= 0 || y >= i32(params.height) - 1 || x <= 0 || x >= i32(params.width) - 1) {
        return vec2<f32>(-1.0, 0.0);
    }
    let g = gradient(y, x);
    let weight = exp(f32(i * i + j * j) * win.exp_scale);
    let mag = sqrt(g.x * g.x + g.y * g.y);
    var bin = exact_int(f32(ORI_BINS) / 360.0 * fast_atan2_deg(g.y, g.x));
    if (bin >= i32(ORI_BINS)) {
        bin -= i32(ORI_BINS);
    }
    if (bin < 0) {
        bin += i32(ORI_BINS);
    }
    return vec2<f32>(f32(bin), weight * mag);
}

// The keypoint angles of a raw orientation histogram, into `angles`; returns how many.
fn orientation_peaks(raw: ptr<function, array<f32, 36>>, angles: ptr<function, array<f32, 36>>) -> u32 {
    var hist: array<f32, 36>;
    var top = 0.0;
    for (var k = 0u; k < ORI_BINS; k++) {
        let m2 = (*raw)[(k + ORI_BINS - 2u) % ORI_BINS];
        let m1 = (*raw)[(k + ORI_BINS - 1u) % ORI_BINS];
        let p1 = (*raw)[(k + 1u) % ORI_BINS];
        let p2 = (*raw)[(k + 2u) % ORI_BINS];
        hist[k] = (m2 + p2) * (1.0 / 16.0) + (m1 + p1) * (4.0 / 16.0) + (*raw)[k] * (6.0 / 16.0);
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
            (*angles)[n] = angle;
            n++;
        }
    }
    return n;
}

// The rotated square a descriptor samples.
struct Patch {
    pt: vec2<i32>,
    radius: i32,
    side: u32,
    samples: u32,
    ori: f32,
    cos_t: f32,
    sin_t: f32,
}

fn descriptor_patch(ptf: vec2<f32>, angle: f32, scl: f32) -> Patch {
    let w = f32(params.width);
    let h = f32(params.height);
    var ori = 360.0 - angle;
    if (abs(ori - 360.0) < FLT_EPSILON) {
        ori = 0.0;
    }
    let hist_width = 3.0 * scl;
    var radius = i32(round(hist_width * 1.4142135623730951 * 5.0 * 0.5));
    radius = min(radius, i32(sqrt(w * w + h * h)));
    let side = u32(2 * radius + 1);
    return Patch(
        vec2<i32>(i32(round(ptf.x)), i32(round(ptf.y))),
        radius,
        side,
        side * side,
        ori,
        cos(ori * (PI / 180.0)) / hist_width,
        sin(ori * (PI / 180.0)) / hist_width,
    );
}

// Sample `s` of a descriptor: its eight trilinear shares (SHARE_SLOT's order) into `shares`;
// returns the first slot, or -1 where the sample falls outside the cells or the image.
fn descriptor_sample(p: Patch, s: u32, shares: ptr<function, array<f32, 8>>) -> i32 {
    let q = floor_div(i32(s), i32(p.side));
    return descriptor_sample_at(p, q - p.radius, i32(s) - q * i32(p.side) - p.radius, shares);
}

// The sample at (di, dj) from the keypoint's pixel, as descriptor_sample.
fn descriptor_sample_at(p: Patch, di: i32, dj: i32, shares: ptr<function, array<f32, 8>>) -> i32 {
    let w = i32(params.width);
    let h = i32(params.height);
    let i = f32(di);
    let j = f32(dj);
    let c_rot = j * p.cos_t - i * p.sin_t;
    let r_rot = j * p.sin_t + i * p.cos_t;
    var rbin = r_rot + 2.0 - 0.5;
    var cbin = c_rot + 2.0 - 0.5;
    let y = p.pt.y + di;
    let x = p.pt.x + dj;
    if (!(rbin > -1.0 && rbin < 4.0 && cbin > -1.0 && cbin < 4.0 && y > 0 && y < h - 1
        && x > 0 && x < w - 1)) {
        return -1;
    }
    let g = gradient(y, x);
    let exp_scale = -1.0 / (4.0 * 4.0 * 0.5);
    let mag = sqrt(g.x * g.x + g.y * g.y) * exp((c_rot * c_rot + r_rot * r_rot) * exp_scale);
    var obin = (fast_atan2_deg(g.y, g.x) - p.ori) * (8.0 / 360.0);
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
    let v_rco101 = v_rc10 * obin;
    let v_rco011 = v_rc01 * obin;
    let v_rco001 = v_rc00 * obin;
    *shares = array<f32, 8>(
        v_rc00 - v_rco001,
        v_rco001,
        v_rc01 - v_rco011,
        v_rco011,
        v_rc10 - v_rco101,
        v_rco101,
        v_rc11 - v_rco111,
        v_rco111,
    );
    return ((r0 + 1) * 6 + c0 + 1) * 10 + o0;
}

// The padded histogram's slot of descriptor value k (cell (k / 32, k / 8 % 4), bin k % 8);
// bins 0 and 1 also take the wrapped-around slot + 8.
fn descriptor_slot(k: u32) -> u32 {
    return ((k / 32u + 1u) * 6u + (k / 8u) % 4u + 1u) * 10u + k % 8u;
}

// The columns dj of row di of a descriptor's square that may fall inside its cells and the
// image: a bound one wider each way than the cells' rotated square, so that the exact test of
// descriptor_sample_at decides; (1, 0) where none can.
fn descriptor_row_span(p: Patch, di: i32) -> vec2<i32> {
    var lo = -p.radius;
    var hi = p.radius;
    // |a dj + b| < 2.5 for the rotated row (a = sin, b = di cos) and column (cos, -di sin).
    let i = f32(di);
    let a = array<f32, 2>(p.sin_t, p.cos_t);
    let b = array<f32, 2>(i * p.cos_t, -i * p.sin_t);
    for (var k = 0; k < 2; k++) {
        if (abs(a[k]) > 1e-6) {
            let e0 = (-2.5 - b[k]) / a[k];
            let e1 = (2.5 - b[k]) / a[k];
            lo = max(lo, i32(floor(min(e0, e1))) - 1);
            hi = min(hi, i32(ceil(max(e0, e1))) + 1);
        } else if (abs(b[k]) >= 2.5) {
            return vec2<i32>(1, 0);
        }
    }
    lo = max(lo, 1 - p.pt.x);
    hi = min(hi, i32(params.width) - 2 - p.pt.x);
    let y = p.pt.y + di;
    if (y <= 0 || y >= i32(params.height) - 1) {
        return vec2<i32>(1, 0);
    }
    return vec2<i32>(lo, hi);
}
