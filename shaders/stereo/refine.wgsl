// Stereo post-processing per pixel: the median of the valid disparities in the 3x3
// neighbourhood (a valid centre only; the upper median of an even count), then the
// left-right check: the right view's disparity at x - round(d) must agree with round(d)
// within `lr_max`. Invalid disparities are +inf.

struct Params {
    width: u32,
    height: u32,
    median: u32,
    lr_check: u32,
    lr_max: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> disp_l: array<f32>;
@group(0) @binding(2) var<storage, read> disp_r: array<f32>;
@group(0) @binding(3) var<storage, read_write> dst: array<f32>;

#import float_bits

fn exchange(v: ptr<function, array<f32, 9>>, a: u32, b: u32) {
    let lo = min((*v)[a], (*v)[b]);
    (*v)[b] = max((*v)[a], (*v)[b]);
    (*v)[a] = lo;
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    let i = gid.y * p.width + gid.x;
    var d = disp_l[i];
    if (is_pos_inf(d)) {
        dst[i] = f32_inf();
        return;
    }
    if (p.median != 0u) {
        // The 3x3 neighbourhood with missing and invalid neighbours as +inf, sorted by a
        // network of 25 compare-exchanges (every index a literal once inlined: no per-lane
        // array), so that the n valid values come first and the upper median is v[n / 2].
        var v: array<f32, 9>;
        var n = 0u;
#unroll k 9
        {
            let x = i32(gid.x) + {k % 3 - 1};
            let y = i32(gid.y) + {k / 3 - 1};
            var s = f32_inf();
            if (x >= 0 && y >= 0 && x < i32(p.width) && y < i32(p.height)) {
                s = disp_l[u32(y) * p.width + u32(x)];
            }
            n += select(1u, 0u, is_pos_inf(s));
            v[{k}] = s;
        }
#end_unroll
        exchange(&v, 0u, 1u);
        exchange(&v, 3u, 4u);
        exchange(&v, 6u, 7u);
        exchange(&v, 1u, 2u);
        exchange(&v, 4u, 5u);
        exchange(&v, 7u, 8u);
        exchange(&v, 0u, 1u);
        exchange(&v, 3u, 4u);
        exchange(&v, 6u, 7u);
        exchange(&v, 0u, 3u);
        exchange(&v, 3u, 6u);
        exchange(&v, 0u, 3u);
        exchange(&v, 1u, 4u);
        exchange(&v, 4u, 7u);
        exchange(&v, 1u, 4u);
        exchange(&v, 2u, 5u);
        exchange(&v, 5u, 8u);
        exchange(&v, 2u, 5u);
        exchange(&v, 1u, 3u);
        exchange(&v, 5u, 7u);
        exchange(&v, 2u, 6u);
        exchange(&v, 4u, 6u);
        exchange(&v, 2u, 4u);
        exchange(&v, 2u, 3u);
        exchange(&v, 5u, 6u);
        let half = n / 2u;
        d = v[0];
#unroll k 4
        d = select(d, v[{k + 1}], half == {k + 1}u);
#end_unroll
    }
    if (p.lr_check != 0u) {
        let di = round(d);
        let xr = i32(gid.x) - i32(di);
        var ok = false;
        if (xr >= 0 && xr < i32(p.width)) {
            let r = disp_r[gid.y * p.width + u32(xr)];
            ok = r >= -0.5 && abs(r - di) <= p.lr_max;
        }
        if (!ok) {
            d = f32_inf();
        }
    }
    dst[i] = d;
}
