//! The advection stage (with gravity): `loam.advect` gathers from the (2K+1)³ neighbourhood
//! (the seed's K only), or `loam.advect_scatter` scatters each voxel's parts with integer
//! atomics, then resolves them over the bricks `loam.resolve_bricks` plans. The CPU port is
//! [`crate::cpu::advect`]; both ways give its bits.

use super::{with_rock, StepEncoder, WorldResources, ROCK_VARIANTS};
use crate::gpu::bricks::{first_group, pair, BrickList, BrickPipelines, Bricks};
use crate::kernels::{ComputeKernel, Resource, ADVECT, ADVECT_SCATTER, RESOLVE_BRICKS};
use crate::params::{Model, Reach};
use crate::plan::Stage;
use crate::shaders::TextureLayout;
use crate::Result;

/// How the GPU world computes advection. Both give the same bits (the CPU reference's).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Advection {
    /// Each voxel gathers from its (2K+1)³ neighbourhood (`loam.advect`): cost grows with K³.
    /// Compiled for the seed's K (1 to 3); a larger K scatters.
    Gather,
    /// Each voxel scatters its eight parts with integer atomics (`loam.advect_scatter`): cost
    /// independent of K.
    Scatter,
}

impl Advection {
    /// What a world uses unless told otherwise, for neighbourhood `k`: measured in
    /// docs/performance.md.
    pub fn default_for(_k: Reach) -> Self {
        Advection::Scatter
    }
}

/// Advection's pipelines on one device.
#[derive(Debug)]
pub(crate) struct AdvectPipelines {
    gather_layout: wgpu::BindGroupLayout,
    /// gather[K index][rock][model], for the seed's K: the kernels are specialised on all three.
    gather: Vec<[[ComputeKernel; 2]; 2]>,
    /// None on a device that allows fewer storage buffers per stage than scattering binds
    /// (WebGPU's default 8): its worlds gather.
    scatter: Option<ScatterPipelines>,
}

/// Scattering advection's pipelines.
#[derive(Debug)]
struct ScatterPipelines {
    layout: wgpu::BindGroupLayout,
    resolve_plan_layout: wgpu::BindGroupLayout,
    /// By rock and model (`Model as usize`), like `gather`.
    scatter: [[ComputeKernel; 2]; 2],
    resolve: [[ComputeKernel; 2]; 2],
    plan_resolve: ComputeKernel,
    prepare_resolve: ComputeKernel,
}

/// Whether `device` allows the storage buffers scattering advection binds.
pub(crate) fn scatter_allowed(device: &wgpu::Device) -> bool {
    device.limits().max_storage_buffers_per_shader_stage >= ADVECT_SCATTER.storage_buffers("scatter")
}

impl AdvectPipelines {
    pub fn new(device: &wgpu::Device, tex: TextureLayout, bricks: &BrickPipelines) -> Self {
        let model_constant = |rock: bool, m: Model| with_rock(&[("MODEL", m as u32 as f64)], rock);
        let gather_layouts = bricks.kernel_layouts(device, tex, &ADVECT);
        let module = ADVECT.module(device, tex);
        let gather = Reach::seed()
            .map(|k| {
                let constants = |rock: bool, m: Model| with_rock(&[("K", k.get() as f64), ("MODEL", m as u32 as f64)], rock);
                ROCK_VARIANTS.map(|rock| {
                    Model::ALL.map(|m| ADVECT.pipeline_labelled(device, &module, &gather_layouts, "advect", Stage::Advect { k }.label(), &constants(rock, m)))
                })
            })
            .collect();
        let scatter = scatter_allowed(device).then(|| {
            let scatter_layouts = bricks.kernel_layouts(device, tex, &ADVECT_SCATTER);
            let module = ADVECT_SCATTER.module(device, tex);
            let scatter = ROCK_VARIANTS.map(|r| Model::ALL.map(|m| ADVECT_SCATTER.pipeline(device, &module, &scatter_layouts, "scatter", &model_constant(r, m))));
            let resolve = ROCK_VARIANTS.map(|r| Model::ALL.map(|m| ADVECT_SCATTER.pipeline(device, &module, &scatter_layouts, "resolve", &model_constant(r, m))));
            let plan_layouts = RESOLVE_BRICKS.bind_group_layouts(device, tex);
            let module = RESOLVE_BRICKS.module(device, tex);
            let plan_resolve = RESOLVE_BRICKS.pipeline(device, &module, &plan_layouts, "plan_resolve", &[]);
            let prepare_resolve = RESOLVE_BRICKS.pipeline(device, &module, &plan_layouts, "prepare_resolve", &[]);
            ScatterPipelines { layout: first_group(scatter_layouts), resolve_plan_layout: first_group(plan_layouts), scatter, resolve, plan_resolve, prepare_resolve }
        });
        Self { gather_layout: first_group(gather_layouts), gather, scatter }
    }

