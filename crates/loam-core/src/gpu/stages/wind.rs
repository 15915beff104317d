//! The wind stage: `loam.wind` on exposed voxels, over the active bricks, only in steps whose
//! wind changes a velocity unit ([`crate::plan`]). The CPU port is [`crate::cpu::wind`].

use super::{StepEncoder, WorldResources};
use crate::gpu::bricks::{first_group, pair, BrickPipelines};
use crate::kernels::{ComputeKernel, WIND};
use crate::shaders::TextureLayout;
use crate::Result;

/// Wind's pipeline on one device.
#[derive(Debug)]
pub(crate) struct WindPipelines {
    layout: wgpu::BindGroupLayout,
    /// By rock.
    wind: [ComputeKernel; 2],
}

impl WindPipelines {
    pub fn new(device: &wgpu::Device, tex: TextureLayout, bricks: &BrickPipelines) -> Self {
        let layouts = bricks.kernel_layouts(device, tex, &WIND);
        let module = WIND.module(device, tex);
        let wind = super::ROCK_VARIANTS.map(|r| WIND.pipeline(device, &module, &layouts, "wind", &super::with_rock(&[], r)));
        Self { layout: first_group(layouts), wind }
    }
}

/// Wind's bind groups in one world.
#[derive(Debug)]
pub(crate) struct WindStage {
    /// groups[mass][velocity_in]: writes the other velocity.
    groups: [[wgpu::BindGroup; 2]; 2],
}

impl WindStage {
    pub fn new(device: &wgpu::Device, p: &WindPipelines, r: &WorldResources) -> Result<Self> {
        let groups = pair(|m| {
            pair(|v| {
                let resources = [("u", r.uniforms()), ("mass_in", r.mass(m)), ("velocity_in", r.velocity(v)), ("velocity_out", r.velocity(1 - v))];
                WIND.bind_group(device, &p.layout, 0, &resources)
            })
        })?;
        Ok(Self { groups })
    }

    /// Records wind over the active bricks; writes the other velocity.
    pub fn encode(&self, p: &WindPipelines, step: &mut StepEncoder<'_>) {
        let (m, v) = (step.current.mass, step.current.velocity);
        step.dispatch(&p.wind[step.rock()], &self.groups[m][v], &step.bricks.active_list, 0);
        step.current.velocity = 1 - v;
    }
}
