//! Active bricks: the grid tiled in bricks, the change flags the kernels set, and the list of
//! bricks each step runs on, built on the GPU by `loam.bricks` (see `shaders/bricks.wgsl`) and
//! dispatched indirectly, so nothing is read back to decide what runs.

use crate::params::SimParams;
use crate::shaders::{BRICK, LIST_GROUP, MAX_GROUPS};
use crate::{Error, Result};

/// Brick edge (voxels) of a world made with [`crate::World::new`]; see `docs/performance.md`
/// for the measurement behind it.
pub const DEFAULT_BRICK_EDGE: u32 = 8;
/// Largest brick edge accepted.
pub const MAX_BRICK_EDGE: u32 = 32;
/// Most bricks along an axis: a list packs brick coordinates in 10 bits each.
pub const MAX_BRICKS_PER_AXIS: u32 = 1024;

/// A brick's id (x fastest) from its packed coordinates on a list (`pack_brick` in
/// `shaders/brick_uniforms.wgsl`).
pub fn unpack_brick_id(packed: u32, grid: [u32; 3]) -> u32 {
    let c = [packed & 1023, (packed >> 10) & 1023, packed >> 20];
    c[0] + grid[0] * (c[1] + grid[1] * c[2])
}

/// How a grid is tiled in bricks (`BrickUniforms` in `shaders/brick_uniforms.wgsl`).
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BrickUniforms {
    /// Bricks per axis.
    pub grid: [u32; 3],
    /// Voxels per brick edge.
    pub edge: u32,
    /// Workgroups per brick edge (`edge / BRICK`).
    pub groups_edge: u32,
    /// Bricks a change reaches in one step.
    pub reach: u32,
    /// Bricks in the grid.
    pub total: u32,
    /// Bricks from a voxel to the sources advection brings into it: ceil(K / edge).
    pub source_reach: u32,
    /// Bricks a change reaches upward beyond `reach`: the sand model's rest looks down
    /// SUPPORT_DEPTH voxels, so what lies above a change may change with it.
    pub lift: u32,
    /// Padding to the WGSL struct size.
    pub _pad: [u32; 3],
}

impl BrickUniforms {
    /// The tiling of a `size` grid in bricks of `edge` voxels, for steps with `params`.
    pub fn new(size: [u32; 3], edge: u32, params: &SimParams) -> Result<Self> {
        if edge < BRICK || !edge.is_power_of_two() || edge > MAX_BRICK_EDGE {
            return Err(Error::OutOfRange(format!("brick edge {edge} must be a power of two from {BRICK} to {MAX_BRICK_EDGE}")));
        }
        let grid = size.map(|d| d.div_ceil(edge));
        if let Some(&g) = grid.iter().find(|&&g| g > MAX_BRICKS_PER_AXIS) {
            return Err(Error::OutOfRange(format!("{g} bricks of {edge} voxels along an axis (at most {MAX_BRICKS_PER_AXIS})")));
        }
        let total = grid.iter().map(|&g| g as u64).product::<u64>();
        let total = u32::try_from(total).map_err(|_| Error::OutOfRange(format!("{total} bricks of {edge} voxels")))?;
        let source_reach = params.k.get().div_ceil(edge);
        let reach = reach_in_bricks(params, edge);
        let lift = (reach_in_voxels(params) + support_in_voxels(params)).div_ceil(edge) - reach;
        Ok(Self { grid, edge, groups_edge: edge / BRICK, reach, total, source_reach, lift, _pad: [0; 3] })
    }

    /// Workgroups of `plan_bricks` (one invocation per brick), as (x, y).
    pub fn plan_groups(&self) -> (u32, u32) {
        split_groups(self.total.div_ceil(LIST_GROUP))
    }
}

/// How far one step's update reaches, in voxels (Chebyshev): advection gathers from K, wind
/// looks one voxel upwind, the sand model's slope reads its neighbours' flux, which reads their
/// neighbours' columns (SLOPE_WINDOW levels up and down), and each overflow pass moves mass one
/// voxel. Upward a change reaches [`support_in_voxels`] further.
pub fn reach_in_voxels(params: &SimParams) -> u32 {
    let slope = if params.model == crate::Model::Sand { crate::cpu::slope::SLOPE_WINDOW as u32 + 1 } else { 0 };
    params.k.get() + params.has_wind() as u32 + slope + params.passes
}

/// How much further than [`reach_in_voxels`] a change reaches upward: the sand model's rest
/// looks SUPPORT_DEPTH voxels down for the floor.
pub fn support_in_voxels(params: &SimParams) -> u32 {
    if params.model == crate::Model::Sand {
        crate::cpu::SUPPORT_DEPTH as u32
    } else {
        0
    }
}

