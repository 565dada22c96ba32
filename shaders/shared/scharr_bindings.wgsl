// The parameters and bindings of the trackers' Scharr pass (`flow/dense_grad`, one pixel an
// invocation, and `flow/dense_grad_stream`, the CPU shape): the previous frame's Scharr
// gradient divided by 32 (the true derivative; reflect-101) with the pixel itself, and where
// `products` is set the structure tensor's products.
#import border

struct Params {
    width: u32,
    height: u32,
    // 1: also write `tensor`; 0: leave it (it may be a placeholder binding).
    products: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
// (Ix, Iy, I, 0).
@group(0) @binding(2) var<storage, read_write> grad: array<vec4<f32>>;
// (Ix^2, Ix Iy, Iy^2, 0).
@group(0) @binding(3) var<storage, read_write> tensor: array<vec4<f32>>;
