// Optional hole filling for a dense disparity map: along each row, an invalid run takes the
// smaller (farther) of the valid disparities that bound it on the left and on the right
// (one of them at the image's edges), as occlusions belong to the background. One
// invocation per row.

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> disp: array<f32>;

#import float_bits

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.height) {
        return;
    }
    let row = gid.x * p.width;
    var x = 0u;
    var left = f32_inf();
    loop {
        if (x >= p.width) {
            break;
        }
        let d = disp[row + x];
        if (!is_pos_inf(d)) {
            left = d;
            x += 1u;
            continue;
        }
        var end = x;
        while (end < p.width && is_pos_inf(disp[row + end])) {
            end += 1u;
        }
        var right = f32_inf();
        if (end < p.width) {
            right = disp[row + end];
        }
        var fill = min(left, right);
        if (is_pos_inf(left)) {
            fill = right;
        } else if (is_pos_inf(right)) {
            fill = left;
        }
        for (var k = x; k < end; k++) {
            disp[row + k] = fill;
        }
        x = end;
    }
}