/// [`reach_in_voxels`] in bricks of `edge` voxels, rounded up.
pub fn reach_in_bricks(params: &SimParams, edge: u32) -> u32 {
    reach_in_voxels(params).div_ceil(edge)
}

/// `groups` workgroups in at most `MAX_GROUPS` per dimension, as (x, y) with x * y >= groups.
pub fn split_groups(groups: u32) -> (u32, u32) {
    let x = groups.min(MAX_GROUPS);
    (x, if x == 0 { 1 } else { groups.div_ceil(x) })
}

/// A world's brick buffers and bind groups.
#[derive(Debug)]
pub(crate) struct Bricks {
    pub uniforms: BrickUniforms,
    uniform_buffer: wgpu::Buffer,
    /// Change flags, ping-ponged: a step's plan reads `changed[last]`, its kernels set the other.
    changed: [wgpu::Buffer; 2],
    /// The active bricks, [count, ids...].
    pub list: wgpu::Buffer,
    /// The active bricks and the sources of advection around them, [count, ids...].
    pub source_list: wgpu::Buffer,
    /// The bricks of one overflow pass, [count, ids...].
    overflow_list: wgpu::Buffer,
    /// 1 per active brick.
    pub active: wgpu::Buffer,
    /// Indirect dispatch arguments over the active list (offset 0) and the sources (12).
    pub args: wgpu::Buffer,
    /// Indirect dispatch arguments of one overflow pass.
    pub overflow_args: wgpu::Buffer,
    /// Bricks holding a voxel above capacity, ping-ponged over a step's passes: advection sets
    /// `overfull[0]`, pass p reads `overfull[(p - 1) % 2]` and sets the other.
    overfull: [wgpu::Buffer; 2],
    /// The same at the end of the last step.
    overfull_end: wgpu::Buffer,
    /// Active bricks that scattering advection's resolve must run on (see resolve_bricks.wgsl).
    pub must_resolve: wgpu::Buffer,
    /// The bricks of the resolve, [count, ids...], and its indirect arguments.
    resolve_list: wgpu::Buffer,
    resolve_args: wgpu::Buffer,
    resolve_plan_group: wgpu::BindGroup,
    /// The sand model's flags, cleared at the start of each step (slope_flags.wgsl): sand that
    /// does not fall (set by advection), a voxel sending slope flux (`loam.slope_flux`).
    pub slope_resting: wgpu::Buffer,
    pub slope_sending: wgpu::Buffer,
    /// The bricks of one slope kernel, [count, ids...], its indirect arguments and planner group.
    slope_list: wgpu::Buffer,
    slope_args: wgpu::Buffer,
    slope_plan_group: wgpu::BindGroup,
    /// Bricks holding sand, ping-ponged like `changed`: the plan reads `occupied[last]`, the
    /// kernels set the other.
    occupied: [wgpu::Buffer; 2],
    /// plan[last]: the planner's group when the last step's flags are in `changed[last]`.
    plan_groups: [wgpu::BindGroup; 2],
    /// overflow_plan[o]: the group of the overflow pass reading `overfull[o]`.
    overflow_plan_groups: [wgpu::BindGroup; 2],
    /// kernel[list][last][o]: the simulation kernels' group 1 over `list`, setting
    /// `changed[1 - last]` and `overfull[o]`.
    kernel_groups: [[[wgpu::BindGroup; 2]; 2]; 5],
    last: usize,
}

/// Which list a kernel runs on.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Listed {
    /// The active bricks.
    Active = 0,
    /// The active bricks and the sources of advection around them.
    Sources = 1,
    /// The bricks of this overflow pass.
    Overflow = 2,
    /// The bricks scattering advection resolves.
    Resolve = 3,
    /// The bricks of a slope kernel (slope_bricks.wgsl).
    Slope = 4,
}

/// Which slope kernel a slope list is planned for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum SlopeList {
    /// `loam.slope_heights`: the bricks within two (along x and z) of an active one with sand
    /// that does not fall.
    Heights,
    /// `loam.slope_flux`: the active bricks with sand that does not fall.
    Flux,
    /// `loam.slope_apply`: those and the active bricks next to one that sends.
    Apply,
}

