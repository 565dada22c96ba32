// Border extrapolation, numbered as `gpucv::Border` and OpenCV's BORDER_* constants.
//
//   constant    iiiiii|abcdefgh|iiiiiii   (the caller's value)
//   replicate   aaaaaa|abcdefgh|hhhhhhh
//   reflect     fedcba|abcdefgh|hgfedcb
//   wrap        cdefgh|abcdefgh|abcdefg
//   reflect-101 gfedcb|abcdefgh|gfedcba   (OpenCV's BORDER_DEFAULT)
const BORDER_CONSTANT: u32 = 0u;
const BORDER_REPLICATE: u32 = 1u;
const BORDER_REFLECT: u32 = 2u;
const BORDER_WRAP: u32 = 3u;
const BORDER_REFLECT101: u32 = 4u;

// The integer a float holds (an integer-valued v, |v| < 2^22), without a conversion
// instruction: CPU back ends such as lavapipe convert float to int with saturation one lane
// at a time. Adding 1.5 * 2^23 puts the integer in the low mantissa bits.
fn exact_int(v: f32) -> i32 {
    return bitcast<i32>(v + 12582912.0) - 0x4b400000;
}

// floor(a / b) for b > 0 without an integer division: CPU back ends such as lavapipe run
// integer division one lane at a time, and a lock-step group computes every branch some lane
// takes. A float quotient, corrected by one either way (exact while |a| and b < 2^24 and the
// quotient is below 2^22).
fn floor_div(a: i32, b: i32) -> i32 {
    var q = exact_int(floor(f32(a) / f32(b)));
    if (q * b > a) {
        q -= 1;
    } else if ((q + 1) * b <= a) {
        q += 1;
    }
    return q;
}

// p mod m (m > 0, result in [0, m)), through floor_div.
fn border_mod(p: i32, m: i32) -> i32 {
    return p - m * floor_div(p, m);
}

// Maps a coordinate that may lie outside [0, len) to the source coordinate the border mode
// reads, or -1 for the constant border. Reflections are periodic, so any distance from the
// edge (a kernel wider than the image) gives what OpenCV's borderInterpolate gives.
fn border_index(p: i32, len: i32, mode: u32) -> i32 {
    if (p >= 0 && p < len) {
        return p;
    }
    switch mode {
        case 1u: {
            return clamp(p, 0, len - 1);
        }
        case 2u: {
            let period = 2 * len;
            let q = border_mod(p, period);
            return select(q, period - 1 - q, q >= len);
        }
        case 3u: {
            return border_mod(p, len);
        }
        case 4u: {
            if (len == 1) {
                return 0;
            }
            let period = 2 * (len - 1);
            let q = border_mod(p, period);
            return select(q, period - q, q >= len);
        }
        default: {
            return -1;
        }
    }
}

// border_index for coordinates less than one image length outside [0, len) (the kernel's
// radius is smaller than the image), without branches or divisions: cheap where invocations
// run in lock-step. Farther coordinates come back clamped into the image, a valid address
// whose value the caller discards.
fn border_index_near(p: i32, len: i32, mode: u32) -> i32 {
    let lo = p < 0;
    let hi = p >= len;
    var q = p;
    switch mode {
        case 2u: {
            q = select(select(p, 2 * len - 1 - p, hi), -p - 1, lo);
        }
        case 3u: {
            q = select(select(p, p - len, hi), p + len, lo);
        }
        case 4u: {
            q = select(select(p, 2 * len - 2 - p, hi), -p, lo);
        }
        case 0u: {
            return select(p, -1, lo || hi);
        }
        default: {}
    }
    return clamp(q, 0, len - 1);
}
