//! The sand model's slope stage: where sand does not fall, `loam.slope_heights` measures the
//! local heights, `loam.slope_flux` what each voxel of a too-steep surface sends downhill, and
//! `loam.slope_apply` moves it (in place, then copied back), each over a list that
//! `loam.slope_bricks` plans from the resting and sending flags. The CPU port is
//! [`crate::cpu::slope`].

use super::{with_rock, StepEncoder, WorldResources, ROCK_VARIANTS};
use crate::gpu::bricks::{first_group, pair, BrickList, BrickPipelines, Bricks};
use crate::kernels::{ComputeKernel, Resource, SLOPE_APPLY, SLOPE_BRICKS, SLOPE_FLUX, SLOPE_HEIGHTS};
use crate::shaders::TextureLayout;
use crate::Result;

/// The slope stage's pipelines on one device.
#[derive(Debug)]
pub(crate) struct SlopePipelines {
    heights_layout: wgpu::BindGroupLayout,
    flux_layout: wgpu::BindGroupLayout,
    apply_layout: wgpu::BindGroupLayout,
    plan_layout: wgpu::BindGroupLayout,
    /// By flow, then rock (flow sets the window: a constant bound for its loop).
    heights: [[ComputeKernel; 2]; 2],
    /// By rock.
    flux: [ComputeKernel; 2],
    /// By flow, then rock: flow is an override here, not read from the step's uniforms (which
    /// this kernel, at WebGPU's limit of storage buffers, reads from a uniform buffer), so that
    /// lavapipe has no branch of it to fold and recompile at each dispatch (kernels/defs.rs).
    apply: [[ComputeKernel; 2]; 2],
    /// Reads neither rock nor flow.
    copy_back: ComputeKernel,
    /// The planners of the heights', flux's and apply's lists, and their shared `prepare`.
    plan: [ComputeKernel; 3],
    prepare: ComputeKernel,
}

impl SlopePipelines {
    pub fn new(device: &wgpu::Device, tex: TextureLayout, bricks: &BrickPipelines) -> Self {
        let heights_layouts = bricks.kernel_layouts(device, tex, &SLOPE_HEIGHTS);
        let module = SLOPE_HEIGHTS.module(device, tex);
        let heights = FLOW_VARIANTS.map(|flow| ROCK_VARIANTS.map(|r| SLOPE_HEIGHTS.pipeline(device, &module, &heights_layouts, "slope_heights", &with_rock(&with_flow(flow), r))));
        let flux_layouts = bricks.kernel_layouts(device, tex, &SLOPE_FLUX);
        let module = SLOPE_FLUX.module(device, tex);
        let flux = ROCK_VARIANTS.map(|r| SLOPE_FLUX.pipeline(device, &module, &flux_layouts, "slope_flux", &with_rock(&[], r)));
        let apply_layouts = bricks.kernel_layouts(device, tex, &SLOPE_APPLY);
        let module = SLOPE_APPLY.module(device, tex);
        let apply = FLOW_VARIANTS.map(|flow| ROCK_VARIANTS.map(|r| SLOPE_APPLY.pipeline(device, &module, &apply_layouts, "slope_apply", &with_rock(&with_flow(flow), r))));
        let copy_back = SLOPE_APPLY.pipeline(device, &module, &apply_layouts, "copy_back", &with_rock(&with_flow(false), false));
        let plan_layouts = SLOPE_BRICKS.bind_group_layouts(device, tex);
        let module = SLOPE_BRICKS.module(device, tex);
        let plan = ["plan_slope_heights", "plan_slope_flux", "plan_slope_apply"].map(|e| SLOPE_BRICKS.pipeline(device, &module, &plan_layouts, e, &[]));
        let prepare = SLOPE_BRICKS.pipeline(device, &module, &plan_layouts, "prepare_slope", &[]);
        Self {
            heights_layout: first_group(heights_layouts),
            flux_layout: first_group(flux_layouts),
            apply_layout: first_group(apply_layouts),
            plan_layout: first_group(plan_layouts),
            heights,
            flux,
            apply,
            copy_back,
            plan,
            prepare,
        }
    }
}

/// Index of a slope kernel compiled without flow (0) or with it (1): `override FLOW`.
const FLOW_VARIANTS: [bool; 2] = [false, true];