impl Bricks {
    pub fn new(
        device: &wgpu::Device,
        pipelines: &super::pipelines::SimPipelines,
        uniforms: BrickUniforms,
    ) -> Self {
        let buffer = |label, size: u64, usage| {
            device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
        };
        use wgpu::BufferUsages as U;
        let flags = uniforms.total as u64 * 4;
        let uniform_buffer = buffer("loam.bricks.uniforms", std::mem::size_of::<BrickUniforms>() as u64, U::UNIFORM | U::COPY_DST);
        let changed = [0, 1].map(|_| buffer("loam.bricks.changed", flags, U::STORAGE | U::COPY_DST));
        let list = buffer("loam.bricks.list", flags + 4, U::STORAGE | U::COPY_DST | U::COPY_SRC);
        let source_list = buffer("loam.bricks.sources", flags + 4, U::STORAGE | U::COPY_DST | U::COPY_SRC);
        let overflow_list = buffer("loam.bricks.overflow", flags + 4, U::STORAGE | U::COPY_DST);
        let active = buffer("loam.bricks.active", flags, U::STORAGE);
        let args = buffer("loam.bricks.args", 24, U::STORAGE | U::INDIRECT);
        let overflow_args = buffer("loam.bricks.overflow_args", 12, U::STORAGE | U::INDIRECT);
        let overfull = [0, 1].map(|_| buffer("loam.bricks.overfull", flags, U::STORAGE | U::COPY_SRC));
        let overfull_end = buffer("loam.bricks.overfull_end", flags, U::STORAGE | U::COPY_DST);
        let occupied = [0, 1].map(|_| buffer("loam.bricks.occupied", flags, U::STORAGE | U::COPY_DST));
        let must_resolve = buffer("loam.bricks.must_resolve", flags, U::STORAGE);
        let resolve_list = buffer("loam.bricks.resolve", flags + 4, U::STORAGE | U::COPY_DST);
        let resolve_args = buffer("loam.bricks.resolve_args", 12, U::STORAGE | U::INDIRECT);
        let slope_resting = buffer("loam.bricks.slope_resting", flags, U::STORAGE | U::COPY_DST);
        let slope_sending = buffer("loam.bricks.slope_sending", flags, U::STORAGE | U::COPY_DST);
        let slope_list = buffer("loam.bricks.slope", flags + 4, U::STORAGE | U::COPY_DST);
        let slope_args = buffer("loam.bricks.slope_args", 12, U::STORAGE | U::INDIRECT);
        let group = |label, layout, buffers: &[&wgpu::Buffer]| {
            device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries(buffers) })
        };
        let plan_groups = [0, 1].map(|last| {
            let buffers = [
                &uniform_buffer,
                &changed[last],
                &changed[1 - last],
                &list,
                &source_list,
                &active,
                &args,
                &overfull_end,
                &overfull[0],
                &occupied[last],
                &occupied[1 - last],
                &must_resolve,
            ];
            group("loam.bricks.plan", &pipelines.plan_layout, &buffers)
        });
        let overflow_plan_groups = [0, 1].map(|o| {
            let buffers = [&uniform_buffer, &overfull[o], &overfull[1 - o], &overflow_list, &overflow_args];
            group("loam.overflow_bricks.plan", &pipelines.overflow_plan_layout, &buffers)
        });
        let resolve_buffers = [&uniform_buffer, &active, &must_resolve, &resolve_list, &resolve_args];
        let resolve_plan_group = group("loam.resolve_bricks.plan", &pipelines.resolve_plan_layout, &resolve_buffers);
        let slope_buffers = [&uniform_buffer, &active, &slope_resting, &slope_sending, &slope_list, &slope_args];
        let slope_plan_group = group("loam.slope_bricks.plan", &pipelines.slope_plan_layout, &slope_buffers);
        let kernel_group = |listed, last: usize, o: usize| {
            group("loam.bricks.kernel", &pipelines.brick_list_layout, &[&uniform_buffer, listed, &changed[1 - last], &overfull[o], &occupied[1 - last]])
        };
        let kernel_groups = [&list, &source_list, &overflow_list, &resolve_list, &slope_list].map(|l| [0, 1].map(|last| [0, 1].map(|o| kernel_group(l, last, o))));
        Self {
            uniforms,
            uniform_buffer,
            changed,
            list,
            source_list,
            overflow_list,
            active,
            args,
            overflow_args,
            overfull,
            overfull_end,
            occupied,
            must_resolve,
            resolve_list,
            resolve_args,
            resolve_plan_group,
            slope_resting,
            slope_sending,
            slope_list,
            slope_args,
            slope_plan_group,
            plan_groups,
            overflow_plan_groups,
            kernel_groups,
            last: 0,
        }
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

    /// Records the planning of one step: the list, then the indirect arguments over it.
    pub fn encode_plan(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        plan: &wgpu::ComputePipeline,
        prepare: &wgpu::ComputePipeline,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        encoder.clear_buffer(&self.source_list, 0, Some(4));
        let group = &self.plan_groups[self.last];
        self.encode_list(encoder, "loam.bricks", &self.list, group, (plan, prepare), timestamp_writes);
    }

    /// One list pass: clears `list`'s count, runs `plan` over every brick with `group`, then
    /// `prepare` (the list's indirect arguments).
    fn encode_list(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: &str,
        list: &wgpu::Buffer,
        group: &wgpu::BindGroup,
        (plan, prepare): (&wgpu::ComputePipeline, &wgpu::ComputePipeline),
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        encoder.clear_buffer(list, 0, Some(4));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
        pass.set_bind_group(0, group, &[]);
        pass.set_pipeline(plan);
        let (x, y) = self.uniforms.plan_groups();
        pass.dispatch_workgroups(x, y, 1);
        pass.set_pipeline(prepare);
        pass.dispatch_workgroups(1, 1, 1);
    }

    /// Records the planning of overflow pass `pass` (from 1) of this step.
    pub fn encode_overflow_plan(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipelines: &super::pipelines::SimPipelines,
        pass: u32,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let group = &self.overflow_plan_groups[((pass - 1) % 2) as usize];
        let pipelines = (&pipelines.plan_overflow, &pipelines.prepare_overflow);
        self.encode_list(encoder, "loam.overflow_bricks", &self.overflow_list, group, pipelines, timestamp_writes);
    }

    /// Clears the sand model's flags, before a step's advection.
    pub fn clear_slope_flags(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.slope_resting, 0, None);
        encoder.clear_buffer(&self.slope_sending, 0, None);
    }

    /// Records the planning of a slope kernel's list (`list`'s flags must be set).
    pub fn encode_slope_plan(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipelines: &super::pipelines::SimPipelines,
        list: SlopeList,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let plan = match list {
            SlopeList::Heights => &pipelines.plan_slope_heights,
            SlopeList::Flux => &pipelines.plan_slope_flux,
            SlopeList::Apply => &pipelines.plan_slope_apply,
        };
        let pipelines = (plan, &pipelines.prepare_slope);
        self.encode_list(encoder, "loam.slope_bricks", &self.slope_list, &self.slope_plan_group, pipelines, timestamp_writes);
    }

    /// Records the planning of scattering advection's resolve (after its scatter).
    pub fn encode_resolve_plan(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipelines: &super::pipelines::SimPipelines,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let pipelines = (&pipelines.plan_resolve, &pipelines.prepare_resolve);
        self.encode_list(encoder, "loam.resolve_bricks", &self.resolve_list, &self.resolve_plan_group, pipelines, timestamp_writes);
    }

    /// Records the end of the overflow passes: their last flags become the step's.
    pub fn encode_overflow_end(&self, encoder: &mut wgpu::CommandEncoder, passes: u32) {
        let flags = self.uniforms.total as u64 * 4;
        encoder.copy_buffer_to_buffer(&self.overfull[(passes % 2) as usize], 0, &self.overfull_end, 0, flags);
    }

    /// The flags the next step plans from (a brush sets them where it changed the state).
    pub fn next_flags(&self) -> &wgpu::Buffer {
        &self.changed[self.last]
    }

    /// The occupancy flags the next step plans from (a brush sets them where it pours).
    pub fn next_occupied(&self) -> &wgpu::Buffer {
        &self.occupied[self.last]
    }

    /// The tiling's uniform buffer.
    pub fn uniform_buffer(&self) -> &wgpu::Buffer {
        &self.uniform_buffer
    }

    /// Group 1 of this step's simulation kernels running on `listed`, setting `overfull[o]`.
    pub fn kernel_group(&self, listed: Listed, overfull: usize) -> &wgpu::BindGroup {
        &self.kernel_groups[listed as usize][self.last][overfull]
    }

    /// The indirect arguments of a dispatch over `listed`: buffer and offset.
    pub fn indirect(&self, listed: Listed) -> (&wgpu::Buffer, u64) {
        match listed {
            Listed::Active => (&self.args, 0),
            Listed::Sources => (&self.args, 12),
            Listed::Overflow => (&self.overflow_args, 0),
            Listed::Resolve => (&self.resolve_args, 0),
            Listed::Slope => (&self.slope_args, 0),
        }
    }

    /// Ends a step: its flags become the last step's.
    pub fn end_step(&mut self) {
        self.last = 1 - self.last;
    }
}

fn entries<'a>(buffers: &[&'a wgpu::Buffer]) -> Vec<wgpu::BindGroupEntry<'a>> {
    buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect()
}
