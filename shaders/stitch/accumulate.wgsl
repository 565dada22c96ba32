// Stitching's weighted sum, per pixel of the panorama's canvas: acc += weight * (gain * rgb,
// alpha) and acc_w += weight. The views are opaque and warped with zeros outside, so their
// colours are premultiplied by their alpha (their coverage), which is summed alongside:
// dividing by it at the end (stitch/normalize) keeps the black outside a view out of its
// neighbours, in the feathered average and in every band of a multi-band blend alike.
// Feathering sums the warped views under their warped centre weights; multi-band blending
// sums each Laplacian level under its seam mask's Gaussian level.

struct Params {
    count: u32,
    gain: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> view: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> weight: array<f32>;
@group(0) @binding(3) var<storage, read_write> acc: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> acc_w: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * 256u;
    if (i >= params.count) {
        return;
    }
    let w = weight[i];
    let v = view[i];
    acc[i] += w * vec4<f32>(params.gain * v.rgb, v.a);
    acc_w[i] += w;
}
