// Reads the source image at any integer position, applying the border mode.
// The importing kernel declares `src: array<vec4<f32>>` (see the pixel types) and a `params` uniform whose `img` field is
// the ImageParams header.
#import image

fn load_src(x: i32, y: i32) -> Px {
    return load_row(x, border_map(y, params.img.height, params.img));
}

// As load_src, on a row already mapped by border_index (-1: the constant border), so that a
// kernel reading many pixels of one row maps the row once.
fn load_row(x: i32, yi: i32) -> Px {
    let img = params.img;
    let xi = border_map(x, img.width, img);
    if (xi < 0 || yi < 0) {
        return px_from_vec4(img.border_value);
    }
    return px_load(src_index(img, xi, yi));
}

// Reads a pixel known to lie inside the image: the fast path of workgroups whose whole
// footprint is interior, where border handling would only cost time.
fn load_inside(x: i32, y: i32) -> Px {
    return px_load(src_index(params.img, x, y));
}

// Whether the rectangle [x0, x1) x [y0, y1) lies inside the image.
fn rect_inside(x0: i32, y0: i32, x1: i32, y1: i32) -> bool {
    let img = params.img;
    return x0 >= 0 && y0 >= 0 && x1 <= i32(img.width) && y1 <= i32(img.height);
}

// Stores the four outputs of columns x..x+3 of row y, as one write where the layout allows.
fn store4(x: u32, y: u32, v: Px4) {
    let img = params.img;
    let i = dst_index(img, x, y);
    if (x + 3u < img.width && (PX_CHANNELS == 4u || (img.flags & FLAG_QUAD_ROWS) != 0u)) {
        px4_store(i, v);
    } else {
        for (var q = 0u; q < 4u; q++) {
            if (x + q < img.width) {
                px_store(i + q, v[q]);
            }
        }
    }
}
