// SIFT descriptors of the keypoints features/sift_orient_lane appended for one layer, the CPU
// shape (features/sift_describe is the GPU's): an invocation a keypoint, its padded 360-slot
// histogram in its own memory summed in OpenCV's order (shared/sift_samples.wgsl), then
// clamped at 0.2 its norm, scaled to a norm of 512 and rounded to 0..255; with ROOT divided by
// the sum and square-rooted (RootSIFT). The layer's keypoints are those from `marks[layer]`
// (the count before its orientations ran) to the list's count.

#import sift_samples

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> gauss: array<f32>;
// The keypoint list's count before each layer's orientations, one word a layer.
@group(0) @binding(2) var<storage, read> marks: array<u32>;
// The keypoint list: [0] the count, then STRIDE words a keypoint (features/sift_orient_lane).
@group(0) @binding(3) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let end = min(out[0], params.capacity);
    for (var k = marks[params.layer] + gid.x; k < end; k += params.stride) {
        let base = 1u + STRIDE * k;
        let xc = bitcast<f32>(out[base + 3u]);
        let xr = bitcast<f32>(out[base + 4u]);
        let xi = bitcast<f32>(out[base + 5u]);
        var scl = xi;
        if (params.given == 0u) {
            scl = params.sigma * pow(2.0, (f32(params.layer) + xi) / f32(LAYERS));
        }
        let ptf = vec2<f32>(f32(out[base]) + xc, f32(out[base + 1u]) + xr);
        let window = descriptor_patch(ptf, bitcast<f32>(out[base + 7u]), scl);
        var hist: array<f32, 360>;
        var shares: array<f32, 8>;
        for (var di = -window.radius; di <= window.radius; di++) {
            let span = descriptor_row_span(window, di);
            for (var dj = span.x; dj <= span.y; dj++) {
                let first = descriptor_sample_at(window, di, dj, &shares);
                if (first < 0) {
                    continue;
                }
#unroll m 8
                hist[u32(first) + SHARE_SLOT[{m}]] += shares[{m}];
#end_unroll
            }
        }
        var v: array<f32, 128>;
        var norm2 = 0.0;
        for (var i = 0u; i < 128u; i++) {
            let at = descriptor_slot(i);
            var raw = hist[at];
            if (i % 8u < 2u) {
                raw += hist[at + 8u];
            }
            v[i] = raw;
            norm2 += raw * raw;
        }
        let cap = sqrt(norm2) * 0.2;
        var clamped2 = 0.0;
        for (var i = 0u; i < 128u; i++) {
            v[i] = min(v[i], cap);
            clamped2 += v[i] * v[i];
        }
        let scale = 512.0 / max(sqrt(clamped2), FLT_EPSILON);
        var total = 0.0;
        for (var i = 0u; i < 128u; i++) {
            v[i] = clamp(round(v[i] * scale), 0.0, 255.0);
            total += v[i];
        }
        for (var i = 0u; i < 128u; i++) {
            var value = v[i];
            if (params.root != 0u) {
                value = sqrt(value / max(total, FLT_EPSILON));
            }
            out[base + HEADER + i] = bitcast<u32>(value);
        }
    }
}
