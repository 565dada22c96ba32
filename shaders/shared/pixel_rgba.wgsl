// Pixel type of four-channel f32 images (R, G, B, A); filters act on each channel.
alias Px = vec4<f32>;
const PX_CHANNELS: u32 = 4u;

fn px_from_vec4(v: vec4<f32>) -> Px {
    return v;
}

// Colour distance used by the bilateral filter: |dR| + |dG| + |dB| as OpenCV (alpha ignored).
fn px_l1(d: Px) -> f32 {
    let a = abs(d.xyz);
    return a.x + a.y + a.z;
}

// Four horizontally adjacent pixels, the unit of register-blocked kernels; `q[i]` is a Px.
alias Px4 = mat4x4<f32>;

