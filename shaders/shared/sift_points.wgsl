// What the SIFT point kernels (features/sift_extrema, features/sift_refine) share: the
// octave's DoG images, one binding each, and the point list. The list's words: [0] the
// extrema found, [1] the candidates kept (either may exceed its capacity: the host then runs
// again with room), [4 ..] two words an extremum (c | r << 16, layer), and from
// `cand_offset` on 8 words a candidate.

const BORDER: i32 = 5;

struct Params {
    width: u32,
    height: u32,
    // cv2's integer pre-threshold, floor(0.5 contrast / LAYERS * 255).
    threshold: f32,
    contrast: f32,
    edge: f32,
    // Extrema, and candidates, the list has room for; the candidates' first word.
    raw_capacity: u32,
    capacity: u32,
    cand_offset: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> dog0: array<f32>;
@group(0) @binding(2) var<storage, read> dog1: array<f32>;
@group(0) @binding(3) var<storage, read> dog2: array<f32>;
@group(0) @binding(4) var<storage, read> dog3: array<f32>;
@group(0) @binding(5) var<storage, read> dog4: array<f32>;
@group(0) @binding(6) var<storage, read> dog5: array<f32>;
@group(0) @binding(7) var<storage, read> dog6: array<f32>;
@group(0) @binding(8) var<storage, read_write> points: array<atomic<u32>>;

fn dog(layer: i32, r: i32, c: i32) -> f32 {
    return dog_at(layer, u32(r) * params.width + u32(c));
}

fn dog_at(layer: i32, i: u32) -> f32 {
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

