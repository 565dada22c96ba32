// Dense Lucas-Kanade, one iteration, second half: the window means of dense_rows' row means
// (a running sum down each column or a segment of it, as dense_rows along rows), then each
// pixel's solve,
// F' = (G + lambda I)^-1 (S + lambda F), with G the window's mean structure tensor and S the
// window's mean term. The damping lambda keeps flat windows and edges (the aperture problem)
// near their flow. A pixel whose flow wanders farther than the window's radius from the
// level's starting flow F0 goes back to F0 (it left the basin where the linearisation holds).
// Writes G's smaller eigenvalue as the confidence (third channel).
#import border

struct Params {
    width: u32,
    height: u32,
    r: i32,
    lambda: f32,
    // Rows per invocation, segments per column, and invocations per row of the dispatch grid.
    seg: u32,
    segments: u32,
    grid_x: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rows: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> tensor: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> start: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> flow: array<vec4<f32>>;

const RESTART: i32 = 64;

fn row_mean(x: u32, yv: i32) -> vec2<f32> {
    let y = border_index(yv, i32(params.height), BORDER_REFLECT101);
    return rows[u32(y) * params.width + x];
}

fn solve(i: u32, s: vec2<f32>) {
    let g = tensor[i];
    let l = params.lambda;
    let a = g.x + l;
    let b = g.y;
    let c = g.z + l;
    let det = a * c - b * b;
    let f0 = start[i].xy;
    let rhs = s + l * flow[i].xy;
    var f = vec2<f32>(c * rhs.x - b * rhs.y, a * rhs.y - b * rhs.x) / det;
    let moved = f - f0;
    if (!(det > 0.0) || !(dot(moved, moved) <= f32(params.r * params.r))) {
        f = f0;
    }
    let lmin = 0.5 * ((g.x + g.z) - sqrt((g.x - g.z) * (g.x - g.z) + 4.0 * g.y * g.y));
    flow[i] = vec4<f32>(f, lmin, 0.0);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    // Neighbouring columns are neighbouring invocations (coalesced); a column's segments
    // follow each other `width` invocations apart.
    let t = gid.y * params.grid_x + gid.x;
    if (t >= params.width * params.segments) {
        return;
    }
    let part = t / params.width;
    let x = t - part * params.width;
    let y0 = i32(part * params.seg);
    let r = params.r;
    let n = 2 * r + 1;
    let inv = 1.0 / f32(n);
    let h = min(i32(params.height), y0 + i32(params.seg));
    var ring: array<vec2<f32>, 64>;
    var sum = vec2<f32>(0.0);
    for (var k = -r; k <= r; k++) {
        let v = row_mean(x, y0 + k);
        ring[k + r] = v;
        sum += v;
    }
    solve(u32(y0) * params.width + x, sum * inv);
    var slot = n - 1;
    var restart = RESTART;
    for (var y = y0 + 1; y < h; y++) {
        slot = select(slot + 1, 0, slot + 1 == n);
        let v = row_mean(x, y + r);
        sum += v - ring[slot];
        ring[slot] = v;
        restart -= 1;
        if (restart == 0) {
            restart = RESTART;
            sum = vec2<f32>(0.0);
            for (var k = 0; k < n; k++) {
                sum += ring[k];
            }
        }
        solve(u32(y) * params.width + x, sum * inv);
    }
}
