// The variational refinement of dense inverse search (OpenCV's VariationalRefinement, after
// Brox et al. 2004): the increment dW of a flow W that minimises, linearised once about W,
// delta Psi(E_I) + gamma Psi(E_G) + alpha Psi(E_S) with Psi(s^2) = sqrt(s^2 + eps^2), E_I the
// normalised brightness constancy, E_G the normalised gradient constancy and E_S the
// smoothness of W + dW. Shared by the four flow/var_* kernels: the size, and reads with the
// edge replicated.

struct Size {
    width: u32,
    height: u32,
}

fn clamped(x: i32, y: i32, size: Size) -> u32 {
    return u32(clamp(y, 0, i32(size.height) - 1)) * size.width
        + u32(clamp(x, 0, i32(size.width) - 1));
}
