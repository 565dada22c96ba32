//! Images on the GPU, typed by pixel format.
//!
//! * [`Gray`]: one `f32` per pixel.
//! * [`Rgba`]: four `f32` per pixel (R, G, B, A); the filters work on it channel by channel.
//! * [`Complex`]: two `f32` per value (real, imaginary): spectra, as the FFT family makes them.
//! * [`Rgba8`]: four bytes packed in one `u32` (R in the low byte), the compact form of 8-bit
//!   colour photos; [`crate::Recorder::unpack_rgba8`] and [`crate::Recorder::pack_rgba8`]
//!   convert to and from [`Rgba`].
//!
//! **Value range.** gpucv keeps 8-bit data on its own scale: a byte 0..255 becomes the float
//! 0.0..255.0, as when OpenCV users write `img.astype(np.float32)`. Thresholds and parameters
//! of every family (bilateral sigma_color, Canny thresholds, ...) are on that 0..255 scale.
//! Images are stored row-major without padding; a `GpuImage` is a cheap handle (clone shares).

use std::marker::PhantomData;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::kernels::PixelKind;
use crate::pool::Lease;

mod sealed {
    pub trait Sealed {}
}

/// A pixel format of [`GpuImage`].
pub trait Pixel: sealed::Sealed + Send + Sync + 'static {
    /// The host type of one pixel.
    type Host: bytemuck::Pod + Default + Send + Sync;
    /// Bytes per pixel on the GPU.
    const BYTES: u32;
    /// The WGSL pixel type of float formats.
    const KIND: PixelKind;
    /// A name for messages.
    const NAME: &'static str;
}

/// Formats the filters accept: [`Gray`] and [`Rgba`].
pub trait FloatPixel: Pixel {}

/// Single-channel `f32`.
#[derive(Clone, Copy, Debug)]
pub struct Gray;
/// Four-channel `f32` (R, G, B, A).
#[derive(Clone, Copy, Debug)]
pub struct Rgba;
/// Four 8-bit channels packed in a `u32`, R in the low byte.
#[derive(Clone, Copy, Debug)]
pub struct Rgba8;
/// A complex `f32` value `[re, im]`: the element of spectra.
#[derive(Clone, Copy, Debug)]
pub struct Complex;

impl sealed::Sealed for Gray {}
impl sealed::Sealed for Rgba {}
impl sealed::Sealed for Rgba8 {}
impl sealed::Sealed for Complex {}

impl Pixel for Gray {
    type Host = f32;
    const BYTES: u32 = 4;
    const KIND: PixelKind = PixelKind::Gray;
    const NAME: &'static str = "gray f32";
}
impl Pixel for Rgba {
    type Host = [f32; 4];
    const BYTES: u32 = 16;
    const KIND: PixelKind = PixelKind::Rgba;
    const NAME: &'static str = "rgba f32";
}
impl Pixel for Rgba8 {
    type Host = [u8; 4];
    const BYTES: u32 = 4;
    const KIND: PixelKind = PixelKind::None;
    const NAME: &'static str = "rgba8";
}
impl Pixel for Complex {
    type Host = [f32; 2];
    const BYTES: u32 = 8;
    const KIND: PixelKind = PixelKind::None;
    const NAME: &'static str = "complex f32";
}
impl FloatPixel for Gray {}
impl FloatPixel for Rgba {}

/// Largest side gpucv accepts (dispatch grids stay within 65,535 workgroups per dimension).
pub const MAX_SIDE: u32 = 1 << 20;

const IMAGE_USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

/// An image in GPU memory.
pub struct GpuImage<P: Pixel> {
    pub(crate) lease: Arc<Lease>,
    width: u32,
    height: u32,
    _pixel: PhantomData<P>,
}

impl<P: Pixel> Clone for GpuImage<P> {
    fn clone(&self) -> Self {
        GpuImage {
            lease: self.lease.clone(),
            width: self.width,
            height: self.height,
            _pixel: PhantomData,
        }
    }
}

impl<P: Pixel> std::fmt::Debug for GpuImage<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GpuImage<{}>({}x{})", P::NAME, self.width, self.height)
    }
}

