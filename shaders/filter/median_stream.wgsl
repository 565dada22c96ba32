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
        // Loops over the window are unrolled (#unroll) so that every index is a literal and
        // the window stays in registers.
#unroll j 2 * MEDIAN_R
        rows[{j}] = rows[{j + 1}];
#end_unroll
        var row: array<Px, WIN_W>;
        if (inside) {
#unroll i 4 + 2 * MEDIAN_R
            row[{i}] = load_inside(cx - MEDIAN_R + {i}, y);
#end_unroll
        } else {
            let yi = border_map(y, img.height, img);
#unroll i 4 + 2 * MEDIAN_R
            row[{i}] = load_row(cx - MEDIAN_R + {i}, yi);
#end_unroll
        }
        rows[SIDE - 1] = row;
        if (r + 1u < u32(SIDE)) {
            continue;
        }
        let oy = u32(y - MEDIAN_R);
#unroll q 4
        {
            var v: array<Px, 25>;
#unroll j 2 * MEDIAN_R + 1
#unroll i 2 * MEDIAN_R + 1
            v[{j * (2 * MEDIAN_R + 1) + i}] = rows[{j}][{q + i}];
#end_unroll
#end_unroll
            if (u32(cx) + {q}u < img.width) {
                px_store(dst_index(img, u32(cx) + {q}u, oy), median_window(v));
            }
        }
#end_unroll
    }
}
