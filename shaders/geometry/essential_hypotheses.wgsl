// RANSAC for essential matrices, the hypotheses: one invocation per sample of five pairs of
// normalised (K^-1) points solves the 5-point algorithm as the host's twin does
// (src/geometry/essential.rs, in f64 there, f32 here): the five equations q2^T E q1 = 0
// leave E = x X + y Y + z Z + W (Gauss-Jordan elimination with full pivoting gives the null
// space, made orthonormal); det E = 0 and 2 E E^T E - tr(E E^T) E = 0 are ten cubics in
// (x, y, z), which with z hidden read M(z) m = 0 for the ten monomials m of (x, y). Along the
// half circle z = tan(theta) the roots of det M are sign changes over STEPS steps (each value
// its own elimination: the host's trigonometric interpolation is too coarse in f32), refined
// by bisection; each root's x and y come from M's null vector (elimination with complete
// pivoting), then Gauss-Newton on the ten cubics polishes (x, y, z), and roots the cubics do
// not meet, or that polish to a model already found, are dropped. Output per sample: MODELS
// models of three vec4 each (e00 e01 e02 e10 | e11 e12 e20 e21 | e22 0 0 valid), row-major,
// unit Frobenius norm; unused slots are invalid (0).

const MODELS: u32 = 10u;
const STEPS: i32 = 360;
// Bisections of a sign change (to pi / STEPS / 2^12), before polishing.
const BISECTIONS: i32 = 12;
const PI: f32 = 3.14159265358979;
// Each column of M (a monomial x^a y^b, a + b <= 3): its first coefficient in a cubic and
// its degree in z (3 - a - b), in the order x^3 x^2y xy^2 y^3 x^2 xy y^2 x y 1.
const COL_OFFSET = array<u32, 10>(0u, 1u, 2u, 3u, 4u, 6u, 8u, 10u, 13u, 16u);
const COL_DEGREE = array<u32, 10>(0u, 0u, 0u, 0u, 1u, 1u, 1u, 2u, 2u, 3u);