/// Checks that a `width` x `height` image of `bytes_per_pixel` fits this device.
pub(crate) fn check_size(gpu: &Gpu, width: u32, height: u32, bytes_per_pixel: u32) -> Result<u64> {
    if width == 0 || height == 0 {
        return Err(Error::InvalidSize {
            width,
            height,
            message: "an image needs at least one pixel in each direction".into(),
        });
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(Error::InvalidSize {
            width,
            height,
            message: format!("the largest side gpucv handles is {MAX_SIDE} pixels"),
        });
    }
    let bytes = u64::from(width) * u64::from(height) * u64::from(bytes_per_pixel);
    let limit = gpu.limits().max_buffer_size;
    if bytes > limit {
        return Err(Error::TooLarge {
            width,
            height,
            bytes,
            limit_name: "max_buffer_size",
            limit,
        });
    }
    let row = u64::from(width) * u64::from(bytes_per_pixel)
        + u64::from(gpu.limits().min_storage_buffer_offset_alignment);
    if row > gpu.binding_limit() {
        return Err(Error::TooLarge {
            width,
            height,
            bytes: row,
            limit_name: "max_storage_buffer_binding_size (for one row)",
            limit: gpu.binding_limit(),
        });
    }
    Ok(bytes)
}

impl<P: Pixel> GpuImage<P> {
    /// An image with undefined contents (from the pool), to be written by a kernel.
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Result<Self> {
        let bytes = check_size(gpu, width, height, P::BYTES)?;
        Ok(GpuImage {
            lease: gpu.lease(bytes, IMAGE_USAGE, "gpucv.image"),
            width,
            height,
            _pixel: PhantomData,
        })
    }

    /// Uploads tightly packed pixels (`width * height` values, row-major).
    pub fn from_slice(gpu: &Gpu, width: u32, height: u32, data: &[P::Host]) -> Result<Self> {
        Self::from_slice_with_stride(gpu, width, height, width as usize, data)
    }

    /// Uploads pixels whose rows start `stride` values apart (`stride >= width`).
    pub fn from_slice_with_stride(
        gpu: &Gpu,
        width: u32,
        height: u32,
        stride: usize,
        data: &[P::Host],
    ) -> Result<Self> {
        gpu.check_alive()?;
        let img = Self::new(gpu, width, height)?;
        let w = width as usize;
        if stride < w {
            return Err(Error::param(
                "stride",
                format!("a stride of {stride} is shorter than the width {width}"),
            ));
        }
        let needed = stride * (height as usize - 1) + w;
        if data.len() < needed {
            return Err(Error::DataLength {
                width,
                height,
                stride,
                needed,
                got: data.len(),
            });
        }
        if stride == w {
            gpu.queue
                .write_buffer(img.buffer(), 0, bytemuck::cast_slice(&data[..needed]));
        } else {
            let mut packed = Vec::with_capacity(w * height as usize);
            for row in data.chunks(stride).take(height as usize) {
                packed.extend_from_slice(&row[..w]);
            }
            gpu.queue
                .write_buffer(img.buffer(), 0, bytemuck::cast_slice(&packed));
        }
        Ok(img)
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Bytes of pixel data.
    pub fn byte_len(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * u64::from(P::BYTES)
    }

    /// The buffer that holds the pixels (it may be larger than [`GpuImage::byte_len`]).
    pub fn buffer(&self) -> &wgpu::Buffer {
        self.lease.buffer()
    }

    /// Reads the pixels back (waits for all submitted work).
    pub fn download(&self, gpu: &Gpu) -> Result<Vec<P::Host>> {
        self.read_back(gpu, self.byte_len())
    }

    /// Reads back the first `elements` elements of the buffer (four bytes each; waits for all
    /// submitted work): the used part of a list that a kernel appended to.
    pub(crate) fn download_prefix(&self, gpu: &Gpu, elements: u64) -> Result<Vec<f32>> {
        self.read_back(gpu, (4 * elements).min(self.byte_len()))
    }

    /// The buffer's first `bytes` bytes (a multiple of 4), through a staging buffer.
    fn read_back<T: bytemuck::Pod>(&self, gpu: &Gpu, bytes: u64) -> Result<Vec<T>> {
        let staging = gpu.lease(
            bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            "gpucv.readback",
        );
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("gpucv.download"),
            });
        encoder.copy_buffer_to_buffer(self.buffer(), 0, staging.buffer(), 0, bytes);
        gpu.queue.submit([encoder.finish()]);
        read_mapped(gpu, staging.buffer(), bytes)
    }

    pub(crate) fn same_size<Q: Pixel>(&self, other: &GpuImage<Q>, what: &str) -> Result<()> {
        if self.width != other.width || self.height != other.height {
            return Err(Error::SizeMismatch(format!(
                "{what}: {}x{} and {}x{}",
                self.width, self.height, other.width, other.height
            )));
        }
        Ok(())
    }

    /// Binds the whole image (its pixel bytes, not the pooled buffer's full size).
    pub(crate) fn binding(&self) -> wgpu::BufferBinding<'_> {
        wgpu::BufferBinding {
            buffer: self.buffer(),
            offset: 0,
            // Whole vec4s, as kernels bind grey images as arrays of vec4 (a 1x1 grey image
            // is 4 bytes; the buffer behind it holds at least 16).
            size: std::num::NonZeroU64::new(
                self.byte_len()
                    .next_multiple_of(16)
                    .min(self.buffer().size()),
            ),
        }
    }

    /// Binds rows `[row0, row0 + rows)`; returns the binding and the element index of `row0`
    /// inside it (the binding's offset is aligned down to the device's offset alignment).
    pub(crate) fn bind_rows(
        &self,
        gpu: &Gpu,
        row0: u32,
        rows: u32,
    ) -> (wgpu::BufferBinding<'_>, u32) {
        let row_bytes = u64::from(self.width) * u64::from(P::BYTES);
        let start = u64::from(row0) * row_bytes;
        let align = u64::from(gpu.limits().min_storage_buffer_offset_alignment);
        let aligned = start - start % align;
        // Rounded up to whole vec4s, as kernels bind grey images as arrays of vec4.
        let size = (start + u64::from(rows) * row_bytes - aligned)
            .next_multiple_of(16)
            .min(self.buffer().size() - aligned);
        (
            wgpu::BufferBinding {
                buffer: self.buffer(),
                offset: aligned,
                size: std::num::NonZeroU64::new(size),
            },
            ((start - aligned) / u64::from(P::BYTES)) as u32,
        )
    }
}

