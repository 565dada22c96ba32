//! Results to the screen without a readback: a compute pass writes a gpucv image into an
//! `Rgba8Unorm` storage texture registered with egui's wgpu renderer.

use gpucv::{GpuImage, Gray, Rgba, Rgba8};

/// The WGSL of the display pass (validated by naga in the tests).
pub const PRESENT_WGSL: &str = include_str!("../shaders/present.wgsl");

/// An image ready to show: which buffer, how to read it, and its display mapping.
pub enum Shown<'a> {
    /// Grey values mapped by `v * scale + offset` onto 0..255.
    Gray(&'a GpuImage<Gray>, f32, f32),
    /// RGBA values (0..255 after `v * scale + offset`).
    Rgba(&'a GpuImage<Rgba>, f32, f32),
    /// Packed 8-bit colour.
    Rgba8(&'a GpuImage<Rgba8>),
}

impl Shown<'_> {
    fn size(&self) -> (u32, u32) {
        match self {
            Shown::Gray(i, ..) => (i.width(), i.height()),
            Shown::Rgba(i, ..) => (i.width(), i.height()),
            Shown::Rgba8(i) => (i.width(), i.height()),
        }
    }
}

/// The display pass and one texture per view.
pub struct Presenter {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// A texture egui shows, and its size.
pub struct ViewTexture {
    pub texture: wgpu::Texture,
    pub id: egui::TextureId,
    pub size: (u32, u32),
}

impl Presenter {
    pub fn new(device: &wgpu::Device) -> Presenter {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("viewer present"),
            source: wgpu::ShaderSource::Wgsl(PRESENT_WGSL.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("viewer present"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Unorm,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewer present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("viewer present"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Presenter { pipeline, layout }
    }

    /// Writes `img` into `slot`'s texture (made or remade at the image's size and registered
    /// with egui), in one submission on `queue`.
    pub fn show(
        &self,
        render: &egui_wgpu::RenderState,
        slot: &mut Option<ViewTexture>,
        img: Shown<'_>,
    ) {
        let device = &render.device;
        let (w, h) = img.size();
        if slot.as_ref().is_none_or(|s| s.size != (w, h)) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewer view"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let mut renderer = render.renderer.write();
            let id = match slot.take() {
                Some(old) => {
                    renderer.update_egui_texture_from_wgpu_texture(
                        device,
                        &view,
                        wgpu::FilterMode::Nearest,
                        old.id,
                    );
                    old.id
                }
                None => renderer.register_native_texture(device, &view, wgpu::FilterMode::Nearest),
            };
            *slot = Some(ViewTexture {
                texture,
                id,
                size: (w, h),
            });
        }
        let target = slot.as_ref().expect("made above");
        let (mode, scale, offset, buffer) = match &img {
            Shown::Gray(i, s, o) => (0u32, *s, *o, i.buffer()),
            Shown::Rgba(i, s, o) => (1, *s, *o, i.buffer()),
            Shown::Rgba8(i) => (2, 1.0, 0.0, i.buffer()),
        };
        let words: [u32; 8] = [w, h, mode, 0, scale.to_bits(), offset.to_bits(), 0, 0];
        let uniform = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("viewer present params"),
                contents: bytemuck::cast_slice(&words),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let view = target.texture.create_view(&Default::default());
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("viewer present"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
            ],
        });
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(w.div_ceil(16), h.div_ceil(16), 1);
        }
        render.queue.submit([enc.finish()]);
    }
}
