//! Compute pipelines of the simulation: built once per device from the kernel registry
//! (`kernels`), one set per stage (`gpu/stages/`), shared by every world on it.

use super::bricks::{first_group, BrickPipelines};
use super::stages::advect::AdvectPipelines;
use super::stages::overflow::OverflowPipelines;
use super::stages::slope::SlopePipelines;
use super::stages::wind::WindPipelines;
use crate::kernels::{ComputeKernel, BODY, BRUSH};
use crate::shaders::TextureLayout;

pub use crate::kernels::{FLUX_FORMAT, MASS_FORMAT, VELOCITY_FORMAT};

/// The simulation's pipelines and bind group layouts for one device, a set per stage.
#[derive(Debug)]
pub struct SimPipelines {
    layout: TextureLayout,
    pub(crate) bricks: BrickPipelines,
    pub(crate) advect: AdvectPipelines,
    pub(crate) wind: WindPipelines,
    pub(crate) slope: SlopePipelines,
    pub(crate) overflow: OverflowPipelines,
    pub(crate) brush: BrushPipelines,
    pub(crate) body: BodyPipelines,
}

/// `loam.body`'s pipelines.
#[derive(Debug)]
pub(crate) struct BodyPipelines {
    pub layout: wgpu::BindGroupLayout,
    pub push: ComputeKernel,
    pub settle: ComputeKernel,
    pub contact: ComputeKernel,
}

/// `loam.brush`'s pipeline.
#[derive(Debug)]
pub(crate) struct BrushPipelines {
    pub layout: wgpu::BindGroupLayout,
    pub brush: ComputeKernel,
}

impl SimPipelines {
    /// Compiles every simulation kernel for `device`, in the texture layout its backend needs.
    pub fn new(device: &wgpu::Device) -> Self {
        Self::with_layout(device, TextureLayout::for_backend(device.adapter_info().backend))
    }

    /// Compiles every simulation kernel for `device` in a given texture layout.
    pub fn with_layout(device: &wgpu::Device, tex: TextureLayout) -> Self {
        let bricks = BrickPipelines::new(device, tex);
        let brush_layouts = BRUSH.bind_group_layouts(device, tex);
        let brush = BRUSH.pipeline(device, &BRUSH.module(device, tex), &brush_layouts, "brush", &[]);
        let body_layouts = BODY.bind_group_layouts(device, tex);
        let body_module = BODY.module(device, tex);
        let body_kernel = |entry| BODY.pipeline(device, &body_module, &body_layouts, entry, &[]);
        let body = BodyPipelines { push: body_kernel("body_push"), settle: body_kernel("body_settle"), contact: body_kernel("body_contact"), layout: first_group(body_layouts.clone()) };
        Self {
            layout: tex,
            body,
            advect: AdvectPipelines::new(device, tex, &bricks),
            wind: WindPipelines::new(device, tex, &bricks),
            slope: SlopePipelines::new(device, tex, &bricks),
            overflow: OverflowPipelines::new(device, tex, &bricks),
            brush: BrushPipelines { layout: first_group(brush_layouts), brush },
            bricks,
        }
    }

    /// The texture layout these pipelines read and write.
    pub fn layout(&self) -> TextureLayout {
        self.layout
    }
}
