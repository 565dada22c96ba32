// Dense inverse search, the patch search's parameters, bindings and arithmetic, shared by
// flow/dis_search (CPU shape) and flow/dis_search_group (GPU shape). PSZ (the patch side) is
// a specialisation of both.
//
// A patch of the previous frame with top-left pixel (j, i) (column, row) is matched against
// the next frame moved by its flow u by inverse-compositional Gauss-Newton steps on the
// mean-normalised difference (Kroeger et al. 2016, as OpenCV's DISOpticalFlow): with
// d = J(p + u) - I0(p) over the patch, the sums Gx = sum d Ix, Gy = sum d Iy, Sd = sum d and
// Sd2 = sum d^2 give the step u -= H^-1 (G - Sd (sum grad I0) / n) and the patch's
// mean-normalised SSD Sd2 - Sd^2 / n. H is the Gauss-Newton Hessian of the template's
// unscaled Sobel derivatives (sum of grad I0 grad I0^T, never normalised).

#import border
#import dis_packed

struct Params {
    width: u32,
    height: u32,
    // The patch grid: columns and rows of patches, `stride` pixels apart.
    ws: u32,
    hs: u32,
    stride: u32,
    // Gauss-Newton iterations a patch takes in this pass.
    iters: u32,
    // 1 on the first pass (patches start from the level's dense flow at their centre pixel),
    // else 0 (they start from `src`, the first pass's result).
    first: u32,
    // +1: patch rows top to bottom and left to right; -1: the reverse.
    dir: i32,
    // Patch rows of one stripe (one invocation or workgroup walks a stripe), and stripes.
    stripe_rows: u32,
    stripes: u32,
    // Words of a row of flow/dis_next_bytes's padded next frame (the CPU shape's; 0 on GPUs).
    byte_row_words: u32,
    // The step's damping, per pixel of the patch, in the squared Sobel units of H (0: OpenCV's
    // undamped step).
    damping: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
// (Ix, Iy, I0): the previous frame's Sobel derivatives and the frame, packed (flow/dis_grad).
@group(0) @binding(1) var<storage, read> prev: array<u32>;
// Binding 2, the next frame, is the kernels' own (as floats or as bytes).
// The level's starting flow (the coarser level's, up-sampled), per pixel.
@group(0) @binding(3) var<storage, read> dense: array<vec4<f32>>;
// The first pass's patch flows (read on the second pass).
@group(0) @binding(4) var<storage, read> src: array<vec4<f32>>;
// This pass's patch flows.
@group(0) @binding(5) var<storage, read_write> dst: array<vec4<f32>>;

const PATCH_AREA: f32 = f32(PSZ * PSZ);
const NO_SSD: f32 = 1e10;

// The inverse of the patch Hessian (xx, xy, yy), damped (Tikhonov: the damping times the
// patch area added to the diagonal), as (H11, H12, H22) of the inverse; a determinant below
// 0.001 in magnitude counts as 0.001, as OpenCV's.
fn inverse_hessian(undamped: vec3<f32>) -> vec3<f32> {
    let d = params.damping * PATCH_AREA;
    let h = undamped + vec3<f32>(d, 0.0, d);
    var det = h.x * h.z - h.y * h.y;
    if (abs(det) < 0.001) {
        det = 0.001;
    }
    return vec3<f32>(h.z, -h.y, h.x) / det;
}

// Where the patch at (j, i) reads the next frame for flow u: the top-left pixel (x0, y0) and
// OpenCV's bilinear weights (w00, w01, w10, w11) of the fraction, the position clamped so
// that at least one row and one column of the patch stay over the frame (the rest reads the
// replicated edge).
struct Sample {
    x0: i32,
    y0: i32,
    w: vec4<f32>,
}

fn sample_at(j: i32, i: i32, u: vec2<f32>) -> Sample {
    let hi = vec2<f32>(f32(params.width) - 1.0, f32(params.height) - 1.0);
    let p = clamp(vec2<f32>(f32(j), f32(i)) + u, vec2<f32>(f32(1 - PSZ)), hi);
    let q = floor(p);
    let dj = p.x - q.x;
    let di = p.y - q.y;
    let w = vec4<f32>((1.0 - di) * (1.0 - dj), (1.0 - di) * dj, di * (1.0 - dj), di * dj);
    return Sample(exact_int(q.x), exact_int(q.y), w);
}

// The step and SSD of the sums e = (Gx, Gy, Sd, Sd2) with the template's gradient sums g:
// (dUx, dUy, mean-normalised SSD).
fn normalised(e: vec4<f32>, g: vec2<f32>) -> vec3<f32> {
    let mean = e.z / PATCH_AREA;
    return vec3<f32>(e.x - mean * g.x, e.y - mean * g.y, e.w - e.z * mean);
}

// One Gauss-Newton step from u.
fn step(u: vec2<f32>, ih: vec3<f32>, m: vec3<f32>) -> vec2<f32> {
    return u - vec2<f32>(ih.x * m.x + ih.y * m.y, ih.y * m.x + ih.z * m.y);
}

// The patch's flow after the descent: OpenCV keeps the candidate where the descent went
// farther than the patch side from it.
fn settle(candidate: vec2<f32>, u: vec2<f32>) -> vec2<f32> {
    let moved = u - candidate;
    return select(candidate, u, dot(moved, moved) <= f32(PSZ * PSZ));
}

// One patch's search, a step per evaluation of the patch (the kernels call their `evaluate`
// at one place, since lavapipe compiles every inlined copy): first the candidates (stage 0
// the patch's own flow, then the two neighbours the kernel passes where they exist), then the
// descent (stage 3), whose first step takes the chosen candidate's sums. OpenCV's rule: a
// step is taken, then the descent stops where it did not lower the SSD.
struct Search {
    stage: u32,
    // Where the next evaluation is.
    probe: vec2<f32>,
    // The chosen candidate and its (dUx, dUy, SSD).
    s: vec2<f32>,
    best: vec3<f32>,
    u: vec2<f32>,
    last: f32,
    taken: u32,
}

fn search_start(own: vec2<f32>) -> Search {
    return Search(0u, own, own, vec3<f32>(0.0), own, NO_SSD, 0u);
}

// Takes the step's result m = normalised sums at `probe`; `next` holds the neighbour
// candidates, `has` whether each exists. Returns true when the search is over: the patch's
// flow is then settle(st.s, st.u).
fn search_step(
    st: ptr<function, Search>,
    m: vec3<f32>,
    ih: vec3<f32>,
    next: array<vec2<f32>, 2>,
    has: vec2<bool>,
) -> bool {
    if ((*st).stage < 3u) {
        let take = (*st).stage == 0u || m.z < (*st).best.z;
        (*st).best = select((*st).best, m, take);
        (*st).s = select((*st).s, (*st).probe, take);
        (*st).stage += 1u;
        if ((*st).stage == 1u) {
            if (has.x) {
                (*st).probe = next[0];
                return false;
            }
            (*st).stage = 2u;
        }
        if ((*st).stage == 2u) {
            if (has.y) {
                (*st).probe = next[1];
                return false;
            }
            (*st).stage = 3u;
        }
        if (params.iters == 0u) {
            (*st).u = (*st).s;
            return true;
        }
        (*st).u = step((*st).s, ih, (*st).best);
        (*st).last = (*st).best.z;
        (*st).taken = 1u;
        (*st).probe = (*st).u;
        return (*st).taken >= params.iters;
    }
    (*st).u = step((*st).u, ih, m);
    if (m.z >= (*st).last) {
        return true;
    }
    (*st).last = m.z;
    (*st).taken += 1u;
    (*st).probe = (*st).u;
    return (*st).taken >= params.iters;
}