fn with_flow(flow: bool) -> [(&'static str, f64); 1] {
    [("FLOW", f64::from(u8::from(flow)))]
}

/// Which slope kernel a list is planned for (an index of [`SlopePipelines::plan`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum SlopeList {
    /// `loam.slope_heights`: the bricks within two (along x and z) of an active one with sand
    /// that does not fall.
    Heights = 0,
    /// `loam.slope_flux`: the active bricks with sand that does not fall.
    Flux = 1,
    /// `loam.slope_apply`: those and the active bricks next to one that sends.
    Apply = 2,
}

/// The slope stage's bind groups and list in one world.
#[derive(Debug)]
pub(crate) struct SlopeStage {
    /// heights[mass]: the local heights of that mass.
    heights_groups: [wgpu::BindGroup; 2],
    /// flux[mass][velocity]: writes the flux texture.
    flux_groups: [[wgpu::BindGroup; 2]; 2],
    /// apply[mass][velocity]: reads the flux, writes the other two.
    apply_groups: [[wgpu::BindGroup; 2]; 2],
    list: BrickList,
    plan_group: wgpu::BindGroup,
}

impl SlopeStage {
    pub fn new(device: &wgpu::Device, p: &SlopePipelines, brick_pipelines: &BrickPipelines, bricks: &Bricks, r: &WorldResources) -> Result<Self> {
        let resting = Resource::Buffer("slope_resting", &bricks.slope_resting);
        let sending = Resource::Buffer("slope_sending", &bricks.slope_sending);
        let heights_groups =
            pair(|m| SLOPE_HEIGHTS.bind_group(device, &p.heights_layout, 0, &[("u", r.uniforms()), ("mass_in", r.mass(m)), ("heights_out", r.heights())]))?;
        let flux_groups = pair(|m| {
            pair(|v| {
                let resources = [
                    ("u", r.uniforms()),
                    ("mass_in", r.mass(m)),
                    ("velocity_in", r.velocity(v)),
                    ("flux_out", r.flux()),
                    ("heights_in", r.heights()),
                    ("slope_sending", sending),
                ];
                SLOPE_FLUX.bind_group(device, &p.flux_layout, 0, &resources)
            })
        })?;
        let apply_groups = pair(|m| {
            pair(|v| {
                let mut resources = r.state_pair(m, v);
                resources.extend([("flux_in", r.flux()), ("heights_in", r.heights()), ("slope_resting", resting), ("slope_sending", sending)]);
                SLOPE_APPLY.bind_group(device, &p.apply_layout, 0, &resources)
            })
        })?;
        let list = bricks.new_list(device, brick_pipelines, "slope_list")?;
        let resources = [
            ("bricks", Resource::Buffer("bricks", bricks.uniform_buffer())),
            ("brick_active", Resource::Buffer("active", &bricks.active)),
            ("slope_resting", resting),
            ("slope_sending", sending),
            ("slope_list", Resource::Buffer("slope_list", &list.list)),
            ("slope_args", Resource::Buffer("slope_args", list.indirect().0)),
        ];
        let plan_group = SLOPE_BRICKS.bind_group(device, &p.plan_layout, 0, &resources)?;
        Ok(Self { heights_groups, flux_groups, apply_groups, list, plan_group })
    }

    /// Clears the flags the stage plans from, before the step's advection sets them.
    pub fn begin_step(&self, step: &mut StepEncoder<'_>) {
        step.bricks.clear_slope_flags(step.encoder);
    }

    /// Records the slope rule over the bricks where sand does not fall (and their neighbours).
    /// In place: the current copies stay current.
    pub fn encode(&self, p: &SlopePipelines, step: &mut StepEncoder<'_>, flow: bool) {
        let (m, v) = (step.current.mass, step.current.velocity);
        let plan = |step: &mut StepEncoder<'_>, list: SlopeList| step.plan((&p.plan[list as usize], &p.prepare), &self.plan_group, &self.list);
        plan(step, SlopeList::Heights);
        let rock = step.rock();
        step.dispatch(&p.heights[usize::from(flow)][rock], &self.heights_groups[m], &self.list, 0);
        plan(step, SlopeList::Flux);
        step.dispatch(&p.flux[rock], &self.flux_groups[m][v], &self.list, 0);
        plan(step, SlopeList::Apply);
        step.dispatch(&p.apply[usize::from(flow)][rock], &self.apply_groups[m][v], &self.list, 0);
        step.dispatch(&p.copy_back, &self.apply_groups[1 - m][1 - v], &self.list, 0);
    }
}
