// SIFT orientations of one layer's candidates, the CPU shape (features/sift_describe is the
// GPU's): an invocation a candidate, its 36-bin histogram in its own memory summed in
// OpenCV's order (shared/sift_samples.wgsl), no barrier and no atomic but the append. Each
// peak appends a keypoint's header to the keypoint list, for features/sift_descriptor_lane;
// given keypoints (SIFT's compute) are appended as they are, at their own angle.

#import sift_samples

@group(0) @binding(0) var<uniform> params: Params;
// The octave's Gaussian image of `params.layer`.
@group(0) @binding(1) var<storage, read> gauss: array<f32>;
// Candidates (c, r, layer, xc, xr, xi, contrast, 0), 8 words each from cand_offset on.
@group(0) @binding(2) var<storage, read> candidates: array<u32>;
// features/sift_layer_index's lists.
@group(0) @binding(3) var<storage, read> index: array<u32>;
// [0]: keypoints found (may exceed the capacity); then STRIDE words a keypoint: the
// candidate's first 7 words, the angle, then room for the 128 descriptor values.
@group(0) @binding(4) var<storage, read_write> out: array<atomic<u32>>;

fn append(at: u32, angle: f32) {
    let k = atomicAdd(&out[0], 1u);
    if (k >= params.capacity) {
        return;
    }
    let base = 1u + STRIDE * k;
    for (var w = 0u; w < 7u; w++) {
        atomicStore(&out[base + w], candidates[at + w]);
    }
    atomicStore(&out[base + 7u], bitcast<u32>(angle));
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let layer = params.layer;
    let count = min(index[layer], params.seg_capacity);
    for (var n = gid.x; n < count; n += params.stride) {
        let at = params.cand_offset + 8u * index[8u + layer * params.seg_capacity + n];
        if (params.given != 0u) {
            append(at, bitcast<f32>(candidates[at + 7u]));
            continue;
        }
        let c = i32(candidates[at]);
        let r = i32(candidates[at + 1u]);
        let xi = bitcast<f32>(candidates[at + 5u]);
        // The candidate's scale in octave pixels: cv2's size / 2 in this octave.
        let scl = params.sigma * pow(2.0, (f32(layer) + xi) / f32(LAYERS));
        let win = orientation_window(scl);
        var raw: array<f32, 36>;
        // The square's columns inside the image (the test in orientation_sample_at keeps
        // the rows).
        let j0 = max(-win.radius, 1 - c);
        let j1 = min(win.radius, i32(params.width) - 2 - c);
        for (var i = -win.radius; i <= win.radius; i++) {
            for (var j = j0; j <= j1; j++) {
                let sample = orientation_sample_at(win, c, r, i, j);
                if (sample.x >= 0.0) {
                    raw[u32(sample.x)] += sample.y;
                }
            }
        }
        var angles: array<f32, 36>;
        let peaks = orientation_peaks(&raw, &angles);
        for (var p = 0u; p < peaks; p++) {
            append(at, angles[p]);
        }
    }
}
