// One pass of a batched FFT along an axis, in workgroup memory (after VkFFT's design).
//
// Each workgroup loads COUNT transforms of length N = R0 * R1 * ... into workgroup memory,
// runs the radix stages there (in-place Sande-Tukey, decimation in frequency, radices 2, 3,
// 4, 5, 7, 8 and 16), and writes the result back in natural order. Around that core, flags of the
// uniform header give the pieces that larger plans are built from:
//
// * four-step passes (an axis longer than workgroup memory is split as N = M1 * M2): the
//   logical index of element i of transform `lo` is `lo * nb + i * ni`, and the output may be
//   multiplied by the twiddle W_M^(lo * k) (F_TWIDDLE_OUT);
// * Bluestein's chirp-z transform for lengths with a prime factor above 7: the input is
//   multiplied by the chirp and zero-padded (F_CHIRP_IN), convolved with the chirp's spectrum
//   by a forward transform, a pointwise product and an inverse transform in decimation in time
//   (F_CONVOLVE; the product's table is stored in the forward pass's digit-reversed order, so
//   that no reordering is needed), then multiplied by the chirp again (F_CHIRP_OUT);
// * real transforms: two real rows packed as one complex row (MODE_REAL_PAIR), the two
//   spectra separated on the fly by the next pass (MODE_SPLIT_PAIR), and merged again before
//   the inverse (MODE_MERGE_PAIR).
//
// Source and destination are bound as plain f32 arrays (a complex element is two floats).
// Specialisation: N, COUNT, WG, NSTAGES, R0..R11 (1 for unused stages), and LOAD_MODE,
// STORE_MODE and FLAGS (constants, so that each pass compiles to straight-line code).

const MODE_COMPLEX: u32 = 0u;
const MODE_REAL: u32 = 1u;
const MODE_REAL_PAIR: u32 = 2u;
const MODE_SPLIT_PAIR: u32 = 3u;
const MODE_MERGE_PAIR: u32 = 4u;

const F_CHIRP_IN: u32 = 1u;
const F_CHIRP_OUT: u32 = 2u;
const F_TWIDDLE_OUT: u32 = 4u;
const F_CONVOLVE: u32 = 8u;
const F_LO_FAST_IN: u32 = 16u;
const F_LO_FAST_OUT: u32 = 32u;

// Spans of the stages: stage s works on sub-transforms of length L_s with radix R_s.
const L0: u32 = N;
const L1: u32 = L0 / R0;
const L2: u32 = L1 / R1;
const L3: u32 = L2 / R2;
const L4: u32 = L3 / R3;
const L5: u32 = L4 / R4;
const L6: u32 = L5 / R5;
const L7: u32 = L6 / R6;
const L8: u32 = L7 / R7;
const L9: u32 = L8 / R8;
const L10: u32 = L9 / R9;
const L11: u32 = L10 / R10;

const TILE: u32 = N * COUNT;

// One side (source or destination) of the pass.
struct Side {
    // Element address of (transform t, logical index n): off + (t + t0) * st + n * sn.
    off: u32,
    st: u32,
    sn: u32,
    t0: u32,
    // Logical index of element i of transform lo: lo * nb + i * ni.
    nb: u32,
    ni: u32,
    // Indices at or past `valid` read as zero and are not written.
    valid: u32,
    _pad: u32,
}

