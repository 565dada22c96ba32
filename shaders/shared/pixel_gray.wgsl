// Pixel type of single-channel f32 images.
alias Px = f32;
const PX_CHANNELS: u32 = 1u;

fn px_from_vec4(v: vec4<f32>) -> Px {
    return v.x;
}

// Colour distance used by the bilateral filter (OpenCV: the sum of absolute differences).
fn px_l1(d: Px) -> f32 {
    return abs(d);
}

// Four horizontally adjacent pixels, the unit of register-blocked kernels; `q[i]` is a Px.
alias Px4 = vec4<f32>;

