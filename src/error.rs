//! Typed errors. Every message says what was wrong and, where there is one, what to do.

use std::path::PathBuf;

/// The result type of every fallible gpucv call.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// No adapter with compute shaders was found.
    #[error("no GPU adapter with compute shaders was found{detail}; on Debian/Ubuntu install the software Vulkan driver with `apt-get install mesa-vulkan-drivers libvulkan1` (or a vendor GPU driver)")]
    NoAdapter {
        /// Extra context (which backends or names were tried).
        detail: String,
    },
    /// `WGPU_ADAPTER_NAME` named an adapter that does not exist.
    #[error("WGPU_ADAPTER_NAME={wanted:?} matches no adapter; available: {available}")]
    AdapterNotFound {
        /// The requested name.
        wanted: String,
        /// The adapters that exist.
        available: String,
    },
    /// The device request failed.
    #[error("could not open the GPU device: {0}")]
    Device(String),
    /// A shader failed to parse or validate.
    #[error("shader {kernel} ({location}): {message}")]
    Shader {
        /// Kernel name, e.g. `filter/separable`.
        kernel: String,
        /// `file:line` of the error in the original WGSL source.
        location: String,
        /// naga's message.
        message: String,
    },
    /// The GPU reported an error while running recorded work.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The GPU device is gone (destroyed, reset by the driver after a hang, or unplugged):
    /// nothing more runs on it. Make a new [`crate::Gpu`] to go on.
    #[error("the GPU device was lost ({0}); nothing more can run on it: open a new device (Gpu::new) to go on")]
    DeviceLost(String),
    /// The GPU (or the driver's host memory) could not hold an allocation.
    #[error(
        "the GPU ran out of memory: {0}; use smaller images, fewer at once, or free other GPU work"
    )]
    OutOfMemory(String),
    /// A parameter is out of range.
    #[error("invalid {name}: {message}")]
    InvalidParameter {
        /// The parameter's name as the user sees it (e.g. `sigma`, `--ksize`).
        name: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An image has a size that cannot be used.
    #[error("invalid image size {width}x{height}: {message}")]
    InvalidSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Why.
        message: String,
    },
    /// An image does not fit a limit of this adapter.
    #[error("a {width}x{height} image needs {bytes} bytes, more than this adapter's {limit_name} of {limit} bytes")]
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Bytes needed.
        bytes: u64,
        /// The wgpu limit that is exceeded.
        limit_name: &'static str,
        /// Its value.
        limit: u64,
    },
    /// Two images that must match do not.
    #[error("image sizes differ: {0}")]
    SizeMismatch(String),
    /// Host data does not match the declared size.
    #[error("pixel data too short: {width}x{height} with a stride of {stride} needs {needed} values, got {got}")]
    DataLength {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Row stride in values.
        stride: usize,
        /// Values needed.
        needed: usize,
        /// Values given.
        got: usize,
    },
    /// Views (0-based indices) that stitching could not relate to the others.
    #[error("{} not overlap the others: {detail}", view_list(views))]
    NoOverlap {
        /// The views, 0-based.
        views: Vec<usize>,
        /// Why.
        detail: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
}

/// "view 3 does" / "views 2 and 4 do", 1-based as a user counts them.
fn view_list(views: &[usize]) -> String {
    let names: Vec<String> = views.iter().map(|v| (v + 1).to_string()).collect();
    match names.as_slice() {
        [one] => format!("view {one} does"),
        [rest @ .., last] => format!("views {} and {last} do", rest.join(", ")),
        [] => "no view does".into(),
    }
}

impl Error {
    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name,
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.into(),
            message: message.to_string(),
        }
    }
}
