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
        var v: array<f32, 9>;
        var n = 0u;
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let x = i32(gid.x) + dx;
                let y = i32(gid.y) + dy;
                if (x >= 0 && y >= 0 && x < i32(p.width) && y < i32(p.height)) {
                    let s = disp_l[u32(y) * p.width + u32(x)];
                    if (!is_pos_inf(s)) {
                        v[n] = s;
                        n += 1u;
                    }
                }
            }
        }
        // Insertion sort of at most nine values.
        for (var a = 1u; a < n; a++) {
            let key = v[a];
            var b = a;
            while (b > 0u && v[b - 1u] > key) {
                v[b] = v[b - 1u];
                b -= 1u;
            }
            v[b] = key;
        }
        d = v[n / 2u];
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
