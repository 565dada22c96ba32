// Gradient magnitude and orientation from the two derivative images, pixel by pixel:
//   mode 0: sqrt(dx^2 + dy^2) (cv2.magnitude)      mode 1: |dx| + |dy|
//   mode 2: atan2(dy, dx) in radians, in [0, 2 pi) mode 3: the same in degrees, [0, 360)
// (cv2.phase's range; OpenCV's approximate atan is good to about 0.3 degrees, this is atan2.)

struct Params {
    count: u32,
    row_stride: u32,
    mode: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> gx: array<f32>;
@group(0) @binding(2) var<storage, read> gy: array<f32>;
@group(0) @binding(3) var<storage, read_write> dst: array<f32>;

const TWO_PI: f32 = 6.283185307179586;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_stride + gid.x;
    if (gid.x >= params.row_stride || i >= params.count) {
        return;
    }
    let x = gx[i];
    let y = gy[i];
    var out: f32;
    switch params.mode {
        case 1u: {
            out = abs(x) + abs(y);
        }
        case 2u, 3u: {
            var a = atan2(y, x);
            if (a < 0.0) {
                a += TWO_PI;
            }
            // Rounding can land exactly on 2 pi; the range is half-open.
            if (a >= TWO_PI) {
                a = 0.0;
            }
            out = select(a, a * 57.29577951308232, params.mode == 3u);
        }
        default: {
            out = sqrt(x * x + y * y);
        }
    }
    dst[i] = out;
}
