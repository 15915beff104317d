//! The overflow stage: one `loam.overflow` pass of a heuristic, in place over the bricks near
//! overfull voxels (`loam.overflow_bricks` plans them from the last pass's flags), then its
//! result copied back. The CPU port is [`crate::cpu::overflow`].

use super::{with_rock, StepEncoder, WorldResources, ROCK_VARIANTS};
use crate::gpu::bricks::{first_group, pair, BrickList, BrickPipelines, Bricks};
use crate::kernels::{ComputeKernel, Resource, OVERFLOW, OVERFLOW_BRICKS};
use crate::params::Heuristic;
use crate::plan::Stage;
use crate::shaders::TextureLayout;
use crate::Result;

/// The overflow passes' pipelines on one device.
#[derive(Debug)]
pub(crate) struct OverflowPipelines {
    layout: wgpu::BindGroupLayout,
    plan_layout: wgpu::BindGroupLayout,
    /// By rock and heuristic (`number() - 1`): the kernel is specialised on both.
    overflow: [[ComputeKernel; 4]; 2],
    copy_back: ComputeKernel,
    plan_overflow: ComputeKernel,
    prepare_overflow: ComputeKernel,
}

impl OverflowPipelines {
    pub fn new(device: &wgpu::Device, tex: TextureLayout, bricks: &BrickPipelines) -> Self {
        let layouts = bricks.kernel_layouts(device, tex, &OVERFLOW);
        let module = OVERFLOW.module(device, tex);
        let overflow = ROCK_VARIANTS.map(|rock| {
            Heuristic::ALL.map(|h| {
                let constants = with_rock(&[("HEURISTIC", h.number() as f64)], rock);
                OVERFLOW.pipeline_labelled(device, &module, &layouts, "overflow", Stage::Overflow(h).label(), &constants)
            })
        });
        // The copy reads no rock: one variant serves both.
        let copy_back = OVERFLOW.pipeline(device, &module, &layouts, "copy_back", &with_rock(&[("HEURISTIC", 1.0)], false));
        let plan_layouts = OVERFLOW_BRICKS.bind_group_layouts(device, tex);
        let module = OVERFLOW_BRICKS.module(device, tex);
        let plan_overflow = OVERFLOW_BRICKS.pipeline(device, &module, &plan_layouts, "plan_overflow", &[]);
        let prepare_overflow = OVERFLOW_BRICKS.pipeline(device, &module, &plan_layouts, "prepare_overflow", &[]);
        Self { layout: first_group(layouts), plan_layout: first_group(plan_layouts), overflow, copy_back, plan_overflow, prepare_overflow }
    }
}

/// The overflow passes' bind groups and list in one world.
#[derive(Debug)]
pub(crate) struct OverflowStage {
    /// groups[mass_in]: writes the other mass.
    groups: [wgpu::BindGroup; 2],
    list: BrickList,
    /// plan_groups[o]: the planner of a pass reading `overfull[o]`.
    plan_groups: [wgpu::BindGroup; 2],
}

impl OverflowStage {
    pub fn new(device: &wgpu::Device, p: &OverflowPipelines, brick_pipelines: &BrickPipelines, bricks: &Bricks, r: &WorldResources) -> Result<Self> {
        let groups = pair(|m| OVERFLOW.bind_group(device, &p.layout, 0, &[("u", r.uniforms()), ("mass_in", r.mass(m)), ("mass_out", r.mass(1 - m))]))?;
        let list = bricks.new_list(device, brick_pipelines, "overflow_list")?;
        let plan_groups = pair(|o| {
            let resources = [
                ("bricks", Resource::Buffer("bricks", bricks.uniform_buffer())),
                ("overfull_last", Resource::Buffer("overfull", &bricks.overfull[o])),
                ("overfull_next", Resource::Buffer("overfull", &bricks.overfull[1 - o])),
                ("overflow_list", Resource::Buffer("overflow_list", &list.list)),
                ("overflow_args", Resource::Buffer("overflow_args", list.indirect().0)),
            ];
            OVERFLOW_BRICKS.bind_group(device, &p.plan_layout, 0, &resources)
        })?;
        Ok(Self { groups, list, plan_groups })
    }

    /// Records overflow pass `pass` (from 1) of this step with heuristic `h`: its list, the pass
    /// in place, then its result copied back. The current copies stay current.
    pub fn encode(&self, p: &OverflowPipelines, step: &mut StepEncoder<'_>, h: Heuristic, pass: u32) {
        let m = step.current.mass;
        let o = (pass % 2) as usize;
        step.plan((&p.plan_overflow, &p.prepare_overflow), &self.plan_groups[((pass - 1) % 2) as usize], &self.list);
        step.dispatch(&p.overflow[step.rock()][(h.number() - 1) as usize], &self.groups[m], &self.list, o);
        step.dispatch(&p.copy_back, &self.groups[1 - m], &self.list, o);
    }

    /// Records the end of a step's `passes` overflow passes (if any): their last flags become
    /// the step's.
    pub fn finish(&self, step: &mut StepEncoder<'_>, passes: u32) {
        if passes > 0 {
            step.bricks.encode_overflow_end(step.encoder, passes);
        }
    }
}
