// SIFT scale-space extrema of one octave, as cv2.SIFT's findScaleSpaceExtrema: a pixel of
// DoG layer 1..LAYERS, at least SIFT_IMG_BORDER (5) pixels from the edges, whose |value|
// passes the threshold and which is >= (a maximum) or <= (a minimum) all 26 neighbours in
// space and scale. Each is appended through an atomic counter to the octave's point list for
// features/sift_refine, which interpolates and filters them; splitting the two keeps this
// kernel free of branches (lanes run in lock-step on CPUs, where a rare refinement in one lane
// would stall the others).
//
// The octave's LAYERS + 2 DoG images are separate bindings (an upsampled 1080p octave holds
// 33 MB each, more than one binding takes together); a dispatch binds 7, repeating the last
// where LAYERS < 5. An invocation takes four columns of a strip of BH rows and streams its rows
// down, all layers at once, so that each DoG value is read once per layer for four pixels.
#import sift_points

// Rows of pixels an invocation streams down.
const BH: i32 = 32;

struct RowRange {
    hi: vec4<f32>,
    lo: vec4<f32>,
    centre: vec4<f32>,
}

// For pixels c0 .. c0 + 3 of row r in `layer`: the maximum and minimum of each one's three
// horizontal neighbours (itself included) and the pixels themselves.
fn row_range(layer: i32, r: i32, c0: i32) -> RowRange {
    let i = u32(r) * params.width + u32(c0);
    let a = dog_at(layer, i - 1u);
    let b = vec4<f32>(dog_at(layer, i), dog_at(layer, i + 1u), dog_at(layer, i + 2u),
        dog_at(layer, i + 3u));
    let e = dog_at(layer, i + 4u);
    let left = vec4<f32>(a, b.xyz);
    let right = vec4<f32>(b.yzw, e);
    return RowRange(max(max(left, b), right), min(min(left, b), right), b);
}

@compute @workgroup_size(16, 4, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = i32(params.width);
    let h = i32(params.height);
    // Four columns c0 .. c0 + 3 and the rows of one strip; the reads (c0 - 1 .. c0 + 4, rows
    // r - 1 .. r + 1) stay inside the image wherever a pixel is tested.
    let c0 = 4 * i32(gid.x);
    if (c0 + 3 < BORDER || c0 > w - BORDER - 1) {
        return;
    }
    let r0 = max(i32(gid.y) * BH, BORDER);
    let r1 = min(i32(gid.y) * BH + BH, h - BORDER);
    if (r0 >= r1) {
        return;
    }
    var tested = vec4<bool>(false);
    for (var j = 0; j < 4; j++) {
        tested[j] = c0 + j >= BORDER && c0 + j < w - BORDER;
    }
    // Each layer's three-row window of horizontal ranges, streamed down the strip: a source
    // row is read once per layer for the four pixels.
    var hi: array<array<vec4<f32>, 3>, LAYERS + 2>;
    var lo: array<array<vec4<f32>, 3>, LAYERS + 2>;
    var centre: array<vec4<f32>, LAYERS + 2>;
    var next_centre: array<vec4<f32>, LAYERS + 2>;
    for (var y = r0 - 1; y <= r1; y++) {
#unroll l LAYERS + 2
        {
            let rr = row_range({l}, y, c0);
            hi[{l}][0] = hi[{l}][1];
            hi[{l}][1] = hi[{l}][2];
            hi[{l}][2] = rr.hi;
            lo[{l}][0] = lo[{l}][1];
            lo[{l}][1] = lo[{l}][2];
            lo[{l}][2] = rr.lo;
            centre[{l}] = next_centre[{l}];
            next_centre[{l}] = rr.centre;
        }
#end_unroll
        if (y < r0 + 1) {
            continue;
        }
        // Row r = y - 1: each layer's 3x3 ranges, then each tested layer's 26-neighbour test
        // (a value is part of its own block, so v >= the block maximum means >= all 26).
        let r = y - 1;
        var bhi: array<vec4<f32>, LAYERS + 2>;
        var blo: array<vec4<f32>, LAYERS + 2>;
#unroll l LAYERS + 2
        bhi[{l}] = max(max(hi[{l}][0], hi[{l}][1]), hi[{l}][2]);
        blo[{l}] = min(min(lo[{l}][0], lo[{l}][1]), lo[{l}][2]);
#end_unroll
#unroll k LAYERS
        {
            let v = centre[{k + 1}];
            let top = max(max(bhi[{k}], bhi[{k + 1}]), bhi[{k + 2}]);
            let bottom = min(min(blo[{k}], blo[{k + 1}]), blo[{k + 2}]);
            let hit = tested & (abs(v) > vec4<f32>(params.threshold))
                & (((v > vec4<f32>(0.0)) & (v >= top)) | ((v < vec4<f32>(0.0)) & (v <= bottom)));
            if (any(hit)) {
                for (var j = 0; j < 4; j++) {
                    if (hit[j]) {
                        let slot = atomicAdd(&points[0], 1u);
                        if (slot < params.raw_capacity) {
                            atomicStore(&points[4u + 2u * slot], u32(c0 + j) | (u32(r) << 16u));
                            atomicStore(&points[5u + 2u * slot], {k + 1}u);
                        }
                    }
                }
            }
        }
#end_unroll
    }
}