    /// Whether these pipelines scatter (else every world on the device gathers).
    pub fn scatters(&self) -> bool {
        self.scatter.is_some()
    }

    /// The gathering kernel for `k`, rock (1) or not (0) and `model`, compiled for the seed's K only.
    fn gather(&self, k: Reach, rock: usize, model: Model) -> Option<&ComputeKernel> {
        self.gather.get(k.index()).map(|by_rock| &by_rock[rock][model as usize])
    }
}

/// Advection's bind groups and list in one world.
#[derive(Debug)]
pub(crate) struct AdvectStage {
    /// gather[mass_in][velocity_in]: writes the other two.
    gather_groups: [[wgpu::BindGroup; 2]; 2],
    /// None where the device's pipelines do not scatter.
    scatter: Option<ScatterStage>,
}

/// Scattering advection's bind groups and list in one world.
#[derive(Debug)]
struct ScatterStage {
    /// groups[mass_in][velocity_in]: accumulates, then resolves into the other two.
    groups: [[wgpu::BindGroup; 2]; 2],
    resolve_list: BrickList,
    resolve_plan_group: wgpu::BindGroup,
}

impl AdvectStage {
    pub fn new(device: &wgpu::Device, p: &AdvectPipelines, brick_pipelines: &BrickPipelines, bricks: &Bricks, r: &WorldResources) -> Result<Self> {
        let resting = Resource::Buffer("slope_resting", &bricks.slope_resting);
        let gather_groups = pair(|m| {
            pair(|v| {
                let mut resources = r.state_pair(m, v);
                resources.push(("slope_resting", resting));
                ADVECT.bind_group(device, &p.gather_layout, 0, &resources)
            })
        })?;
        let Some(sp) = &p.scatter else { return Ok(Self { gather_groups, scatter: None }) };
        let scatter_groups = pair(|m| {
            pair(|v| {
                let mut resources = r.state_pair(m, v);
                resources.extend([
                    ("acc", Resource::Buffer("acc", &r.acc)),
                    ("brick_active", Resource::Buffer("active", &bricks.active)),
                    ("must_resolve", Resource::Buffer("must_resolve", &bricks.must_resolve)),
                    ("slope_resting", resting),
                ]);
                ADVECT_SCATTER.bind_group(device, &sp.layout, 0, &resources)
            })
        })?;
        let resolve_list = bricks.new_list(device, brick_pipelines, "resolve_list")?;
        let resolve_plan_group = RESOLVE_BRICKS.bind_group(
            device,
            &sp.resolve_plan_layout,
            0,
            &[
                ("bricks", Resource::Buffer("bricks", bricks.uniform_buffer())),
                ("brick_active", Resource::Buffer("active", &bricks.active)),
                ("must_resolve", Resource::Buffer("must_resolve", &bricks.must_resolve)),
                ("resolve_list", Resource::Buffer("resolve_list", &resolve_list.list)),
                ("resolve_args", Resource::Buffer("resolve_args", resolve_list.indirect().0)),
            ],
        )?;
        Ok(Self { gather_groups, scatter: Some(ScatterStage { groups: scatter_groups, resolve_list, resolve_plan_group }) })
    }

    /// Records advection with neighbourhood `k` in `model`, gathering where `advection` asks it
    /// and the seed's K allows, scattering otherwise. Writes the other copy of both fields.
    pub fn encode(&self, p: &AdvectPipelines, step: &mut StepEncoder<'_>, k: Reach, model: Model, advection: Advection) {
        let (m, v) = (step.current.mass, step.current.velocity);
        let bricks = step.bricks;
        let rock = step.rock();
        // A world on a device without scattering holds a K its gathering covers (World::new).
        let scatter = p.scatter.as_ref().zip(self.scatter.as_ref());
        let gather = p.gather(k, rock, model).filter(|_| advection == Advection::Gather || scatter.is_none());
        match (gather, scatter) {
            (Some(gather), _) => step.dispatch(gather, &self.gather_groups[m][v], &bricks.active_list, 0),
            (None, Some((sp, s))) => {
                let group = &s.groups[m][v];
                step.dispatch(&sp.scatter[rock][model as usize], group, &bricks.source_list, 0);
                step.plan((&sp.plan_resolve, &sp.prepare_resolve), &s.resolve_plan_group, &s.resolve_list);
                step.dispatch(&sp.resolve[rock][model as usize], group, &s.resolve_list, 0);
            }
            (None, None) => {}
        }
        step.current.mass = 1 - m;
        step.current.velocity = 1 - v;
    }
}
