// RANSAC for homographies, the hypotheses: one invocation per sample of four point pairs
// solves the homography mapping them exactly, by Hartley's normalisation (both quadruples
// moved to their centroid and scaled to a mean distance of sqrt 2) and the 8x8 system with
// h22 = 1, by Gaussian elimination with partial pivoting. Samples the host found degenerate
// (three collinear points) carry index SKIP; they, and systems whose pivot vanishes, are
// marked invalid. Output per sample: three vec4 (h00 h01 h02 h10 | h11 h12 h20 h21 | h22 0 0
// valid), scaled so that h22 = 1.

struct Params {
    samples: u32,
    pairs: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (source x, source y, destination x, destination y) per pair.
@group(0) @binding(1) var<storage, read> pairs: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> samples: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read_write> hyp: array<vec4<f32>>;

const SKIP: u32 = 0xffffffffu;

fn invalid(s: u32) {
    hyp[3u * s] = vec4<f32>(0.0);
    hyp[3u * s + 1u] = vec4<f32>(0.0);
    hyp[3u * s + 2u] = vec4<f32>(0.0);
}

// Centroid and scale of four points.
fn normaliser(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>, d: vec2<f32>) -> vec3<f32> {
    let m = (a + b + c + d) * 0.25;
    let mean = (length(a - m) + length(b - m) + length(c - m) + length(d - m)) * 0.25;
    var s = 1.0;
    if (mean > 0.0) {
        s = sqrt(2.0) / mean;
    }
    return vec3<f32>(m, s);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if (s >= params.samples) {
        return;
    }
    let idx = samples[s];
    if (idx.x == SKIP) {
        invalid(s);
        return;
    }
    var p: array<vec4<f32>, 4>;
    p[0] = pairs[idx.x];
    p[1] = pairs[idx.y];
    p[2] = pairs[idx.z];
    p[3] = pairs[idx.w];
    let ns = normaliser(p[0].xy, p[1].xy, p[2].xy, p[3].xy);
    let nd = normaliser(p[0].zw, p[1].zw, p[2].zw, p[3].zw);
    // The augmented 8x9 system: for x -> u, [x y 1 0 0 0 -ux -uy | u] and [0 0 0 x y 1 -vx -vy | v].
    var a: array<array<f32, 9>, 8>;
    for (var k = 0u; k < 4u; k++) {
        let q = (p[k].xy - ns.xy) * ns.z;
        let r = (p[k].zw - nd.xy) * nd.z;
        a[2u * k] = array<f32, 9>(q.x, q.y, 1.0, 0.0, 0.0, 0.0, -r.x * q.x, -r.x * q.y, r.x);
        a[2u * k + 1u] = array<f32, 9>(0.0, 0.0, 0.0, q.x, q.y, 1.0, -r.y * q.x, -r.y * q.y, r.y);
    }
    for (var c = 0u; c < 8u; c++) {
        var piv = c;
        for (var r = c + 1u; r < 8u; r++) {
            if (abs(a[r][c]) > abs(a[piv][c])) {
                piv = r;
            }
        }
        if (abs(a[piv][c]) < 1e-6) {
            invalid(s);
            return;
        }
        let row = a[piv];
        a[piv] = a[c];
        a[c] = row;
        for (var r = c + 1u; r < 8u; r++) {
            let f = a[r][c] / a[c][c];
            for (var j = c; j < 9u; j++) {
                a[r][j] -= f * a[c][j];
            }
        }
    }
    var h: array<f32, 9>;
    h[8] = 1.0;
    for (var i = 0u; i < 8u; i++) {
        let r = 7u - i;
        var v = a[r][8];
        for (var j = r + 1u; j < 8u; j++) {
            v -= a[r][j] * h[j];
        }
        h[r] = v / a[r][r];
    }
    // H = Td^-1 Hn Ts, with Ts = [s 0 -s mx; 0 s -s my; 0 0 1] and Td^-1 = [1/t 0 nx; 0 1/t ny; 0 0 1].
    // Hn Ts: column j of Hn scaled by s for j < 2, the last column Hn (-s mx, -s my, 1).
    var m: array<f32, 9>;
    for (var r = 0u; r < 3u; r++) {
        m[3u * r] = h[3u * r] * ns.z;
        m[3u * r + 1u] = h[3u * r + 1u] * ns.z;
        m[3u * r + 2u] = h[3u * r + 2u] - ns.z * (h[3u * r] * ns.x + h[3u * r + 1u] * ns.y);
    }
    var out: array<f32, 9>;
    for (var j = 0u; j < 3u; j++) {
        out[j] = m[j] / nd.z + nd.x * m[6u + j];
        out[3u + j] = m[3u + j] / nd.z + nd.y * m[6u + j];
        out[6u + j] = m[6u + j];
    }
    let z = out[8];
    if (abs(z) < 1e-12) {
        invalid(s);
        return;
    }
    hyp[3u * s] = vec4<f32>(out[0], out[1], out[2], out[3]) / z;
    hyp[3u * s + 1u] = vec4<f32>(out[4], out[5], out[6], out[7]) / z;
    hyp[3u * s + 2u] = vec4<f32>(1.0, 0.0, 0.0, 1.0);
}
