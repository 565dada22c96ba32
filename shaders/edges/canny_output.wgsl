// Canny hysteresis, step 3: a candidate is an edge (255) when its set touches a strong pixel
// (its root's state has bit 2), else 0: cv2.Canny's output, as floats.

struct Params {
    width: u32,
    height: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> state: array<u32>;
@group(0) @binding(2) var<storage, read> parent: array<u32>;
@group(0) @binding(3) var<storage, read_write> dst: array<f32>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = params.width;
    if (gid.x >= w || gid.y >= params.height) {
        return;
    }
    let i = gid.y * w + gid.x;
    var v = 0.0;
    if ((state[i] & 3u) != 0u && (state[parent[i]] & 4u) != 0u) {
        v = 255.0;
    }
    dst[i] = v;
}
