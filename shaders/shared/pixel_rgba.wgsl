// Pixel type of four-channel f32 images (R, G, B, A); filters act on each channel.
// The importing kernel declares `src` and `dst` as `array<vec4<f32>>`: one pixel an element.
alias Px = vec4<f32>;
// Four horizontally adjacent pixels, the unit of register-blocked kernels; `q[i]` is a Px.
alias Px4 = mat4x4<f32>;
const PX_CHANNELS: u32 = 4u;

fn px_from_vec4(v: vec4<f32>) -> Px {
    return v;
}

// Colour distance used by the bilateral filter: |dR| + |dG| + |dB| as OpenCV (alpha ignored).
fn px_l1(d: Px) -> f32 {
    let a = abs(d.xyz);
    return a.x + a.y + a.z;
}

// The pixel at element index i of the source.
fn px_load(i: u32) -> Px {
    return src[i];
}

// Writes the pixel at element index i of the destination.
fn px_store(i: u32, v: Px) {
    dst[i] = v;
}

// Grey images read four pixels as one vec4; a colour pixel already is one.
fn quad_px(q: vec4<f32>, c: u32) -> Px {
    return q;
}

// Writes four adjacent pixels starting at element index i.
fn px4_store(i: u32, v: Px4) {
    dst[i] = v[0];
    dst[i + 1u] = v[1];
    dst[i + 2u] = v[2];
    dst[i + 3u] = v[3];
}
