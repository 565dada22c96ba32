// Semi-global matching, the CPU shape's last direction and the choice in one: an invocation
// walks one core row from right to left (direction (-1, 0)), carries its path costs in
// registers (`shared/sgm_recurrence.wgsl`), adds the planes the other PATHS - 1 directions
// left (`stereo/aggregate` with BYTES = 1: L - min L as bytes, then min L) to get S at each
// pixel without storing it, and chooses there as `stereo/select` does: the disparity of least
// S (winner takes all), refined to subpixel, refused when not unique or when its right pixel
// does not exist (+inf), and the right view's integer disparity, min over d of
// S(xr + d_min + d, d), for the left-right check (-1: none).
//
// Keys S << 10 | d have as their minimum the least cost and, among equal costs, the least
// disparity, as a serial scan finds. right[k] holds the best key so far of right pixel
// x - d_min - k, which left pixel x reaches at disparity k; walking left, each step shifts
// them one place down, and right pixel x - d_min, reached last at disparity 0, is complete.
//
// The planes lie two to a binding (`planes0` .. `planes3`, the last bindings), each
// `plane_vec4s` long; a binding past the last plane is not used by the specialisation's code
// and not bound. Up to 8 storage bindings in all, the default limit.

struct Params {
    width: u32,
    // First row of the band (the planes' row 0), first core row, core rows.
    y0: u32,
    core_y0: u32,
    core_rows: u32,
    d_min: i32,
    num_d: u32,
    p1: u32,
    p2: u32,
    p2_gradient: u32,
    // 0 none, 1 parabola, 2 equiangular.
    subpixel: u32,
    uniqueness: f32,
    plane_vec4s: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> costs: array<vec4<u32>>;
@group(0) @binding(2) var<storage, read> img_l: array<f32>;
@group(0) @binding(3) var<storage, read_write> disp_l: array<f32>;
@group(0) @binding(4) var<storage, read_write> disp_r: array<f32>;
@group(0) @binding(5) var<storage, read> planes0: array<vec4<u32>>;
@group(0) @binding(6) var<storage, read> planes1: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read> planes2: array<vec4<u32>>;
@group(0) @binding(8) var<storage, read> planes3: array<vec4<u32>>;

const PLANE_VEC4S: u32 = MAX_D / 16u + 1u;

#import sgm_recurrence
#import sgm_pick

@compute @workgroup_size(16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.core_rows) {
        return;
    }
    let y = p.core_y0 + gid.x;
    let band_row = y - p.y0;
    let w = i32(p.width);
    var prev: array<u32, MAX_D + 2>;
    var cur: array<u32, MAX_D + 2>;
    prev[0] = BIG;
    prev[MAX_D + 1u] = BIG;
    cur[0] = BIG;
    cur[MAX_D + 1u] = BIG;
    var prev_min = 0u;
    var last_v = 0.0;
    var first_pixel = true;
    var s: array<u32, MAX_D>;
    var right: array<u32, MAX_D>;
#unroll d MAX_D
    right[{d}] = NONE;
#end_unroll
    // Right pixels that no left pixel reaches (d_min > 0).
    for (var xr = max(w - p.d_min, 0); xr < w; xr++) {
        disp_r[y * p.width + u32(xr)] = -1.0;
    }
    // The last steps, left of the image, complete the right pixels down to 0.
    for (var xi = w - 1; xi >= min(0, p.d_min); xi--) {
        if (xi >= 0) {
            let x = u32(xi);
            let v = img_l[y * p.width + x];
            var p2 = p.p2;
            if (p.p2_gradient != 0u && !first_pixel) {
                let step = u32(abs(v - last_v));
                p2 = max(p.p1, p.p2 / max(step, 1u));
            }
            let band_pixel = band_row * p.width + x;
            let new_min = path_step(&prev, &cur, band_pixel * COST_VEC4S, p.p1, prev_min, prev_min + p2);
            // S: this direction, every other one's bytes, and the sum of their minima. The
            // bytes of a word are summed over the planes two at a time, in 16-bit halves (at
            // most 7 x 255 each), and split once.
            var base = 0u;
            var even: array<u32, MAX_D / 4>;
            var odd: array<u32, MAX_D / 4>;
#unroll k PATHS - 1
            {
                let at = {k % 2}u * p.plane_vec4s + band_pixel * PLANE_VEC4S;
#unroll g MAX_D / 16
                {
                    let words = planes{k / 2}[at + {g}u];
#unroll c 4
                    even[{4 * g + c}] += words[{c}] & 0x00ff00ffu;
                    odd[{4 * g + c}] += (words[{c}] >> 8u) & 0x00ff00ffu;
#end_unroll
                }
#end_unroll
                base += planes{k / 2}[at + MAX_D / 16u].x;
            }
#end_unroll
#unroll q MAX_D / 4
            s[{4 * q}] = cur[{4 * q + 1}] + base + (even[{q}] & 0xffffu);
            s[{4 * q + 1}] = cur[{4 * q + 2}] + base + (odd[{q}] & 0xffffu);
            s[{4 * q + 2}] = cur[{4 * q + 3}] + base + (even[{q}] >> 16u);
            s[{4 * q + 3}] = cur[{4 * q + 4}] + base + (odd[{q}] >> 16u);
#end_unroll
            let result = choose_left(&s, x);
            disp_l[y * p.width + x] = result;
#unroll k MAX_D - 1
            right[{k}] = min(right[{k + 1}], select(NONE, (s[{k}] << 10u) | {k}u, {k}u < NUM_D));
#end_unroll
            right[MAX_D - 1u] = select(NONE, (s[MAX_D - 1u] << 10u) | (MAX_D - 1u), MAX_D - 1u < NUM_D);
#unroll d MAX_D
            prev[{d + 1}] = cur[{d + 1}];
#end_unroll
            prev_min = new_min;
            last_v = v;
            first_pixel = false;
        } else {
#unroll k MAX_D - 1
            right[{k}] = right[{k + 1}];
#end_unroll
            right[MAX_D - 1u] = NONE;
        }
        // Right pixel x - d_min has had all its candidates.
        let xr = xi - p.d_min;
        if (xr >= 0 && xr < w) {
            let key = right[0];
            disp_r[y * p.width + u32(xr)] = select(f32(p.d_min + i32(key & 1023u)), -1.0, key == NONE);
        }
    }
}
