// Hole filling, the GPU shape: what `stereo/fill` computes (along each row, an invalid run
// takes the smaller, farther, of the valid disparities bounding it left and right, the one
// there is at the image's edges; a row without a valid pixel stays invalid), with a workgroup
// per row. Each lane owns a chunk of the row; the nearest valid pixel before and after each
// chunk come from a scan over the lanes in workgroup memory (log2(LANES) steps), and each lane
// then fills its own chunk. Only invalid pixels are written, and bounds are read only at valid
// ones, so lanes never read what another writes.

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> disp: array<f32>;

#import float_bits

const LANES: u32 = 256u;

// Per lane: the last valid index at or before its chunk's end (-1: none), and the first valid
// index at or after its chunk's start (width: none), after the scans.
var<workgroup> last_valid: array<i32, LANES>;
var<workgroup> first_valid: array<i32, LANES>;

// The fill of a run between valid indices `left` and `right` (-1 and width: none).
fn bound(left: i32, right: i32, row: u32, w: i32) -> f32 {
    var l = f32_inf();
    var r = f32_inf();
    if (left >= 0) {
        l = disp[row + u32(left)];
    }
    if (right < w) {
        r = disp[row + u32(right)];
    }
    if (left < 0) {
        return r;
    }
    if (right >= w) {
        return l;
    }
    return min(l, r);
}

@compute @workgroup_size(256)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let p = params;
    let y = wid.x;
    if (y >= p.height) {
        return;
    }
    let row = y * p.width;
    let w = i32(p.width);
    let chunk = (p.width + LANES - 1u) / LANES;
    let x0 = min(lane * chunk, p.width);
    let x1 = min(x0 + chunk, p.width);
    var first = w;
    var last = -1;
    for (var x = x0; x < x1; x++) {
        if (!is_pos_inf(disp[row + x])) {
            first = min(first, i32(x));
            last = i32(x);
        }
    }
    last_valid[lane] = last;
    first_valid[lane] = first;
    workgroupBarrier();
    // Inclusive scans: the largest last-valid index over lanes <= this one, the smallest
    // first-valid index over lanes >= this one.
    for (var s = 1u; s < LANES; s <<= 1u) {
        var a = last_valid[lane];
        var b = first_valid[lane];
        if (lane >= s) {
            a = max(a, last_valid[lane - s]);
        }
        if (lane + s < LANES) {
            b = min(b, first_valid[lane + s]);
        }
        workgroupBarrier();
        last_valid[lane] = a;
        first_valid[lane] = b;
        workgroupBarrier();
    }
    var left = -1;
    if (lane > 0u) {
        left = last_valid[lane - 1u];
    }
    var after = w;
    if (lane + 1u < LANES) {
        after = first_valid[lane + 1u];
    }
    var x = x0;
    while (x < x1) {
        if (!is_pos_inf(disp[row + x])) {
            left = i32(x);
            x += 1u;
            continue;
        }
        var end = x;
        while (end < x1 && is_pos_inf(disp[row + end])) {
            end += 1u;
        }
        var right = after;
        if (end < x1) {
            right = i32(end);
        }
        let fill = bound(left, right, row, w);
        for (var k = x; k < end; k++) {
            disp[row + k] = fill;
        }
        x = end;
    }
}
