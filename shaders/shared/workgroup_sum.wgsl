// Sums over a workgroup of WG = 64 invocations by a tree in workgroup memory, for the kernels
// that give a workgroup one item (a tracked point, a row of DIS patches). Every invocation
// must call `reduce` in the same order (uniform control flow): each call has barriers.

const WG: u32 = 64u;

var<workgroup> partial: array<vec4<f32>, 64>;
var<workgroup> total: vec4<f32>;

// The sum over the workgroup of every invocation's `v`, the same in all of them.
fn reduce(lane: u32, v: vec4<f32>) -> vec4<f32> {
    partial[lane] = v;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s >>= 1u) {
        if (lane < s) {
            partial[lane] += partial[lane + s];
        }
        workgroupBarrier();
    }
    if (lane == 0u) {
        total = partial[0];
    }
    return workgroupUniformLoad(&total);
}