struct Params {
    samples: u32,
    pairs: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (first image x, y, second image x, y) per pair, normalised by K^-1.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
// Five pair indices per sample in two vec4 (the last three slots unused).
@group(0) @binding(2) var<storage, read> samples: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read_write> hyp: array<vec4<f32>>;

// L1 L2 (quadratic monomials x^2 xy y^2 xz yz z^2 x y z 1).
fn mul_ll(a: vec4<f32>, b: vec4<f32>) -> array<f32, 10> {
    return array<f32, 10>(
        a.x * b.x,
        a.x * b.y + a.y * b.x,
        a.y * b.y,
        a.x * b.z + a.z * b.x,
        a.y * b.z + a.z * b.y,
        a.z * b.z,
        a.x * b.w + a.w * b.x,
        a.y * b.w + a.w * b.y,
        a.z * b.w + a.w * b.z,
        a.w * b.w,
    );
}

// Q L, by columns of (x, y) monomials, each column's z powers ascending (see COL_OFFSET).
fn mul_ql(q: array<f32, 10>, l: vec4<f32>) -> array<f32, 20> {
    return array<f32, 20>(
        q[0] * l.x,
        q[0] * l.y + q[1] * l.x,
        q[1] * l.y + q[2] * l.x,
        q[2] * l.y,
        q[0] * l.w + q[6] * l.x,
        q[0] * l.z + q[3] * l.x,
        q[1] * l.w + q[6] * l.y + q[7] * l.x,
        q[1] * l.z + q[3] * l.y + q[4] * l.x,
        q[2] * l.w + q[7] * l.y,
        q[2] * l.z + q[4] * l.y,
        q[6] * l.w + q[9] * l.x,
        q[3] * l.w + q[6] * l.z + q[8] * l.x,
        q[3] * l.z + q[5] * l.x,
        q[7] * l.w + q[9] * l.y,
        q[4] * l.w + q[7] * l.z + q[8] * l.y,
        q[4] * l.z + q[5] * l.y,
        q[9] * l.w,
        q[8] * l.w + q[9] * l.z,
        q[5] * l.w + q[8] * l.z,
        q[5] * l.z,
    );
}

fn q_sub(a: array<f32, 10>, b: array<f32, 10>) -> array<f32, 10> {
    var o: array<f32, 10>;
    for (var i = 0u; i < 10u; i++) {
        o[i] = a[i] - b[i];
    }
    return o;
}

fn q_add(a: array<f32, 10>, b: array<f32, 10>) -> array<f32, 10> {
    var o: array<f32, 10>;
    for (var i = 0u; i < 10u; i++) {
        o[i] = a[i] + b[i];
    }
    return o;
}

// a + s b.
fn c_axpy(a: array<f32, 20>, s: f32, b: array<f32, 20>) -> array<f32, 20> {
    var o: array<f32, 20>;
    for (var i = 0u; i < 20u; i++) {
        o[i] = a[i] + s * b[i];
    }
    return o;
}

// The ten cubics, set once per sample.
var<private> eqs: array<array<f32, 20>, 10>;

// M at theta, homogenised: column j scaled by cos^(3 - its degree).
fn hidden(theta: f32) -> array<array<f32, 10>, 10> {
    let s = sin(theta);
    let c = cos(theta);
    var sp = array<f32, 4>(1.0, s, s * s, s * s * s);
    var cp = array<f32, 4>(1.0, c, c * c, c * c * c);
    var m: array<array<f32, 10>, 10>;
    for (var r = 0u; r < 10u; r++) {
        for (var j = 0u; j < 10u; j++) {
            let d = COL_DEGREE[j];
            var v = 0.0;
            for (var k = 0u; k <= d; k++) {
                v += eqs[r][COL_OFFSET[j] + k] * sp[k] * cp[d - k];
            }
            m[r][j] = v;
        }
    }
    return m;
}

// det of a 10x10 matrix (Gaussian elimination, partial pivoting).
fn det10(m_in: array<array<f32, 10>, 10>) -> f32 {
    var a = m_in;
    var det = 1.0;
    for (var c = 0u; c < 10u; c++) {
        var p = c;
        for (var r = c + 1u; r < 10u; r++) {
            if (abs(a[r][c]) > abs(a[p][c])) {
                p = r;
            }
        }
        if (a[p][c] == 0.0) {
            return 0.0;
        }
        if (p != c) {
            let t = a[p];
            a[p] = a[c];
            a[c] = t;
            det = -det;
        }
        det *= a[c][c];
        for (var r = c + 1u; r < 10u; r++) {
            let f = a[r][c] / a[c][c];
            for (var k = c; k < 10u; k++) {
                a[r][k] -= f * a[c][k];
            }
        }
    }
    return det;
}

// The null vector of a 10x10 matrix of rank 9 (complete pivoting, back substitution from the
// vanishing pivot), unit length; ok false where the matrix has a lower rank.
struct Null {
    v: array<f32, 10>,
    ok: bool,
}

fn null10(m_in: array<array<f32, 10>, 10>) -> Null {
    var a = m_in;
    var col = array<u32, 10>(0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u);
    var out: Null;
    out.ok = false;
    var scale = 0.0;
    for (var r = 0u; r < 10u; r++) {
        for (var c = 0u; c < 10u; c++) {
            scale = max(scale, abs(a[r][c]));
        }
    }
    if (!(scale > 0.0) || scale > 3.0e38) {
        return out;
    }
    for (var k = 0u; k < 9u; k++) {
        var pr = k;
        var pc = k;
        var best = -1.0;
        for (var r = k; r < 10u; r++) {
            for (var c = k; c < 10u; c++) {
                if (abs(a[r][c]) > best) {
                    best = abs(a[r][c]);
                    pr = r;
                    pc = c;
                }
            }
        }
        if (best <= 1e-7 * scale) {
            return out;
        }
        let t = a[pr];
        a[pr] = a[k];
        a[k] = t;
        if (pc != k) {
            for (var r = 0u; r < 10u; r++) {
                let x = a[r][pc];
                a[r][pc] = a[r][k];
                a[r][k] = x;
            }
            let ci = col[pc];
            col[pc] = col[k];
            col[k] = ci;
        }
        for (var r = k + 1u; r < 10u; r++) {
            let f = a[r][k] / a[k][k];
            for (var c = k; c < 10u; c++) {
                a[r][c] -= f * a[k][c];
            }
        }
    }
    var y: array<f32, 10>;
    y[9] = 1.0;
    for (var k = 8; k >= 0; k--) {
        var s = 0.0;
        for (var c = u32(k) + 1u; c < 10u; c++) {
            s += a[k][c] * y[c];
        }
        y[k] = -s / a[k][k];
    }
    var norm = 0.0;
    for (var k = 0u; k < 10u; k++) {
        norm += y[k] * y[k];
    }
    norm = sqrt(norm);
    for (var k = 0u; k < 10u; k++) {
        out.v[col[k]] = y[k] / norm;
    }
    out.ok = true;
    return out;
}

// The ten cubics at u = (x, y, z) and their gradients: each monomial x^a y^b z^k of a
// column's coefficients (COL_OFFSET, COL_DEGREE; the columns' (a, b) in COL_A, COL_B).
const COL_A = array<u32, 10>(3u, 2u, 1u, 0u, 2u, 1u, 0u, 1u, 0u, 0u);
const COL_B = array<u32, 10>(0u, 1u, 2u, 3u, 0u, 1u, 2u, 0u, 1u, 0u);
const POLISH_STEPS: u32 = 4u;
// The largest |cubic| (equations scaled to a largest coefficient of 1, E to unit norm) of a
// kept root.
const RESIDUAL: f32 = 1e-3;

fn powi(v: f32, n: u32) -> f32 {
    var p = 1.0;
    for (var i = 0u; i < n; i++) {
        p *= v;
    }
    return p;
}

// Gauss-Newton on the ten cubics from u; returns the polished u and the largest |cubic|
// there, E scaled to unit norm (the cubics are homogeneous of degree 3 in E).
fn polish(start: vec3<f32>) -> vec4<f32> {
    var u = start;
    for (var it = 0u; it <= POLISH_STEPS; it++) {
        var jtj = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
        var jtr = vec3<f32>(0.0);
        var worst = 0.0;
        for (var r = 0u; r < 10u; r++) {
            var v = 0.0;
            var g = vec3<f32>(0.0);
            for (var j = 0u; j < 10u; j++) {
                let a = COL_A[j];
                let b = COL_B[j];
                for (var k = 0u; k <= COL_DEGREE[j]; k++) {
                    let coef = eqs[r][COL_OFFSET[j] + k];
                    let px = powi(u.x, a);
                    let py = powi(u.y, b);
                    let pz = powi(u.z, k);
                    v += coef * px * py * pz;
                    if (a > 0u) {
                        g.x += coef * f32(a) * powi(u.x, a - 1u) * py * pz;
                    }
                    if (b > 0u) {
                        g.y += coef * f32(b) * px * powi(u.y, b - 1u) * pz;
                    }
                    if (k > 0u) {
                        g.z += coef * f32(k) * px * py * powi(u.z, k - 1u);
                    }
                }
            }
            worst = max(worst, abs(v));
            jtj += mat3x3<f32>(g * g.x, g * g.y, g * g.z);
            jtr += g * v;
        }
        if (it == POLISH_STEPS) {
            // |E|^2 of E = x X + y Y + z Z + W (an orthonormal basis).
            let e2 = dot(u, u) + 1.0;
            return vec4<f32>(u, worst / (e2 * sqrt(e2)));
        }
        let d = determinant(jtj);
        if (!(abs(d) > 0.0)) {
            return vec4<f32>(u, 1e30);
        }
        // (J^T J)^-1 J^T r by the adjugate.
        let c0 = cross(jtj[1], jtj[2]);
        let c1 = cross(jtj[2], jtj[0]);
        let c2 = cross(jtj[0], jtj[1]);
        let step = (c0 * jtr.x + c1 * jtr.y + c2 * jtr.z) / d;
        u -= step;
    }
    return vec4<f32>(u, 1e30);
}

// det M(theta). (The host evaluates it as a trigonometric polynomial from 11 samples; in
// f32 that polynomial's rounding floor hides sign changes near roots, so here each value is
// a 10x10 elimination of its own.)
fn det_at(theta: f32) -> f32 {
    return det10(hidden(theta));
}

fn write_model(s: u32, slot: u32, e: array<f32, 9>, valid: f32) {
    let o = 3u * (MODELS * s + slot);
    hyp[o] = vec4<f32>(e[0], e[1], e[2], e[3]);
    hyp[o + 1u] = vec4<f32>(e[4], e[5], e[6], e[7]);
    hyp[o + 2u] = vec4<f32>(e[8], 0.0, 0.0, valid);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if (s >= params.samples) {
        return;
    }
    let none = array<f32, 9>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    var found = 0u;
    let i0 = samples[2u * s];
    let i1 = samples[2u * s + 1u];
    let idx = array<u32, 5>(i0.x, i0.y, i0.z, i0.w, i1.x);
    // The 5 x 9 system and its null space by Gauss-Jordan elimination, full pivoting.
    var a: array<array<f32, 9>, 5>;
    var ok = true;
    for (var i = 0u; i < 5u; i++) {
        if (idx[i] >= params.pairs) {
            ok = false;
            break;
        }
        let p = pairs[idx[i]];
        a[i] = array<f32, 9>(p.z * p.x, p.z * p.y, p.z, p.w * p.x, p.w * p.y, p.w, p.x, p.y, 1.0);
    }
    var perm = array<u32, 9>(0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u);
    for (var k = 0u; k < 5u && ok; k++) {
        var pr = k;
        var pc = k;
        var best = -1.0;
        for (var r = k; r < 5u; r++) {
            for (var c = k; c < 9u; c++) {
                if (abs(a[r][c]) > best) {
                    best = abs(a[r][c]);
                    pr = r;
                    pc = c;
                }
            }
        }
        if (best <= 1e-7) {
            ok = false;
            break;
        }
        let t = a[pr];
        a[pr] = a[k];
        a[k] = t;
        if (pc != k) {
            for (var r = 0u; r < 5u; r++) {
                let x = a[r][pc];
                a[r][pc] = a[r][k];
                a[r][k] = x;
            }
            let pi = perm[pc];
            perm[pc] = perm[k];
            perm[k] = pi;
        }
        let inv = 1.0 / a[k][k];
        for (var c = k; c < 9u; c++) {
            a[k][c] *= inv;
        }
        for (var r = 0u; r < 5u; r++) {
            if (r != k) {
                let f = a[r][k];
                for (var c = k; c < 9u; c++) {
                    a[r][c] -= f * a[k][c];
                }
            }
        }
    }
    if (!ok) {
        for (var m = 0u; m < MODELS; m++) {
            write_model(s, m, none, 0.0);
        }
        return;
    }
    // Null vectors: free unknown f set to 1, the pivots' from the reduced rows; then made
    // orthonormal (modified Gram-Schmidt), X, Y, Z, W.
    var basis: array<array<f32, 9>, 4>;
    for (var f = 0u; f < 4u; f++) {
        var v: array<f32, 9>;
        v[perm[5u + f]] = 1.0;
        for (var i = 0u; i < 5u; i++) {
            v[perm[i]] = -a[i][5u + f];
        }
        for (var g = 0u; g < f; g++) {
            var d = 0.0;
            for (var k = 0u; k < 9u; k++) {
                d += v[k] * basis[g][k];
            }
            for (var k = 0u; k < 9u; k++) {
                v[k] -= d * basis[g][k];
            }
        }
        var n = 0.0;
        for (var k = 0u; k < 9u; k++) {
            n += v[k] * v[k];
        }
        n = inverseSqrt(n);
        for (var k = 0u; k < 9u; k++) {
            basis[f][k] = v[k] * n;
        }
    }
    // E's entries as linear polynomials (x, y, z, 1).
    var e: array<vec4<f32>, 9>;
    for (var k = 0u; k < 9u; k++) {
        e[k] = vec4<f32>(basis[0][k], basis[1][k], basis[2][k], basis[3][k]);
    }
    let m0 = q_sub(mul_ll(e[4], e[8]), mul_ll(e[5], e[7]));
    let m1 = q_sub(mul_ll(e[3], e[8]), mul_ll(e[5], e[6]));
    let m2 = q_sub(mul_ll(e[3], e[7]), mul_ll(e[4], e[6]));
    eqs[0] = c_axpy(c_axpy(mul_ql(m0, e[0]), -1.0, mul_ql(m1, e[1])), 1.0, mul_ql(m2, e[2]));
    // E E^T (symmetric) and its trace.
    var eet: array<array<f32, 10>, 9>;
    for (var i = 0u; i < 3u; i++) {
        for (var j = i; j < 3u; j++) {
            var q = mul_ll(e[3u * i], e[3u * j]);
            q = q_add(q, mul_ll(e[3u * i + 1u], e[3u * j + 1u]));
            q = q_add(q, mul_ll(e[3u * i + 2u], e[3u * j + 2u]));
            eet[3u * i + j] = q;
            eet[3u * j + i] = q;
        }
    }
    let tr = q_add(q_add(eet[0], eet[4]), eet[8]);
    for (var i = 0u; i < 3u; i++) {
        for (var j = 0u; j < 3u; j++) {
            var c = mul_ql(tr, e[3u * i + j]);
            for (var k = 0u; k < 3u; k++) {
                c = c_axpy(c, -2.0, mul_ql(eet[3u * i + k], e[3u * k + j]));
            }
            // -(2 E E^T E - tr E): the sign does not move the roots.
            eqs[1u + 3u * i + j] = c;
        }
    }
    // Each equation scaled to a largest coefficient of 1 (det M only scales; f32's
    // elimination is better conditioned).
    for (var r = 0u; r < 10u; r++) {
        var big = 0.0;
        for (var i = 0u; i < 20u; i++) {
            big = max(big, abs(eqs[r][i]));
        }
        if (big > 0.0) {
            for (var i = 0u; i < 20u; i++) {
                eqs[r][i] /= big;
            }
        }
    }
    let step = PI / f32(STEPS);
    var prev_t = 0.0;
    var prev_v = det_at(0.0);
    for (var k = 1; k <= STEPS && found < MODELS; k++) {
        let th = f32(k) * step;
        let v = det_at(th);
        var root = -1.0;
        if (prev_v == 0.0) {
            root = prev_t;
        } else if (sign(prev_v) != sign(v) && v != 0.0) {
            var lo = prev_t;
            var hi = th;
            var flo = prev_v;
            for (var b = 0; b < BISECTIONS; b++) {
                let mid = 0.5 * (lo + hi);
                let fm = det_at(mid);
                if (sign(fm) == sign(flo)) {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            root = 0.5 * (lo + hi);
        }
        prev_t = th;
        prev_v = v;
        if (root < 0.0) {
            continue;
        }
        let c = cos(root);
        let sn = sin(root);
        if (abs(c) < 1e-6) {
            continue;
        }
        let nv = null10(hidden(root));
        if (!nv.ok || abs(nv.v[9]) < 1e-7) {
            continue;
        }
        // v = D v~: x = v~_x / (c v~_1), y likewise, z = s / c; then polished on the ten
        // cubics themselves (f32 leaves the root and the null vector a little off), and
        // dropped where they are not met (a sign change of rounding noise).
        let u = polish(vec3<f32>(nv.v[7] / (c * nv.v[9]), nv.v[8] / (c * nv.v[9]), sn / c));
        if (u.w > RESIDUAL) {
            continue;
        }
        let x = u.x;
        let y = u.y;
        let z = u.z;
        var em: array<f32, 9>;
        var norm = 0.0;
        for (var i = 0u; i < 9u; i++) {
            em[i] = x * basis[0][i] + y * basis[1][i] + z * basis[2][i] + basis[3][i];
            norm += em[i] * em[i];
        }
        norm = sqrt(norm);
        if (!(norm > 0.0) || norm > 3.0e38) {
            continue;
        }
        for (var i = 0u; i < 9u; i++) {
            em[i] /= norm;
        }
        // Two sign changes that polish to one model give it once.
        var seen = false;
        for (var m = 0u; m < found; m++) {
            let o = 3u * (MODELS * s + m);
            let a = array<f32, 9>(hyp[o].x, hyp[o].y, hyp[o].z, hyp[o].w, hyp[o + 1u].x,
                hyp[o + 1u].y, hyp[o + 1u].z, hyp[o + 1u].w, hyp[o + 2u].x);
            var same = 0.0;
            var opposite = 0.0;
            for (var i = 0u; i < 9u; i++) {
                same = max(same, abs(a[i] - em[i]));
                opposite = max(opposite, abs(a[i] + em[i]));
            }
            seen = seen || min(same, opposite) < 1e-4;
        }
        if (seen) {
            continue;
        }
        write_model(s, found, em, 1.0);
        found++;
    }
    for (var m = found; m < MODELS; m++) {
        write_model(s, m, none, 0.0);
    }
}