/// Maps a MAP_READ buffer after submitted work, copies `bytes` out and unmaps it.
pub(crate) fn read_mapped<T: bytemuck::Pod>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    bytes: u64,
) -> Result<Vec<T>> {
    let slice = buffer.slice(..bytes);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.wait()?;
    rx.recv()
        .map_err(|_| Error::Gpu("readback was dropped".into()))?
        .map_err(|e| Error::Gpu(format!("mapping the readback buffer failed: {e}")))?;
    let out = {
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading the readback buffer failed: {e}")))?;
        bytemuck::cast_slice::<u8, T>(&view).to_vec()
    };
    buffer.unmap();
    Ok(out)
}

impl GpuImage<Gray> {
    /// Uploads an 8-bit grey image as 0..255 floats.
    pub fn from_gray8(gpu: &Gpu, img: &image::GrayImage) -> Result<Self> {
        let data: Vec<f32> = img.as_raw().iter().map(|&v| f32::from(v)).collect();
        Self::from_slice(gpu, img.width(), img.height(), &data)
    }

    /// Uploads a float grey image as it is.
    pub fn from_luma32f(
        gpu: &Gpu,
        img: &image::ImageBuffer<image::Luma<f32>, Vec<f32>>,
    ) -> Result<Self> {
        Self::from_slice(gpu, img.width(), img.height(), img.as_raw())
    }

    /// Downloads into a float grey image.
    pub fn to_luma32f(&self, gpu: &Gpu) -> Result<image::ImageBuffer<image::Luma<f32>, Vec<f32>>> {
        let data = self.download(gpu)?;
        image::ImageBuffer::from_raw(self.width, self.height, data)
            .ok_or_else(|| Error::Gpu("readback size mismatch".into()))
    }
}

impl GpuImage<Rgba8> {
    /// Uploads an 8-bit RGBA image.
    pub fn from_rgba8(gpu: &Gpu, img: &image::RgbaImage) -> Result<Self> {
        let data: &[[u8; 4]] = bytemuck::cast_slice(img.as_raw());
        Self::from_slice(gpu, img.width(), img.height(), data)
    }

    /// Downloads into an 8-bit RGBA image.
    pub fn to_rgba8(&self, gpu: &Gpu) -> Result<image::RgbaImage> {
        let data = self.download(gpu)?;
        image::RgbaImage::from_raw(
            self.width,
            self.height,
            bytemuck::cast_slice(&data).to_vec(),
        )
        .ok_or_else(|| Error::Gpu("readback size mismatch".into()))
    }
}
