// Direct cross-correlation for small templates: cc(x, y) = sum over the template of
// t(i, j) * (img(x + i, y + j) - bias), for every (x, y) where the template fits. A workgroup
// computes a 16x16 block of outputs from the image block and the template staged in
// workgroup memory (templates up to 32x32).

struct Params {
    img_w: u32,
    img_h: u32,
    out_w: u32,
    out_h: u32,
    t_w: u32,
    t_h: u32,
    bias: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> img: array<f32>;
@group(0) @binding(2) var<storage, read> templ: array<f32>;
@group(0) @binding(3) var<storage, read_write> dst: array<f32>;

const TILE: u32 = 16u;
const MAX_T: u32 = 32u;
const IN_S: u32 = TILE + MAX_T - 1u;

var<workgroup> tile_img: array<f32, IN_S * IN_S>;
var<workgroup> tile_t: array<f32, MAX_T * MAX_T>;

@compute @workgroup_size(16, 16)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
    @builtin(local_invocation_id) lid: vec3<u32>,
) {
    let p = params;
    let x0 = wg.x * TILE;
    let y0 = wg.y * TILE;
    let sw = TILE + p.t_w - 1u;
    let sh = TILE + p.t_h - 1u;
    for (var i = li; i < sw * sh; i += 256u) {
        let x = min(x0 + i % sw, p.img_w - 1u);
        let y = min(y0 + i / sw, p.img_h - 1u);
        tile_img[i] = img[y * p.img_w + x] - p.bias;
    }
    for (var i = li; i < p.t_w * p.t_h; i += 256u) {
        tile_t[i] = templ[i];
    }
    workgroupBarrier();
    let ox = x0 + lid.x;
    let oy = y0 + lid.y;
    if (ox >= p.out_w || oy >= p.out_h) {
        return;
    }
    var acc = 0.0;
    for (var j = 0u; j < p.t_h; j++) {
        let row = (lid.y + j) * sw + lid.x;
        let trow = j * p.t_w;
        var racc = 0.0;
        for (var i = 0u; i < p.t_w; i++) {
            racc += tile_t[trow + i] * tile_img[row + i];
        }
        acc += racc;
    }
    dst[oy * p.out_w + ox] = acc;
}
