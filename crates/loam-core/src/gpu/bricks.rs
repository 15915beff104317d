//! Active bricks: the grid tiled in bricks, the change flags the kernels set, and the list of
//! bricks each step runs on, built on the GPU by `loam.bricks` (see `shaders/bricks.wgsl`) and
//! dispatched indirectly, so nothing is read back to decide what runs.

use super::timer::GpuTimer;
use crate::kernels::{self, ComputeKernel, KernelDef, Resource, BRICKS, BRICK_FLAGS};
use crate::shaders::TextureLayout;
use crate::tiling::BrickUniforms;
use crate::Result;

/// A list of bricks a kernel runs on, [count, packed coordinates...], with its indirect
/// arguments and the kernels' group 1 over it. The tiling's own lists (active bricks and
/// advection's sources) live in [`Bricks`]; a stage that plans a list of its own owns it.
#[derive(Debug)]
pub(crate) struct BrickList {
    /// [count, packed coordinates...].
    pub list: wgpu::Buffer,
    /// Indirect dispatch arguments over the list: buffer and offset.
    args: (wgpu::Buffer, u64),
    /// group[last][o]: group 1 over this list, setting `changed[1 - last]` and `overfull[o]`.
    groups: [[wgpu::BindGroup; 2]; 2],
}

impl BrickList {
    /// The indirect arguments of a dispatch over the list: buffer and offset.
    pub fn indirect(&self) -> (&wgpu::Buffer, u64) {
        (&self.args.0, self.args.1)
    }

    /// Group 1 of a kernel over the list in a step whose plan read `changed[last]`, setting
    /// `overfull[o]`.
    pub fn kernel_group(&self, last: usize, overfull: usize) -> &wgpu::BindGroup {
        &self.groups[last][overfull]
    }
}

/// A list's planning kernels: `plan` over every brick, then `prepare` (the indirect arguments).
pub(crate) type ListPlanner<'a> = (&'a ComputeKernel, &'a ComputeKernel);

/// The tiling's pipelines (per device): `loam.bricks` and `loam.brick_flags`, and the layout of group 1 that every
/// simulation kernel shares, so one bind group over a list serves all of them.
#[derive(Debug)]
pub(crate) struct BrickPipelines {
    pub list_layout: wgpu::BindGroupLayout,
    plan_layout: wgpu::BindGroupLayout,
    flags_layout: wgpu::BindGroupLayout,
    plan: ComputeKernel,
    prepare: ComputeKernel,
    flags: ComputeKernel,
}

impl BrickPipelines {
    pub fn new(device: &wgpu::Device, tex: TextureLayout) -> Self {
        let list_layout = kernels::ADVECT.bind_group_layouts(device, tex).swap_remove(1);
        let layouts = BRICKS.bind_group_layouts(device, tex);
        let module = BRICKS.module(device, tex);
        let plan = BRICKS.pipeline(device, &module, &layouts, "plan_bricks", &[]);
        let prepare = BRICKS.pipeline(device, &module, &layouts, "prepare_bricks", &[]);
        let flags_layouts = BRICK_FLAGS.bind_group_layouts(device, tex);
        let module = BRICK_FLAGS.module(device, tex);
        let flags = BRICK_FLAGS.pipeline(device, &module, &flags_layouts, "plan_brick_flags", &[]);
        Self { list_layout, plan_layout: first_group(layouts), flags_layout: first_group(flags_layouts), plan, prepare, flags }
    }

    /// A simulation kernel's bind-group layouts, with the shared group 1.
    pub fn kernel_layouts(&self, device: &wgpu::Device, tex: TextureLayout, def: &KernelDef) -> Vec<wgpu::BindGroupLayout> {
        let mut layouts = def.bind_group_layouts(device, tex);
        layouts[1] = self.list_layout.clone();
        layouts
    }
}

