// Pixel type of single-channel f32 images.
//
// Grey images are bound as arrays of vec4 (four adjacent pixels of a row in one element), so
// that kernels can move four pixels per memory operation where rows allow it (width a multiple
// of 4); single pixels are components of those elements. The importing kernel declares
// `src` and `dst` as `array<vec4<f32>>`.
alias Px = f32;
// Four horizontally adjacent pixels, the unit of register-blocked kernels; `q[i]` is a Px.
alias Px4 = vec4<f32>;
const PX_CHANNELS: u32 = 1u;

fn px_from_vec4(v: vec4<f32>) -> Px {
    return v.x;
}

// Colour distance used by the bilateral filter (OpenCV: the sum of absolute differences).
fn px_l1(d: Px) -> f32 {
    return abs(d);
}

// The pixel at element index i of the source.
fn px_load(i: u32) -> Px {
    return src[i >> 2u][i & 3u];
}

// Writes the pixel at element index i of the destination.
fn px_store(i: u32, v: Px) {
    dst[i >> 2u][i & 3u] = v;
}

// Pixel c of a vec4 read from the source.
fn quad_px(q: vec4<f32>, c: u32) -> Px {
    return q[c];
}

// Writes four pixels starting at element index i, which must be a multiple of 4.
fn px4_store(i: u32, v: Px4) {
    dst[i >> 2u] = v;
}
