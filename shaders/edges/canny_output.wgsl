// Canny hysteresis, step 3: a strong pixel is an edge (255), and a weak one when its set
// touches a strong pixel (its root is strong or has bit 2), else 0: cv2.Canny's output, as
// floats. An invocation owns one state word (four pixels of a row, see canny_nms) and
// writes its four pixels, as one vec4 where rows start on 16-byte boundaries.

struct Params {
    width: u32,
    height: u32,
    words: u32,
    stride: u32,
    block_rows: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> state: array<u32>;
@group(0) @binding(2) var<storage, read> parent: array<u32>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(64, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let p = params;
    let k = gid.x;
    let y = gid.y;
    if (k >= p.words || y >= p.height) {
        return;
    }
    let word = state[y * p.words + k] & 0x03030303u;
    var v = vec4<f32>(0.0);
    if (word != 0u) {
        for (var q = 0u; q < 4u; q++) {
            let s = (word >> (8u * q)) & 3u;
            if (s == 2u) {
                v[q] = 255.0;
            } else if (s == 1u) {
                let root = parent[y * p.stride + 4u * k + q];
                if (((state[root >> 2u] >> (8u * (root & 3u))) & 6u) != 0u) {
                    v[q] = 255.0;
                }
            }
        }
    }
    let x = 4u * k;
    let i = y * p.width + x;
    if ((p.width & 3u) == 0u) {
        dst[i >> 2u] = v;
    } else {
        for (var q = 0u; q < 4u; q++) {
            if (x + q < p.width) {
                dst[(i + q) >> 2u][(i + q) & 3u] = v[q];
            }
        }
    }
}
