// Median over a (2R+1)^2 window, as cv2.medianBlur (which replicates the border).
// A data-independent selection network of compare-exchanges finds the middle element; on
// vec4 pixels min/max act per component, so each channel gets its own median.
// Specialisation: MEDIAN_R (1 for 3x3, 2 for 5x5).
#import load_src

const SIDE: i32 = 2 * MEDIAN_R + 1;
const COUNT: u32 = u32(SIDE * SIDE);
const MID: u32 = COUNT / 2u;

struct Params {
    img: ImageParams,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let img = params.img;
    if (gid.x >= img.width || gid.y >= img.rows) {
        return;
    }
    let y = img.dst_row0 + gid.y;
    let x = i32(gid.x);
    var v: array<Px, COUNT>;
    var n = 0u;
    // One test for the whole workgroup's footprint keeps the branch uniform.
    let gx = i32(wg.x * 16u);
    let gy = i32(img.dst_row0 + wg.y * 16u);
    if (rect_inside(gx - MEDIAN_R, gy - MEDIAN_R, gx + 16 + MEDIAN_R, gy + 16 + MEDIAN_R)) {
        for (var j = -MEDIAN_R; j <= MEDIAN_R; j++) {
            for (var i = -MEDIAN_R; i <= MEDIAN_R; i++) {
                v[n] = load_inside(x + i, i32(y) + j);
                n++;
            }
        }
    } else {
        for (var j = -MEDIAN_R; j <= MEDIAN_R; j++) {
            for (var i = -MEDIAN_R; i <= MEDIAN_R; i++) {
                v[n] = load_src(x + i, i32(y) + j);
                n++;
            }
        }
    }
    // Partial selection sort: after step i, v[i] holds the (i+1)-th smallest.
    for (var i = 0u; i <= MID; i++) {
        for (var k = i + 1u; k < COUNT; k++) {
            let lo = min(v[i], v[k]);
            let hi = max(v[i], v[k]);
            v[i] = lo;
            v[k] = hi;
        }
    }
    px_store(dst_index(img, gid.x, y), v[MID]);
}
