// Template matching, last step: the window sums from `row_sums` and `col_blocks` (segments
// and blocks re-shifted to the window's first pixel C: a segment shifted by c_j contributes
// r1 + w d and r2 + 2 d r1 + w d^2 with d = c_j - C, a block of n pixels likewise with n for
// w), the cross term cc, and the score of the method with OpenCV's rules
// (cv2.matchTemplate, templmatch.cpp):
//   0 TM_SQDIFF        max(sum I^2 - 2 cc + sum T^2, 0)
//   1 TM_CCORR_NORMED  cc / (sqrt(sum I^2) |T|)
//   2 TM_CCOEFF_NORMED cc / (sqrt(sum (I - mean I)^2) |T - mean T|), cc taken with T - mean T
// For the normed methods a window whose energy is below min(0.5, 10 FLT_EPSILON sum I^2)
// scores 0, and |num| within 1.125 t of t scores +-1, as OpenCV; a constant template scores 1
// everywhere under TM_CCOEFF_NORMED.

struct Params {
    img_w: u32,
    out_w: u32,
    out_h: u32,
    t_w: u32,
    t_h: u32,
    cc_stride: u32,
    method: u32,
    // 1: the template is constant (TM_CCOEFF_NORMED gives 1).
    flat_template: u32,
    // sum T^2 (SQDIFF), |T| (CCORR_NORMED) or |T - mean T| (CCOEFF_NORMED).
    t_norm: f32,
    // What the cross term was computed against: cc = sum T* (I - bias).
    bias: f32,
    // sum of the template values the cross term used (0 for T - mean T).
    t_sum: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read> rows: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> cc: array<f32>;
@group(0) @binding(4) var<storage, read_write> dst: array<f32>;
// Eight rows of segments at a time (col_blocks): (sum, sum of squares, shift, rows).
@group(0) @binding(5) var<storage, read> blocks: array<vec4<f32>>;

const BLOCK: u32 = 8u;

const FLT_EPSILON: f32 = 1.1920929e-7;

@compute @workgroup_size(64, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.out_w || gid.y >= p.out_h) {
        return;
    }
    let n = f32(p.t_w * p.t_h);
    let tw = f32(p.t_w);
    let big_c = img[gid.y * p.img_w + gid.x];
    var s1 = 0.0;
    var s2 = 0.0;
    // Rows gid.y .. gid.y + t_h - 1: the segments before the first whole block of 8 rows and
    // after the last one singly, the blocks between as a whole (see col_blocks).
    let y_end = gid.y + p.t_h;
    let first_block = (gid.y + BLOCK - 1u) / BLOCK;
    let end_block = max(y_end / BLOCK, first_block);
    let head_end = min(first_block * BLOCK, y_end);
    for (var y = gid.y; y < head_end; y++) {
        let d = img[y * p.img_w + gid.x] - big_c;
        let r = rows[y * p.out_w + gid.x];
        s1 += r.x + tw * d;
        s2 += r.y + 2.0 * d * r.x + tw * d * d;
    }
    let block_n = tw * f32(BLOCK);
    for (var k = first_block; k < end_block; k++) {
        let b = blocks[k * p.out_w + gid.x];
        let d = b.z - big_c;
        s1 += b.x + block_n * d;
        s2 += b.y + 2.0 * d * b.x + block_n * d * d;
    }
    for (var y = max(end_block * BLOCK, head_end); y < y_end; y++) {
        let d = img[y * p.img_w + gid.x] - big_c;
        let r = rows[y * p.out_w + gid.x];
        s1 += r.x + tw * d;
        s2 += r.y + 2.0 * d * r.x + tw * d * d;
    }
    // Window sums about C: s1 = sum (I - C), s2 = sum (I - C)^2.
    let sum_i = s1 + n * big_c;
    let sum_i2 = s2 + 2.0 * big_c * s1 + n * big_c * big_c;
    // The cross term against I itself: cc + bias * sum T*.
    let cross = cc[gid.y * p.cc_stride + gid.x] + p.bias * p.t_sum;
    var out = 0.0;
    if (p.method == 0u) {
        out = max(sum_i2 - 2.0 * cross + p.t_norm, 0.0);
    } else {
        var diff2 = sum_i2;
        if (p.method == 2u) {
            diff2 = max(s2 - s1 * s1 / n, 0.0);
        }
        var t = 0.0;
        if (diff2 > min(0.5, 10.0 * FLT_EPSILON * sum_i2)) {
            t = sqrt(diff2) * p.t_norm;
        }
        let num = cross;
        if (abs(num) < t) {
            out = num / t;
        } else if (abs(num) < t * 1.125) {
            out = sign(num);
        } else {
            out = 0.0;
        }
        if (p.method == 2u && p.flat_template != 0u) {
            out = 1.0;
        }
    }
    dst[gid.y * p.out_w + gid.x] = out;
}