struct Params {
    src: Side,
    dst: Side,
    // Transforms lo < batch of this dispatch; t = lo * tl + hi * th.
    batch: u32,
    tl: u32,
    th: u32,
    _flags: u32,
    // Pair modes (whose sides use `st` as the row length): the image's rows and real width.
    pr_rows: u32,
    pr_w: u32,
    _pad: u32,
    // -1 for a forward transform, +1 for an inverse one.
    dir: f32,
    // Offsets into `tables` of the stage twiddles (W_N^e), the four-step twiddles (W_M^e),
    // the chirp and the chirp's spectrum.
    tw_off: u32,
    big_off: u32,
    chirp_off: u32,
    bhat_off: u32,
    bhat_stride: u32,
    scale: f32,
    // +1 uses the tables as stored (forward), -1 their conjugates.
    chirp_sign: f32,
    big_sign: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;
@group(0) @binding(3) var<storage, read> tables: array<vec2<f32>>;

var<workgroup> sh: array<vec2<f32>, TILE>;

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

fn conj_if(v: vec2<f32>, sign: f32) -> vec2<f32> {
    return vec2<f32>(v.x, v.y * sign);
}

// W_N^e with the stage direction s (the table holds exp(-2 pi i e / N)).
fn twiddle(e: u32, s: f32) -> vec2<f32> {
    let w = tables[params.tw_off + e];
    return vec2<f32>(w.x, -s * w.y);
}

fn load_c(e: u32) -> vec2<f32> {
    return vec2<f32>(src[2u * e], src[2u * e + 1u]);
}

fn load_value(t: u32, n: u32) -> vec2<f32> {
    let s = params.src;
    let tt = t + s.t0;
    switch LOAD_MODE {
        case MODE_COMPLEX: {
            return load_c(s.off + tt * s.st + n * s.sn);
        }
        case MODE_REAL: {
            return vec2<f32>(src[s.off + tt * s.st + n * s.sn], 0.0);
        }
        case MODE_REAL_PAIR: {
            // Rows 2t and 2t + 1 of a real image as the real and imaginary parts.
            let a = s.off + 2u * tt * s.st + n;
            var v = vec2<f32>(src[a], 0.0);
            if (2u * tt + 1u < params.pr_rows) {
                v.y = src[a + s.st];
            }
            return v;
        }
        case MODE_SPLIT_PAIR: {
            // Column t, row n of a half spectrum, from the spectra of packed row pairs:
            // A[k] = (Z[k] + conj Z[W - k]) / 2, B[k] = (Z[k] - conj Z[W - k]) / 2i.
            let row = s.off + (n >> 1u) * s.st;
            let a = load_c(row + tt);
            let p = load_c(row + select(params.pr_w - tt, 0u, tt == 0u));
            let pc = vec2<f32>(p.x, -p.y);
            if ((n & 1u) == 0u) {
                return 0.5 * (a + pc);
            }
            let d = a - pc;
            return vec2<f32>(0.5 * d.y, -0.5 * d.x);
        }
        default: {
            // MODE_MERGE_PAIR: element n of the full spectrum A + iB of row pair t, from the
            // half spectra of rows 2t and 2t + 1 (Hermitian symmetry gives the upper half).
            let upper = n > params.pr_w / 2u;
            let k = select(n, params.pr_w - n, upper);
            let a0 = s.off + 2u * tt * s.st + k;
            var a = load_c(a0);
            var b = vec2<f32>(0.0);
            if (2u * tt + 1u < params.pr_rows) {
                b = load_c(a0 + s.st);
            }
            if (upper) {
                a.y = -a.y;
                b.y = -b.y;
            }
            return vec2<f32>(a.x - b.y, a.y + b.x);
        }
    }
}

fn store_value(t: u32, n: u32, v: vec2<f32>) {
    let d = params.dst;
    let tt = t + d.t0;
    switch STORE_MODE {
        case MODE_COMPLEX: {
            let e = d.off + tt * d.st + n * d.sn;
            dst[2u * e] = v.x;
            dst[2u * e + 1u] = v.y;
        }
        case MODE_REAL: {
            dst[d.off + tt * d.st + n * d.sn] = v.x;
        }
        default: {
            // MODE_REAL_PAIR: the real and imaginary parts to rows 2t and 2t + 1.
            let a = d.off + 2u * tt * d.st + n;
            dst[a] = v.x;
            if (2u * tt + 1u < params.pr_rows) {
                dst[a + d.st] = v.y;
            }
        }
    }
}

// cos and sin of 2 pi k / R for the odd radices.
const C3 = array<f32, 3>(1.0, -0.5, -0.5);
const S3 = array<f32, 3>(0.0, 0.8660254037844386, -0.8660254037844386);
const C5 = array<f32, 5>(1.0, 0.30901699437494745, -0.8090169943749475, -0.8090169943749475, 0.30901699437494745);
const S5 = array<f32, 5>(0.0, 0.9510565162951535, 0.5877852522924732, -0.5877852522924732, -0.9510565162951535);
const C7 = array<f32, 7>(1.0, 0.6234898018587336, -0.22252093395631434, -0.9009688679024191, -0.9009688679024191, -0.22252093395631434, 0.6234898018587336);
const S7 = array<f32, 7>(0.0, 0.7818314824680298, 0.9749279121818236, 0.4338837391175582, -0.4338837391175582, -0.9749279121818236, -0.7818314824680298);
const SQRT_HALF: f32 = 0.7071067811865476;
// cos and sin of 2 pi j / 16 for j = 0..9 (the products n1 * k1 of a 4 x 4 split).
const C16 = array<f32, 10>(1.0, 0.9238795325112867, 0.7071067811865476, 0.38268343236508984, 0.0, -0.3826834323650897, -0.7071067811865475, -0.9238795325112867, -1.0, -0.9238795325112868);
const S16 = array<f32, 10>(0.0, 0.3826834323650898, 0.7071067811865476, 0.9238795325112867, 1.0, 0.9238795325112867, 0.7071067811865476, 0.3826834323650899, 0.0, -0.38268343236508967);

// v * (s i)
fn rot(v: vec2<f32>, s: f32) -> vec2<f32> {
    return vec2<f32>(-s * v.y, s * v.x);
}

fn dft4(a0: vec2<f32>, a1: vec2<f32>, a2: vec2<f32>, a3: vec2<f32>, s: f32) -> array<vec2<f32>, 4> {
    let t0 = a0 + a2;
    let t1 = a0 - a2;
    let t2 = a1 + a3;
    let t3 = rot(a1 - a3, s);
    return array<vec2<f32>, 4>(t0 + t2, t1 + t3, t0 - t2, t1 - t3);
}

// The DFT of length R (2, 3, 4, 5, 7, 8 or 16) of x[0..R] with W_R = exp(s 2 pi i / R).
fn dft(R: u32, x: array<vec2<f32>, 16>, s: f32) -> array<vec2<f32>, 16> {
    var y: array<vec2<f32>, 16>;
    switch R {
        case 1u: {
            y[0] = x[0];
        }
        case 2u: {
            y[0] = x[0] + x[1];
            y[1] = x[0] - x[1];
        }
        case 4u: {
            let q = dft4(x[0], x[1], x[2], x[3], s);
            y[0] = q[0];
            y[1] = q[1];
            y[2] = q[2];
            y[3] = q[3];
        }
        case 8u: {
            // Radix 2 x 4: even outputs from the sums, odd ones from the twiddled differences.
            let d1 = x[1] - x[5];
            let d3 = x[3] - x[7];
            let e = dft4(x[0] + x[4], x[1] + x[5], x[2] + x[6], x[3] + x[7], s);
            let o = dft4(
                x[0] - x[4],
                SQRT_HALF * vec2<f32>(d1.x - s * d1.y, s * d1.x + d1.y),
                rot(x[2] - x[6], s),
                SQRT_HALF * vec2<f32>(-d3.x - s * d3.y, s * d3.x - d3.y),
                s,
            );
            y[0] = e[0];
            y[2] = e[1];
            y[4] = e[2];
            y[6] = e[3];
            y[1] = o[0];
            y[3] = o[1];
            y[5] = o[2];
            y[7] = o[3];
        }
        case 16u: {
            // 4 x 4: DFT4 down the columns, twiddles W16^(n1 k1), DFT4 along the rows.
            var b: array<vec2<f32>, 16>;
            for (var n1 = 0u; n1 < 4u; n1++) {
                let q = dft4(x[n1], x[n1 + 4u], x[n1 + 8u], x[n1 + 12u], s);
                for (var k1 = 0u; k1 < 4u; k1++) {
                    let j = n1 * k1;
                    let w = vec2<f32>(C16[j], s * S16[j]);
                    b[n1 * 4u + k1] = cmul(q[k1], w);
                }
            }
            for (var k1 = 0u; k1 < 4u; k1++) {
                let q = dft4(b[k1], b[4u + k1], b[8u + k1], b[12u + k1], s);
                y[k1] = q[0];
                y[k1 + 4u] = q[1];
                y[k1 + 8u] = q[2];
                y[k1 + 12u] = q[3];
            }
        }
        default: {
            // Odd prime radix 3, 5 or 7: pairs (r, R - r) share a cosine and a sine.
            var sum = x[0];
            for (var r = 1u; r < R; r++) {
                sum += x[r];
            }
            y[0] = sum;
            for (var k = 1u; k <= R / 2u; k++) {
                var re = x[0];
                var im = vec2<f32>(0.0);
                for (var r = 1u; r <= R / 2u; r++) {
                    let idx = (r * k) % R;
                    var c: f32;
                    var sn: f32;
                    if (R == 3u) {
                        c = C3[idx];
                        sn = S3[idx];
                    } else if (R == 5u) {
                        c = C5[idx];
                        sn = S5[idx];
                    } else {
                        c = C7[idx];
                        sn = S7[idx];
                    }
                    re += c * (x[r] + x[R - r]);
                    im += sn * (x[r] - x[R - r]);
                }
                let t = rot(im, s);
                y[k] = re + t;
                y[R - k] = re - t;
            }
        }
    }
    return y;
}

// One decimation-in-frequency stage: sub-transforms of length L, radix R, in place.
// Butterfly q of a stage (radix R, span L): its first element and its index j in the block.
fn butterfly(q: u32, R: u32, L: u32) -> vec2<u32> {
    let m = L / R;
    let per = N / R;
    let c = q / per;
    let qq = q - c * per;
    let blk = qq / m;
    let j = qq - blk * m;
    return vec2<u32>(c * N + blk * L + j, j);
}

fn dif_stage(lid: u32, R: u32, L: u32, s: f32) {
    let m = L / R;
    let total = COUNT * (N / R);
    let step = N / L;
    for (var q = lid; q < total; q += WG) {
        let bj = butterfly(q, R, L);
        let base = bj.x;
        let j = bj.y;
        var x: array<vec2<f32>, 16>;
        for (var r = 0u; r < R; r++) {
            x[r] = sh[base + r * m];
        }
        let y = dft(R, x, s);
        sh[base] = y[0];
        for (var t = 1u; t < R; t++) {
            sh[base + t * m] = cmul(y[t], twiddle(t * j * step, s));
        }
    }
    workgroupBarrier();
}

// One decimation-in-time stage (the transpose of `dif_stage`): it reads the digit-reversed
// order that the forward stages leave, and the last one writes natural order.
fn dit_stage(lid: u32, R: u32, L: u32, s: f32) {
    let m = L / R;
    let total = COUNT * (N / R);
    let step = N / L;
    for (var q = lid; q < total; q += WG) {
        let bj = butterfly(q, R, L);
        let base = bj.x;
        let j = bj.y;
        var x: array<vec2<f32>, 16>;
        x[0] = sh[base];
        for (var t = 1u; t < R; t++) {
            x[t] = cmul(sh[base + t * m], twiddle(t * j * step, s));
        }
        let y = dft(R, x, s);
        for (var t = 0u; t < R; t++) {
            sh[base + t * m] = y[t];
        }
    }
    workgroupBarrier();
}

fn dif_all(lid: u32, s: f32) {
    if (NSTAGES > 0u) { dif_stage(lid, R0, L0, s); }
    if (NSTAGES > 1u) { dif_stage(lid, R1, L1, s); }
    if (NSTAGES > 2u) { dif_stage(lid, R2, L2, s); }
    if (NSTAGES > 3u) { dif_stage(lid, R3, L3, s); }
    if (NSTAGES > 4u) { dif_stage(lid, R4, L4, s); }
    if (NSTAGES > 5u) { dif_stage(lid, R5, L5, s); }
    if (NSTAGES > 6u) { dif_stage(lid, R6, L6, s); }
    if (NSTAGES > 7u) { dif_stage(lid, R7, L7, s); }
    if (NSTAGES > 8u) { dif_stage(lid, R8, L8, s); }
    if (NSTAGES > 9u) { dif_stage(lid, R9, L9, s); }
    if (NSTAGES > 10u) { dif_stage(lid, R10, L10, s); }
    if (NSTAGES > 11u) { dif_stage(lid, R11, L11, s); }
}

fn dit_all(lid: u32, s: f32) {
    if (NSTAGES > 11u) { dit_stage(lid, R11, L11, s); }
    if (NSTAGES > 10u) { dit_stage(lid, R10, L10, s); }
    if (NSTAGES > 9u) { dit_stage(lid, R9, L9, s); }
    if (NSTAGES > 8u) { dit_stage(lid, R8, L8, s); }
    if (NSTAGES > 7u) { dit_stage(lid, R7, L7, s); }
    if (NSTAGES > 6u) { dit_stage(lid, R6, L6, s); }
    if (NSTAGES > 5u) { dit_stage(lid, R5, L5, s); }
    if (NSTAGES > 4u) { dit_stage(lid, R4, L4, s); }
    if (NSTAGES > 3u) { dit_stage(lid, R3, L3, s); }
    if (NSTAGES > 2u) { dit_stage(lid, R2, L2, s); }
    if (NSTAGES > 1u) { dit_stage(lid, R1, L1, s); }
    if (NSTAGES > 0u) { dit_stage(lid, R0, L0, s); }
}

fn digit(k: u32, R: u32, L: u32) -> vec2<u32> {
    // (the next digit's position weight, the remaining quotient)
    return vec2<u32>((k % R) * (L / R), k / R);
}

// Where the forward stages leave frequency k: its mixed-radix digits reversed.
fn dif_position(k: u32) -> u32 {
    var pos = 0u;
    var rem = k;
    if (NSTAGES > 0u) { let d = digit(rem, R0, L0); pos += d.x; rem = d.y; }
    if (NSTAGES > 1u) { let d = digit(rem, R1, L1); pos += d.x; rem = d.y; }
    if (NSTAGES > 2u) { let d = digit(rem, R2, L2); pos += d.x; rem = d.y; }
    if (NSTAGES > 3u) { let d = digit(rem, R3, L3); pos += d.x; rem = d.y; }
    if (NSTAGES > 4u) { let d = digit(rem, R4, L4); pos += d.x; rem = d.y; }
    if (NSTAGES > 5u) { let d = digit(rem, R5, L5); pos += d.x; rem = d.y; }
    if (NSTAGES > 6u) { let d = digit(rem, R6, L6); pos += d.x; rem = d.y; }
    if (NSTAGES > 7u) { let d = digit(rem, R7, L7); pos += d.x; rem = d.y; }
    if (NSTAGES > 8u) { let d = digit(rem, R8, L8); pos += d.x; rem = d.y; }
    if (NSTAGES > 9u) { let d = digit(rem, R9, L9); pos += d.x; rem = d.y; }
    if (NSTAGES > 10u) { let d = digit(rem, R10, L10); pos += d.x; rem = d.y; }
    if (NSTAGES > 11u) { let d = digit(rem, R11, L11); pos += d.x; rem = d.y; }
    return pos;
}

// Transform and element of tile slot e: transforms next to each other in memory (columns)
// are read across the workgroup, otherwise each transform's elements are.
fn slot(e: u32, lo_fast: bool) -> vec2<u32> {
    if (lo_fast) {
        return vec2<u32>(e % COUNT, e / COUNT);
    }
    return vec2<u32>(e / N, e % N);
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let lo0 = wg.x * COUNT;
    let hi = wg.y;
    let flags = FLAGS;

    for (var e = lid; e < TILE; e += WG) {
        let ci = slot(e, (flags & F_LO_FAST_IN) != 0u);
        let lo = lo0 + ci.x;
        let n = lo * params.src.nb + ci.y * params.src.ni;
        var v = vec2<f32>(0.0);
        if (lo < params.batch && n < params.src.valid) {
            v = load_value(lo * params.tl + hi * params.th, n);
            if ((flags & F_CHIRP_IN) != 0u) {
                v = cmul(v, conj_if(tables[params.chirp_off + n], params.chirp_sign));
            }
        }
        sh[ci.x * N + ci.y] = v;
    }
    workgroupBarrier();

    dif_all(lid, params.dir);
    let convolve = (flags & F_CONVOLVE) != 0u;
    if (convolve) {
        for (var e = lid; e < TILE; e += WG) {
            let lo = lo0 + e / N;
            let b = tables[params.bhat_off + lo * params.bhat_stride + e % N];
            sh[e] = cmul(sh[e], conj_if(b, params.chirp_sign));
        }
        workgroupBarrier();
        dit_all(lid, 1.0);
    }

    for (var e = lid; e < TILE; e += WG) {
        let ck = slot(e, (flags & F_LO_FAST_OUT) != 0u);
        let lo = lo0 + ck.x;
        let n = lo * params.dst.nb + ck.y * params.dst.ni;
        if (lo < params.batch && n < params.dst.valid) {
            var v = sh[ck.x * N + select(dif_position(ck.y), ck.y, convolve)];
            if ((flags & F_TWIDDLE_OUT) != 0u) {
                v = cmul(v, conj_if(tables[params.big_off + lo * ck.y], params.big_sign));
            }
            if ((flags & F_CHIRP_OUT) != 0u) {
                v = cmul(v, conj_if(tables[params.chirp_off + n], params.chirp_sign));
            }
            store_value(lo * params.tl + hi * params.th, n, params.scale * v);
        }
    }
}