/// A world's tiling in bricks (a service the stages use): the change, occupancy and overfull
/// flags the kernels set, the list of active bricks and advection's sources that `loam.bricks`
/// plans each step, and the sand model's per-brick flags.
#[derive(Debug)]
pub(crate) struct Bricks {
    pub uniforms: BrickUniforms,
    uniform_buffer: wgpu::Buffer,
    /// Change flags, ping-ponged: a step's plan reads `changed[last]`, its kernels set the other.
    changed: [wgpu::Buffer; 2],
    /// The active bricks (arguments at offset 0 of `args`).
    pub active_list: BrickList,
    /// The active bricks and the sources of advection around them (arguments at offset 12).
    pub source_list: BrickList,
    /// 1 per active brick.
    pub active: wgpu::Buffer,
    /// Bricks holding a voxel above capacity, ping-ponged over a step's passes: advection sets
    /// `overfull[0]`, pass p reads `overfull[(p - 1) % 2]` and sets the other.
    pub overfull: [wgpu::Buffer; 2],
    /// The same at the end of the last step.
    overfull_end: wgpu::Buffer,
    /// Active bricks that scattering advection's resolve must run on (see resolve_bricks.wgsl).
    pub must_resolve: wgpu::Buffer,
    /// The sand model's flags, cleared at the start of each step (slope_flags.wgsl): sand that
    /// does not fall (set by advection), a voxel sending slope flux (`loam.slope_flux`).
    pub slope_resting: wgpu::Buffer,
    pub slope_sending: wgpu::Buffer,
    /// Bricks holding sand, ping-ponged like `changed`: the plan reads `occupied[last]`, the
    /// kernels set the other.
    occupied: [wgpu::Buffer; 2],
    /// plan[last]: the planner's group when the last step's flags are in `changed[last]`.
    plan_groups: [wgpu::BindGroup; 2],
    /// flags[last]: `loam.brick_flags`'s group when the last step's are in `occupied[last]`.
    flag_groups: [wgpu::BindGroup; 2],
    /// The rock, a bit per voxel (`solid` in brick_list.wgsl), sized for the whole grid, and
    /// the bricks with rock within the kernels' reach (`rock_near`).
    solid: wgpu::Buffer,
    rock_near: wgpu::Buffer,
    last: usize,
}

/// A flag per brick, or a list of bricks ([count, ids...]), of a tiling of `total` bricks.
fn flags_bytes(total: u32) -> u64 {
    total as u64 * 4
}

fn buffer(device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
}

impl Bricks {
    pub fn new(device: &wgpu::Device, pipelines: &BrickPipelines, uniforms: BrickUniforms, voxels: usize) -> Result<Self> {
        use wgpu::BufferUsages as U;
        let flags = flags_bytes(uniforms.total);
        let uniform_buffer = buffer(device, "loam.bricks.uniforms", std::mem::size_of::<BrickUniforms>() as u64, U::UNIFORM | U::COPY_DST);
        let changed = [0, 1].map(|_| buffer(device, "loam.bricks.changed", flags, U::STORAGE | U::COPY_DST));
        let list = buffer(device, "loam.bricks.list", flags + 4, U::STORAGE | U::COPY_DST | U::COPY_SRC);
        let sources = buffer(device, "loam.bricks.sources", flags + 4, U::STORAGE | U::COPY_DST | U::COPY_SRC);
        let active = buffer(device, "loam.bricks.active", flags, U::STORAGE);
        let args = buffer(device, "loam.bricks.args", 24, U::STORAGE | U::INDIRECT);
        let overfull = [0, 1].map(|_| buffer(device, "loam.bricks.overfull", flags, U::STORAGE | U::COPY_SRC));
        let overfull_end = buffer(device, "loam.bricks.overfull_end", flags, U::STORAGE | U::COPY_DST);
        let occupied = [0, 1].map(|_| buffer(device, "loam.bricks.occupied", flags, U::STORAGE | U::COPY_DST));
        let must_resolve = buffer(device, "loam.bricks.must_resolve", flags, U::STORAGE);
        let slope_resting = buffer(device, "loam.bricks.slope_resting", flags, U::STORAGE | U::COPY_DST);
        let slope_sending = buffer(device, "loam.bricks.slope_sending", flags, U::STORAGE | U::COPY_DST);
        let solid = buffer(device, "loam.solid", voxels.div_ceil(32).max(1) as u64 * 4, U::STORAGE | U::COPY_DST);
        let rock_near = buffer(device, "loam.solid.near", flags, U::STORAGE | U::COPY_DST);
        let plan_groups = pair(|last| {
            use Resource::Buffer as B;
            let resources = [
                ("bricks", B("bricks", &uniform_buffer)),
                ("changed_last", B("changed", &changed[last])),
                ("changed_now", B("changed", &changed[1 - last])),
                ("active_list", B("active_list", &list)),
                ("source_list", B("source_list", &sources)),
                ("brick_active", B("active", &active)),
                ("dispatch_args", B("dispatch_args", &args)),
                ("occupied_last", B("occupied", &occupied[last])),
            ];
            BRICKS.bind_group(device, &pipelines.plan_layout, 0, &resources)
        })?;
        let flag_groups = pair(|last| {
            use Resource::Buffer as B;
            let resources = [
                ("bricks", B("bricks", &uniform_buffer)),
                ("brick_active", B("active", &active)),
                ("overfull_end", B("overfull_end", &overfull_end)),
                ("overfull_start", B("overfull", &overfull[0])),
                ("occupied_last", B("occupied", &occupied[last])),
                ("occupied_now", B("occupied", &occupied[1 - last])),
                ("must_resolve", B("must_resolve", &must_resolve)),
            ];
            BRICK_FLAGS.bind_group(device, &pipelines.flags_layout, 0, &resources)
        })?;
        let flagged = (&uniform_buffer, &changed, &overfull, &occupied, (&solid, &rock_near));
        let active_list = BrickList { groups: list_groups(device, pipelines, flagged, "active_list", &list)?, list, args: (args.clone(), 0) };
        let source_list = BrickList { groups: list_groups(device, pipelines, flagged, "source_list", &sources)?, list: sources, args: (args, 12) };
        Ok(Self {
            uniforms,
            uniform_buffer,
            changed,
            active_list,
            source_list,
            active,
            overfull,
            overfull_end,
            occupied,
            must_resolve,
            slope_resting,
            slope_sending,
            plan_groups,
            flag_groups,
            solid,
            rock_near,
            last: 0,
        })
    }

