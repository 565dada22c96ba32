// RANSAC for fundamental matrices, the hypotheses: one invocation per sample of seven point
// pairs solves the 7-point algorithm. Both point sets are normalised (Hartley: centroid 0,
// mean distance sqrt 2); the seven equations p2^T F p1 = 0 are reduced by Gaussian
// elimination with full pivoting, which leaves a pencil F = Fb + a (Fa - Fb) of two null
// vectors; det F = 0 is a cubic in a, its coefficients taken from four values of the
// determinant, its real roots found in closed form and polished by Newton steps. Each root
// gives a model, denormalised (F = T2^T Fn T1) and scaled to unit Frobenius norm.
// Samples the host found degenerate carry index SKIP; they, and eliminations whose pivot
// vanishes, give no model. Output per sample: three models of three vec4 each
// (f00 f01 f02 f10 | f11 f12 f20 f21 | f22 0 0 valid), row-major; unused roots are invalid.

struct Params {
    samples: u32,
    pairs: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (first image x, y, second image x, y) per pair.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
// Seven pair indices per sample in two vec4 (the eighth slot unused).
@group(0) @binding(2) var<storage, read> samples: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read_write> hyp: array<vec4<f32>>;

const SKIP: u32 = 0xffffffffu;
const PI: f32 = 3.14159265358979;

fn write_invalid(s: u32, from_model: u32) {
    for (var m = from_model; m < 3u; m++) {
        let o = 9u * s + 3u * m;
        hyp[o] = vec4<f32>(0.0);
        hyp[o + 1u] = vec4<f32>(0.0);
        hyp[o + 2u] = vec4<f32>(0.0);
    }
}

fn det3(f: array<f32, 9>) -> f32 {
    return f[0] * (f[4] * f[8] - f[5] * f[7]) - f[1] * (f[3] * f[8] - f[5] * f[6])
        + f[2] * (f[3] * f[7] - f[4] * f[6]);
}

fn pencil(fb: array<f32, 9>, d: array<f32, 9>, a: f32) -> array<f32, 9> {
    var f: array<f32, 9>;
    for (var i = 0u; i < 9u; i++) {
        f[i] = fb[i] + a * d[i];
    }
    return f;
}

fn cbrt(x: f32) -> f32 {
    return sign(x) * pow(abs(x), 1.0 / 3.0);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if (s >= params.samples) {
        return;
    }
    let i0 = samples[2u * s];
    let i1 = samples[2u * s + 1u];
    if (i0.x == SKIP) {
        write_invalid(s, 0u);
        return;
    }
    var p: array<vec4<f32>, 7>;
    p[0] = pairs[i0.x];
    p[1] = pairs[i0.y];
    p[2] = pairs[i0.z];
    p[3] = pairs[i0.w];
    p[4] = pairs[i1.x];
    p[5] = pairs[i1.y];
    p[6] = pairs[i1.z];
    // Hartley's normalisation of both point sets.
    var m = vec4<f32>(0.0);
    for (var k = 0u; k < 7u; k++) {
        m += p[k];
    }
    m /= 7.0;
    var dist = vec2<f32>(0.0);
    for (var k = 0u; k < 7u; k++) {
        dist += vec2<f32>(length(p[k].xy - m.xy), length(p[k].zw - m.zw));
    }
    dist /= 7.0;
    if (dist.x <= 0.0 || dist.y <= 0.0) {
        write_invalid(s, 0u);
        return;
    }
    let sc = sqrt(2.0) / dist;
    var a: array<array<f32, 9>, 7>;
    for (var k = 0u; k < 7u; k++) {
        let q = (p[k].xy - m.xy) * sc.x;
        let r = (p[k].zw - m.zw) * sc.y;
        a[k] = array<f32, 9>(r.x * q.x, r.x * q.y, r.x, r.y * q.x, r.y * q.y, r.y, q.x, q.y, 1.0);
    }
    // Elimination with full pivoting: col[j] is the unknown in position j.
    var col = array<u32, 9>(0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u);
    for (var k = 0u; k < 7u; k++) {
        var pr = k;
        var pc = k;
        var best = 0.0;
        for (var r = k; r < 7u; r++) {
            for (var c = k; c < 9u; c++) {
                let v = abs(a[r][col[c]]);
                if (v > best) {
                    best = v;
                    pr = r;
                    pc = c;
                }
            }
        }
        if (best < 1e-5) {
            write_invalid(s, 0u);
            return;
        }
        let row = a[pr];
        a[pr] = a[k];
        a[k] = row;
        let t = col[pc];
        col[pc] = col[k];
        col[k] = t;
        let pivot = a[k][col[k]];
        for (var r = k + 1u; r < 7u; r++) {
            let f = a[r][col[k]] / pivot;
            for (var j = k; j < 9u; j++) {
                a[r][col[j]] -= f * a[k][col[j]];
            }
        }
    }
    // The two null vectors: one free unknown 1, the other 0, the rest by back substitution.
    var fa: array<f32, 9>;
    var fb: array<f32, 9>;
    for (var v = 0u; v < 2u; v++) {
        var x: array<f32, 9>;
        x[col[7]] = select(0.0, 1.0, v == 0u);
        x[col[8]] = select(1.0, 0.0, v == 0u);
        for (var i = 0u; i < 7u; i++) {
            let r = 6u - i;
            var acc = 0.0;
            for (var j = r + 1u; j < 9u; j++) {
                acc += a[r][col[j]] * x[col[j]];
            }
            x[col[r]] = -acc / a[r][col[r]];
        }
        if (v == 0u) {
            fa = x;
        } else {
            fb = x;
        }
    }
    var d: array<f32, 9>;
    for (var i = 0u; i < 9u; i++) {
        d[i] = fa[i] - fb[i];
    }
    // det(Fb + a D) = c3 a^3 + c2 a^2 + c1 a + c0 from its values at 0, 1, -1, 2.
    let v0 = det3(fb);
    let v1 = det3(pencil(fb, d, 1.0));
    let vm = det3(pencil(fb, d, -1.0));
    let v2 = det3(pencil(fb, d, 2.0));
    var c2 = (v1 + vm) * 0.5 - v0;
    var c3 = (v2 - v0 - 4.0 * c2 - (v1 - vm)) / 6.0;
    var c1 = (v1 - vm) * 0.5 - c3;
    var c0 = v0;
    let scale = max(max(abs(c3), abs(c2)), max(abs(c1), abs(c0)));
    if (!(scale > 0.0)) {
        write_invalid(s, 0u);
        return;
    }
    c3 /= scale;
    c2 /= scale;
    c1 /= scale;
    c0 /= scale;
    var roots: array<f32, 3>;
    var n = 0u;
    if (abs(c3) < 1e-6) {
        // A quadratic (or a line).
        if (abs(c2) < 1e-6) {
            if (abs(c1) >= 1e-6) {
                roots[0] = -c0 / c1;
                n = 1u;
            }
        } else {
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if (disc >= 0.0) {
                let q = -0.5 * (c1 + select(-1.0, 1.0, c1 >= 0.0) * sqrt(disc));
                roots[0] = q / c2;
                n = 1u;
                if (q != 0.0) {
                    roots[1] = c0 / q;
                    n = 2u;
                }
            }
        }
    } else {
        let aa = c2 / c3;
        let bb = c1 / c3;
        let cc = c0 / c3;
        let pp = bb - aa * aa / 3.0;
        let qq = 2.0 * aa * aa * aa / 27.0 - aa * bb / 3.0 + cc;
        let shift = -aa / 3.0;
        let disc = qq * qq * 0.25 + pp * pp * pp / 27.0;
        if (disc > 0.0) {
            let r = sqrt(disc);
            roots[0] = cbrt(-qq * 0.5 + r) + cbrt(-qq * 0.5 - r) + shift;
            n = 1u;
        } else if (pp == 0.0) {
            roots[0] = shift;
            n = 1u;
        } else {
            let mm = 2.0 * sqrt(-pp / 3.0);
            let theta = acos(clamp(3.0 * qq / (pp * mm), -1.0, 1.0)) / 3.0;
            for (var k = 0u; k < 3u; k++) {
                roots[k] = mm * cos(theta - 2.0 * PI * f32(k) / 3.0) + shift;
            }
            n = 3u;
        }
    }
    for (var k = 0u; k < n; k++) {
        var r = roots[k];
        for (var it = 0u; it < 2u; it++) {
            let f = ((c3 * r + c2) * r + c1) * r + c0;
            let df = (3.0 * c3 * r + 2.0 * c2) * r + c1;
            if (df != 0.0) {
                r -= f / df;
            }
        }
        let fn_ = pencil(fb, d, r);
        // M = Fn T1: columns 0, 1 scaled by s1, column 2 less s1 (mx1 col0 + my1 col1).
        var mt: array<f32, 9>;
        for (var row = 0u; row < 3u; row++) {
            let f0 = fn_[3u * row];
            let f1 = fn_[3u * row + 1u];
            mt[3u * row] = f0 * sc.x;
            mt[3u * row + 1u] = f1 * sc.x;
            mt[3u * row + 2u] = fn_[3u * row + 2u] - sc.x * (m.x * f0 + m.y * f1);
        }
        // F = T2^T M: rows 0, 1 scaled by s2, row 2 less s2 (mx2 row0 + my2 row1).
        var f: array<f32, 9>;
        for (var c = 0u; c < 3u; c++) {
            f[c] = mt[c] * sc.y;
            f[3u + c] = mt[3u + c] * sc.y;
            f[6u + c] = mt[6u + c] - sc.y * (m.z * mt[c] + m.w * mt[3u + c]);
        }
        var norm = 0.0;
        for (var i = 0u; i < 9u; i++) {
            norm += f[i] * f[i];
        }
        let o = 9u * s + 3u * k;
        if (!(norm > 0.0) || norm > 3.0e38) {
            hyp[o] = vec4<f32>(0.0);
            hyp[o + 1u] = vec4<f32>(0.0);
            hyp[o + 2u] = vec4<f32>(0.0);
            continue;
        }
        let inv = inverseSqrt(norm);
        hyp[o] = vec4<f32>(f[0], f[1], f[2], f[3]) * inv;
        hyp[o + 1u] = vec4<f32>(f[4], f[5], f[6], f[7]) * inv;
        hyp[o + 2u] = vec4<f32>(f[8] * inv, 0.0, 0.0, 1.0);
    }
    write_invalid(s, n);
}
