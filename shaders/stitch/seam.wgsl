// Seams for multi-band blending, each panorama pixel given to the view whose centre weight is
// highest there (a weighted Voronoi partition, the seam OpenCV's VoronoiSeamFinder draws):
// MODE 0 takes the running maximum, top = max(top, weight), over the views; MODE 1 then writes
// a view's mask, 1 where its weight is positive and reaches the maximum (ties share).

struct Params {
    count: u32,
    mode: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> weight: array<f32>;
@group(0) @binding(2) var<storage, read_write> top: array<f32>;
@group(0) @binding(3) var<storage, read_write> mask: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * 256u;
    if (i >= params.count) {
        return;
    }
    let w = weight[i];
    if (params.mode == 0u) {
        top[i] = max(top[i], w);
    } else {
        mask[i] = select(0.0, 1.0, w > 0.0 && w >= top[i]);
    }
}