    /// A new list of the tiling's size for a stage to plan (`holds`: what it holds, like
    /// `overflow_list`), with 12 bytes of indirect arguments.
    pub fn new_list(&self, device: &wgpu::Device, pipelines: &BrickPipelines, holds: &'static str) -> Result<BrickList> {
        use wgpu::BufferUsages as U;
        let list = buffer(device, &format!("loam.bricks.{holds}"), flags_bytes(self.uniforms.total) + 4, U::STORAGE | U::COPY_DST);
        let args = buffer(device, &format!("loam.bricks.{holds}.args"), 12, U::STORAGE | U::INDIRECT);
        let flagged = (&self.uniform_buffer, &self.changed, &self.overfull, &self.occupied, (&self.solid, &self.rock_near));
        Ok(BrickList { groups: list_groups(device, pipelines, flagged, holds, &list)?, list, args: (args, 0) })
    }

    /// Writes the rock (the packed words of `Solid::gpu_words`) and the bricks near it under
    /// `params` (their reach follows K); the uniforms' `rock` says whether the kernels read it.
    pub fn write_solid(&self, queue: &wgpu::Queue, solid: &crate::Solid, params: &crate::SimParams) {
        queue.write_buffer(&self.solid, 0, bytemuck::cast_slice(&solid.gpu_words()));
        let near = solid.bricks_near(&self.uniforms, crate::tiling::rock_reach(params));
        queue.write_buffer(&self.rock_near, 0, bytemuck::cast_slice(&near));
    }

    /// Writes the tiling (after a parameter change, whose reach may differ).
    pub fn write_uniforms(&mut self, queue: &wgpu::Queue, uniforms: BrickUniforms) {
        self.uniforms = uniforms;
        queue.write_buffer(&self.uniform_buffer, 0, bytemuck::bytes_of(&uniforms));
    }

    /// Marks every brick changed (and possibly holding sand), so the next step runs on the
    /// whole grid.
    pub fn wake_all(&self, queue: &wgpu::Queue) {
        let ones = vec![1u32; self.uniforms.total as usize];
        queue.write_buffer(&self.changed[self.last], 0, bytemuck::cast_slice(&ones));
        queue.write_buffer(&self.occupied[self.last], 0, bytemuck::cast_slice(&ones));
    }

    /// Marks the bricks overlapping voxels `lo..hi` (per axis, clamped to the grid) changed.
    pub fn wake_box(&self, queue: &wgpu::Queue, lo: [u32; 3], hi: [u32; 3]) {
        let u = &self.uniforms;
        let first = [0, 1, 2].map(|a| (lo[a] / u.edge).min(u.grid[a]));
        let end = [0, 1, 2].map(|a| hi[a].div_ceil(u.edge).min(u.grid[a]));
        let run = end[0].saturating_sub(first[0]) as usize;
        if run == 0 {
            return;
        }
        // A run of bricks along x is contiguous in the flags.
        let ones = vec![1u32; run];
        for z in first[2]..end[2] {
            for y in first[1]..end[1] {
                let start = first[0] + u.grid[0] * (y + u.grid[1] * z);
                queue.write_buffer(&self.changed[self.last], start as u64 * 4, bytemuck::cast_slice(&ones));
                queue.write_buffer(&self.occupied[self.last], start as u64 * 4, bytemuck::cast_slice(&ones));
            }
        }
    }

