// Dense Lucas-Kanade at one level: every pixel solves its own window, as the sparse tracker
// does for a point. From the flow F it starts with (up-sampled from the coarser level), up to
// `iters` steps F += -(G + lambda I)^-1 b, where G is the window's Gaussian-weighted structure
// tensor (precomputed: it does not depend on F) and b = sum w(y - x) grad I(y) (J(y + F) - I(y))
// over the window shifted by this pixel's own flow. The damping lambda keeps flat windows and
// edges (the aperture problem) near their starting flow; a pixel whose solve wanders farther
// than the window's radius from it keeps the starting flow (it left the basin where the
// linearisation holds). Writes G's smaller eigenvalue as the confidence (third channel).
#import border

struct Params {
    width: u32,
    height: u32,
    r: i32,
    iters: u32,
    sigma: f32,
    eps: f32,
    lambda: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> prev_img: array<f32>;
@group(0) @binding(2) var<storage, read> next_img: array<f32>;
@group(0) @binding(3) var<storage, read> grad: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> tensor: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> flow: array<vec4<f32>>;

fn idx(x: i32, y: i32) -> u32 {
    let xi = border_index(x, i32(params.width), BORDER_REFLECT101);
    let yi = border_index(y, i32(params.height), BORDER_REFLECT101);
    return u32(yi) * params.width + u32(xi);
}

fn next_sample(p: vec2<f32>) -> f32 {
    let q = floor(p);
    let t = p - q;
    let x = i32(q.x);
    let y = i32(q.y);
    return mix(mix(next_img[idx(x, y)], next_img[idx(x + 1, y)], t.x),
               mix(next_img[idx(x, y + 1)], next_img[idx(x + 1, y + 1)], t.x), t.y);
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    let i = gid.y * p.width + gid.x;
    let g = tensor[i];
    let a = g.x + p.lambda;
    let b = g.y;
    let c = g.z + p.lambda;
    let det = a * c - b * b;
    let lmin = 0.5 * ((g.x + g.z) - sqrt((g.x - g.z) * (g.x - g.z) + 4.0 * g.y * g.y));
    let f0 = flow[i].xy;
    var f = f0;
    let x = i32(gid.x);
    let y = i32(gid.y);
    let r = p.r;
    let inv2s2 = 1.0 / (2.0 * p.sigma * p.sigma);
    var wsum = 0.0;
    for (var j = -r; j <= r; j++) {
        for (var k = -r; k <= r; k++) {
            wsum += exp(-f32(j * j + k * k) * inv2s2);
        }
    }
    if (det > 0.0) {
        for (var it = 0u; it < p.iters; it++) {
            var bx = 0.0;
            var by = 0.0;
            for (var j = -r; j <= r; j++) {
                for (var k = -r; k <= r; k++) {
                    let q = idx(x + k, y + j);
                    let wgt = exp(-f32(j * j + k * k) * inv2s2);
                    let diff = next_sample(vec2<f32>(f32(x + k), f32(y + j)) + f) - prev_img[q];
                    let gr = grad[q];
                    bx += wgt * gr.x * diff;
                    by += wgt * gr.y * diff;
                }
            }
            bx /= wsum;
            by /= wsum;
            let d = vec2<f32>(-(c * bx - b * by), -(a * by - b * bx)) / det;
            f += d;
            if (dot(d, d) <= p.eps * p.eps) {
                break;
            }
        }
    }
    let moved = f - f0;
    if (!(dot(moved, moved) <= f32(r * r))) {
        f = f0;
    }
    flow[i] = vec4<f32>(f, lmin, 0.0);
}
