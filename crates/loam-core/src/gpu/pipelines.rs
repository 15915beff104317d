//! Compute pipelines of the simulation: built once per device, shared by every world on it.

use crate::params::Heuristic;
use crate::plan::Kernel;
use crate::shaders::{TextureLayout, KERNELS};

/// Texture format of the mass field.
pub const MASS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
/// Texture format of the velocity field.
pub const VELOCITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Sint;

/// The simulation's pipelines and bind group layouts for one device.
#[derive(Debug)]
pub struct SimPipelines {
    layout: TextureLayout,
    pub(crate) advect_layout: wgpu::BindGroupLayout,
    pub(crate) wind_layout: wgpu::BindGroupLayout,
    pub(crate) overflow_layout: wgpu::BindGroupLayout,
    advect: [wgpu::ComputePipeline; 3],
    wind: wgpu::ComputePipeline,
    overflow: [wgpu::ComputePipeline; 4],
}

fn uniform_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(layout: TextureLayout, binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture { sample_type, view_dimension: layout.view_dimension(), multisampled: false },
        count: None,
    }
}

fn storage_entry(layout: TextureLayout, binding: u32, format: wgpu::TextureFormat) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: layout.view_dimension(),
        },
        count: None,
    }
}

impl SimPipelines {
    /// Compiles every simulation kernel for `device`, in the texture layout its backend needs.
    pub fn new(device: &wgpu::Device) -> Self {
        Self::with_layout(device, TextureLayout::for_backend(device.adapter_info().backend))
    }

    /// Compiles every simulation kernel for `device` in a given texture layout.
    pub fn with_layout(device: &wgpu::Device, tex: TextureLayout) -> Self {
        use wgpu::TextureSampleType::{Sint, Uint};
        let texture_entry = |b, t| texture_entry(tex, b, t);
        let storage_entry = |b, f| storage_entry(tex, b, f);
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries })
        };
        let advect_layout = layout(
            "loam.advect.layout",
            &[
                uniform_entry(0),
                texture_entry(1, Uint),
                texture_entry(2, Sint),
                storage_entry(3, MASS_FORMAT),
                storage_entry(4, VELOCITY_FORMAT),
            ],
        );
        let wind_layout = layout(
            "loam.wind.layout",
            &[uniform_entry(0), texture_entry(1, Uint), texture_entry(2, Sint), storage_entry(3, VELOCITY_FORMAT)],
        );
        let overflow_layout =
            layout("loam.overflow.layout", &[uniform_entry(0), texture_entry(1, Uint), storage_entry(2, MASS_FORMAT)]);

        let build = |kernel: usize, bgl: &wgpu::BindGroupLayout, label: &str, constants: &[(&str, f64)]| {
            let src = &KERNELS[kernel];
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(src.label),
                source: wgpu::ShaderSource::Wgsl(src.source(tex).into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(bgl)],
                immediate_size: 0,
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(src.entry_point),
                compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
                cache: None,
            })
        };
        let advect = [1, 2, 3].map(|k| {
            build(0, &advect_layout, Kernel::Advect { k }.label(), &[("K", k as f64)])
        });
        let wind = build(1, &wind_layout, Kernel::Wind.label(), &[]);
        let overflow = Heuristic::ALL.map(|h| {
            build(2, &overflow_layout, Kernel::Overflow(h).label(), &[("HEURISTIC", h.number() as f64)])
        });
        Self { layout: tex, advect_layout, wind_layout, overflow_layout, advect, wind, overflow }
    }

    /// The texture layout these pipelines read and write.
    pub fn layout(&self) -> TextureLayout {
        self.layout
    }

    pub(crate) fn pipeline(&self, kernel: Kernel) -> &wgpu::ComputePipeline {
        match kernel {
            Kernel::Advect { k } => &self.advect[(k.clamp(1, 3) - 1) as usize],
            Kernel::Wind => &self.wind,
            Kernel::Overflow(h) => &self.overflow[(h.number() - 1) as usize],
        }
    }
}
