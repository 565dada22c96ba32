// Median over a (2R+1)^2 window, as cv2.medianBlur (which replicates the border), for CPU
// adapters: the network of filter/median (shared/median_network.wgsl), without workgroup
// memory. An invocation owns four adjacent columns and BH rows of output and streams its
// source rows down once, keeping the last 2R + 1 rows of its 4 + 2R columns in registers
// (indexed by constants only); each output row runs the network four times. On lavapipe, where
// a barrier switches between the workgroup's fibres and workgroup memory is read lane by lane,
// this reads each source pixel (BH + 2R) / BH times instead of 25 times from the tile.
// Specialisation: MEDIAN_R (1 for 3x3, 2 for 5x5) and BH.
#import load_src
#import median_network

const WIN_W: u32 = 4u + 2u * u32(MEDIAN_R);

struct Params {
    img: ImageParams,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(16, 4)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let img = params.img;
    let cx = 4 * i32(gid.x);
    let y0 = i32(img.dst_row0 + gid.y * BH);
    let end = img.dst_row0 + img.rows;
    if (u32(cx) >= img.width || u32(y0) >= end) {
        return;
    }
    let y1 = min(y0 + i32(BH), i32(end)) + MEDIAN_R;
    let inside = rect_inside(cx - MEDIAN_R, y0 - MEDIAN_R, cx + 4 + MEDIAN_R, y1);
    var rows: array<array<Px, WIN_W>, SIDE>;
    for (var r = 0u; r < BH + 2u * u32(MEDIAN_R); r++) {
        let y = y0 - MEDIAN_R + i32(r);
        if (y >= y1) {
            break;
        }
        for (var j = 0; j + 1 < SIDE; j++) {
            rows[j] = rows[j + 1];
        }
        var row: array<Px, WIN_W>;
        if (inside) {
            for (var i = 0u; i < WIN_W; i++) {
                row[i] = load_inside(cx - MEDIAN_R + i32(i), y);
            }
        } else {
            let yi = border_map(y, img.height, img);
            for (var i = 0u; i < WIN_W; i++) {
                row[i] = load_row(cx - MEDIAN_R + i32(i), yi);
            }
        }
        rows[SIDE - 1] = row;
        if (r + 1u < u32(SIDE)) {
            continue;
        }
        let oy = u32(y - MEDIAN_R);
        for (var q = 0u; q < 4u; q++) {
            var v: array<Px, 25>;
            for (var j = 0u; j < u32(SIDE); j++) {
                for (var i = 0u; i < u32(SIDE); i++) {
                    v[j * u32(SIDE) + i] = rows[j][q + i];
                }
            }
            if (u32(cx) + q < img.width) {
                px_store(dst_index(img, u32(cx) + q, oy), median_window(v));
            }
        }
    }
}
