// What the template-matching score kernels share (`matching/score`, one output an invocation,
// and `matching/score_group`, eight down a column): the parameters, the bindings, a row
// segment shifted to a window's centre (`segment`) and the score
// of one window from its sums, with OpenCV's rules (cv2.matchTemplate, templmatch.cpp):
//   0 TM_SQDIFF        max(sum I^2 - 2 cc + sum T^2, 0)
//   1 TM_CCORR_NORMED  cc / (sqrt(sum I^2) |T|)
//   2 TM_CCOEFF_NORMED cc / (sqrt(sum (I - mean I)^2) |T - mean T|), cc taken with T - mean T
// For the normed methods a window whose energy is below min(0.5, 10 FLT_EPSILON sum I^2)
// scores 0, and |num| within 1.125 t of t scores +-1, as OpenCV; a constant template scores 1
// everywhere under TM_CCOEFF_NORMED.
#import match_window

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
// Row segments of the template's width (row_sums): (sum, sum of squares) about the
// segment's first pixel.
@group(0) @binding(2) var<storage, read> rows: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> cc: array<f32>;
@group(0) @binding(4) var<storage, read_write> dst: array<f32>;
// Eight rows of segments at a time (col_blocks): (sum, sum of squares, shift, rows).
@group(0) @binding(5) var<storage, read> blocks: array<vec4<f32>>;

const FLT_EPSILON: f32 = 1.1920929e-7;

// The score of the window at (x, y) from its sums about one of its own pixels, c:
// s1 = sum (I - c) and s2 = sum (I - c)^2 (a value of the window keeps them on the scale of
// its variation, so that f32 keeps the variance of flat windows; OpenCV uses f64 integral
// images for the same reason).
fn window_score(x: u32, y: u32, s1: f32, s2: f32, c: f32) -> f32 {
    let p = params;
    let n = f32(p.t_w * p.t_h);
    let sum_i = s1 + n * c;
    let sum_i2 = s2 + 2.0 * c * s1 + n * c * c;
    // The cross term against I itself: cc + bias * sum T*.
    let cross = cc[y * p.cc_stride + x] + p.bias * p.t_sum;
    if (p.method == 0u) {
        return max(sum_i2 - 2.0 * cross + p.t_norm, 0.0);
    }
    var diff2 = sum_i2;
    if (p.method == 2u) {
        if (p.flat_template != 0u) {
            return 1.0;
        }
        diff2 = max(s2 - s1 * s1 / n, 0.0);
    }
    var t = 0.0;
    if (diff2 > min(0.5, 10.0 * FLT_EPSILON * sum_i2)) {
        t = sqrt(diff2) * p.t_norm;
    }
    let num = cross;
    if (abs(num) < t) {
        return num / t;
    } else if (abs(num) < t * 1.125) {
        return sign(num);
    }
    return 0.0;
}

// Row segment (x, y) of the template's width (about img(x, y)) about c.
fn segment(x: u32, y: u32, c: f32, tw: f32) -> vec2<f32> {
    return shifted(rows[y * params.out_w + x], img[y * params.img_w + x], c, tw);
}
