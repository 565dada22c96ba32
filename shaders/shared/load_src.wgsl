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
