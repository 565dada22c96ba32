// Reads the source image at any integer position, applying the border mode.
// The importing kernel declares `src: array<Px>` and a `params` uniform whose `img` field is
// the ImageParams header.
#import image

fn load_src(x: i32, y: i32) -> Px {
    let img = params.img;
    let xi = border_index(x, i32(img.width), img.border);
    let yi = border_index(y, i32(img.height), img.border);
    if (xi < 0 || yi < 0) {
        return px_from_vec4(img.border_value);
    }
    return src[src_index(img, xi, yi)];
}

// Reads a pixel known to lie inside the image: the fast path of workgroups whose whole
// footprint is interior, where border handling would only cost time.
fn load_inside(x: i32, y: i32) -> Px {
    return src[src_index(params.img, x, y)];
}

// Whether the rectangle [x0, x1) x [y0, y1) lies inside the image.
fn rect_inside(x0: i32, y0: i32, x1: i32, y1: i32) -> bool {
    let img = params.img;
    return x0 >= 0 && y0 >= 0 && x1 <= i32(img.width) && y1 <= i32(img.height);
}