    /// Records the planning of one step: the active list and advection's sources, the
    /// indirect arguments over them, then the flags that follow from them (in the same pass:
    /// each dispatch sees the last one's writes).
    pub fn encode_plan(&self, encoder: &mut wgpu::CommandEncoder, pipelines: &BrickPipelines, timer: Option<&mut GpuTimer>) {
        encoder.clear_buffer(&self.source_list.list, 0, Some(4));
        encoder.clear_buffer(&self.active_list.list, 0, Some(4));
        let timestamp_writes = timer.and_then(|t| t.pass_writes(pipelines.plan.label));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(pipelines.plan.label), timestamp_writes });
        let (x, y) = self.uniforms.plan_groups();
        pass.set_bind_group(0, &self.plan_groups[self.last], &[]);
        pass.set_pipeline(&pipelines.plan.pipeline);
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(&pipelines.prepare.pipeline);
        pass.dispatch_workgroups(1, 1, 1);
        pass.set_bind_group(0, &self.flag_groups[self.last], &[]);
        pass.set_pipeline(&pipelines.flags.pipeline);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// One list pass (labelled after `planner.plan`): clears `list`'s count, runs `plan` over
    /// every brick with `group`, then `prepare` (the list's indirect arguments).
    pub fn encode_list(&self, encoder: &mut wgpu::CommandEncoder, (plan, prepare): ListPlanner<'_>, group: &wgpu::BindGroup, list: &BrickList, timer: Option<&mut GpuTimer>) {
        encoder.clear_buffer(&list.list, 0, Some(4));
        let label = plan.label;
        let timestamp_writes = timer.and_then(|t| t.pass_writes(label));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
        pass.set_bind_group(0, group, &[]);
        pass.set_pipeline(&plan.pipeline);
        let (x, y) = self.uniforms.plan_groups();
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(&prepare.pipeline);
        pass.dispatch_workgroups(1, 1, 1);
    }

    /// Clears the sand model's flags, before a step's advection.
    pub fn clear_slope_flags(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.slope_resting, 0, None);
        encoder.clear_buffer(&self.slope_sending, 0, None);
    }

    /// Records the end of a step's overflow passes: their last flags become the step's.
    pub fn encode_overflow_end(&self, encoder: &mut wgpu::CommandEncoder, passes: u32) {
        let flags = flags_bytes(self.uniforms.total);
        encoder.copy_buffer_to_buffer(&self.overfull[(passes % 2) as usize], 0, &self.overfull_end, 0, flags);
    }

    /// The change and occupancy flags a step plans from when the last step's are copy `last`
    /// (a brush sets them where it changes the state, between steps).
    pub fn next_flags_after(&self, last: usize) -> (&wgpu::Buffer, &wgpu::Buffer) {
        (&self.changed[last], &self.occupied[last])
    }

    /// The solid's words (the rock, and a step's bodies).
    pub fn solid_buffer(&self) -> &wgpu::Buffer {
        &self.solid
    }

    /// The bricks near the solid.
    pub fn rock_near_buffer(&self) -> &wgpu::Buffer {
        &self.rock_near
    }

    /// The tiling's uniform buffer.
    pub fn uniform_buffer(&self) -> &wgpu::Buffer {
        &self.uniform_buffer
    }

    /// Which copy of the change flags this step's plan reads (the kernels set the other).
    pub fn last(&self) -> usize {
        self.last
    }

    /// Ends a step: its flags become the last step's.
    pub fn end_step(&mut self) {
        self.last = 1 - self.last;
    }
}

/// What group 1 binds besides the list: uniforms, the flags a kernel sets (changed, overfull,
/// occupied) and the rock (its bits, the bricks near it).
type Flagged<'a> = (&'a wgpu::Buffer, &'a [wgpu::Buffer; 2], &'a [wgpu::Buffer; 2], &'a [wgpu::Buffer; 2], (&'a wgpu::Buffer, &'a wgpu::Buffer));

/// group[last][o]: group 1 of the simulation kernels over `list`, setting `changed[1 - last]`,
/// `overfull[o]` and `occupied[1 - last]`.
fn list_groups(device: &wgpu::Device, pipelines: &BrickPipelines, (uniforms, changed, overfull, occupied, (solid, rock_near)): Flagged<'_>, holds: &'static str, list: &wgpu::Buffer) -> Result<[[wgpu::BindGroup; 2]; 2]> {
    use Resource::Buffer as B;
    pair(|last| {
        pair(|o| {
            let resources = [
                ("bricks", B("bricks", uniforms)),
                ("brick_list", B(holds, list)),
                ("brick_changed", B("changed", &changed[1 - last])),
                ("brick_overfull", B("overfull", &overfull[o])),
                ("brick_occupied", B("occupied", &occupied[1 - last])),
                ("solid", B("solid", solid)),
                ("rock_near", B("rock_near", rock_near)),
            ];
            kernels::ADVECT.bind_group(device, &pipelines.list_layout, 1, &resources)
        })
    })
}

/// Group 0's layout of a kernel's layouts.
pub(crate) fn first_group(layouts: Vec<wgpu::BindGroupLayout>) -> wgpu::BindGroupLayout {
    layouts.into_iter().next().expect("every kernel declares group 0")
}

/// `[f(0), f(1)]`, or the first error.
pub(crate) fn pair<T>(mut f: impl FnMut(usize) -> Result<T>) -> Result<[T; 2]> {
    Ok([f(0)?, f(1)?])
}
