// A viewable image of a half spectrum (rfft2 layout) of a `width` x `height` image, centred
// as numpy.fft.fftshift puts it: output (x, y) shows frequency ((x - width / 2) mod width,
// (y - height / 2) mod height); the half that rfft2 leaves out is the conjugate mirror.
//   mode 0: log(1 + |F|)    mode 1: arg F in (-pi, pi]    mode 2: |F|

struct Params {
    width: u32,
    height: u32,
    half: u32,
    mode: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> spec: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    if (gid.x >= p.width || gid.y >= p.height) {
        return;
    }
    var u = (gid.x + p.width - p.width / 2u) % p.width;
    var v = (gid.y + p.height - p.height / 2u) % p.height;
    var conj = false;
    if (u >= p.half) {
        // F(u, v) = conj F(W - u, H - v) for a real image.
        u = p.width - u;
        v = (p.height - v) % p.height;
        conj = true;
    }
    var f = spec[v * p.half + u];
    if (conj) {
        f.y = -f.y;
    }
    var out: f32;
    switch p.mode {
        case 1u: {
            out = atan2(f.y, f.x);
        }
        case 2u: {
            out = length(f);
        }
        default: {
            out = log(1.0 + length(f));
        }
    }
    dst[gid.y * p.width + gid.x] = out;
}
