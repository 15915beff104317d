//! A simulation world on the GPU: its state textures and bind groups. Pipelines are shared.
//! Brush strokes are in `world/brush.rs`, readbacks of its brick lists in `world/inspect.rs`.

mod brush;
mod inspect;

use std::sync::Arc;

use super::bricks::{BrickUniforms, Bricks, Listed, SlopeList, DEFAULT_BRICK_EDGE};
use super::pipelines::{SimPipelines, FLUX_FORMAT, MASS_FORMAT, VELOCITY_FORMAT};
use super::resources::{grid_texture, read_texture, write_grid_texture};
use super::timer::GpuTimer;
use crate::plan::{step_plan, Kernel};
use crate::shaders::TextureLayout;
use crate::{Error, Reach, Result, SimParams, State, StepUniforms};

/// One simulation on the GPU. Mass and velocity live in ping-ponged 3D storage textures. Each
/// step runs only on the bricks that can change (see [`super::bricks`]): a settled region sleeps
/// until sand moves near it, an edit touches it or the parameters change.
#[derive(Debug)]
pub struct World {
    pipelines: Arc<SimPipelines>,
    size: [u32; 3],
    params: SimParams,
    uniforms: wgpu::Buffer,
    mass: [wgpu::Texture; 2],
    velocity: [wgpu::Texture; 2],
    mass_views: [wgpu::TextureView; 2],
    velocity_views: [wgpu::TextureView; 2],
    /// [poured lo, hi, dug lo, hi]: mass units moved by brush strokes since creation.
    brush_moved: wgpu::Buffer,
    /// advect[mass_in][velocity_in]: writes the other two.
    advect_groups: [[wgpu::BindGroup; 2]; 2],
    /// wind[mass][velocity_in]: writes the other velocity.
    wind_groups: [[wgpu::BindGroup; 2]; 2],
    /// overflow[mass_in]: writes the other mass.
    overflow_groups: [wgpu::BindGroup; 2],
    /// scatter[mass_in][velocity_in]: accumulates, then resolves into the other two.
    scatter_groups: [[wgpu::BindGroup; 2]; 2],
    /// The sand model's slope: flux[mass][velocity] writes the flux texture, apply[mass][velocity]
    /// reads it and writes the other two.
    slope_flux_groups: [[wgpu::BindGroup; 2]; 2],
    /// heights[mass]: `loam.slope_heights` from that mass texture.
    slope_heights_groups: [wgpu::BindGroup; 2],
    slope_apply_groups: [[wgpu::BindGroup; 2]; 2],
    advection: Advection,
    /// Whether the accumulators of scattering fit the adapter's largest storage binding.
    scatter_fits: bool,
    scatter_limit: u64,
    current_mass: usize,
    current_velocity: usize,
    bricks: Bricks,
    steps: u64,
}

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

/// Fails when `size` exceeds the adapter's texture limits in `layout`.
fn check_texture_limits(limits: &wgpu::Limits, layout: TextureLayout, size: [u32; 3]) -> Result<()> {
    let too_large = match layout {
        TextureLayout::Volume => (size.iter().any(|&d| d > limits.max_texture_dimension_3d))
            .then_some(("the adapter's largest 3D texture per dimension", limits.max_texture_dimension_3d)),
        TextureLayout::Layers => (size[0] > limits.max_texture_dimension_2d || size[1] > limits.max_texture_dimension_2d)
            .then_some(("the adapter's largest 2D texture per dimension", limits.max_texture_dimension_2d))
            .or((size[2] >= limits.max_texture_array_layers)
                .then_some(("the adapter's most texture layers", limits.max_texture_array_layers - 1))),
    };
    match too_large {
        Some((what, limit)) => Err(Error::GridTooLarge { size, what, limit: limit as u64 }),
        None => Ok(()),
    }
}

/// A world's state textures and advection's accumulators.
struct Allocated {
    mass: [wgpu::Texture; 2],
    velocity: [wgpu::Texture; 2],
    /// The sand model's slope flux (`loam.slope_flux` to `loam.slope_apply`).
    flux: wgpu::Texture,
    /// The sand model's local heights (`loam.slope_heights` to the slope kernels).
    heights: wgpu::Texture,
    acc: wgpu::Buffer,
    /// Whether the accumulators fit the adapter's largest storage binding (else a stand-in).
    scatter_fits: bool,
}

/// Allocates a world's state under error scopes: a grid the device cannot hold is an error
/// naming what it needed, never an abort.
fn allocate(device: &wgpu::Device, limits: &wgpu::Limits, layout: TextureLayout, size: [u32; 3], params: &SimParams) -> Result<Allocated> {
    let texture = |label, format| grid_texture(device, layout, size, label, format);
    let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let invalid = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let mass = [texture("loam.mass.0", MASS_FORMAT), texture("loam.mass.1", MASS_FORMAT)];
    let velocity = [texture("loam.velocity.0", VELOCITY_FORMAT), texture("loam.velocity.1", VELOCITY_FORMAT)];
    let flux = texture("loam.slope.flux", FLUX_FORMAT);
    let heights = texture("loam.slope.heights", MASS_FORMAT);
    let voxels: u64 = size.iter().map(|&d| d as u64).product();
    // Scattering needs its accumulators in one storage binding; where the adapter's largest
    // binding is smaller (lavapipe: 128 MiB, about 160³ at 32 bytes a voxel), the world gathers (K <= 3).
    let acc_bytes = voxels * ACC_BYTES_PER_VOXEL;
    let scatter_fits = acc_bytes <= limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    let acc = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.advect.acc"),
        size: if scatter_fits { acc_bytes.max(4) } else { 4 },
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let invalid = pollster::block_on(invalid.pop());
    if let Some(e) = pollster::block_on(out_of_memory.pop()).or(invalid) {
        return Err(Error::DeviceMemory {
            what: "the world's state textures and accumulators",
            bytes: World::DEVICE_BYTES_PER_VOXEL * voxels,
            message: e.to_string().lines().next().unwrap_or_default().to_string(),
        });
    }
    if !scatter_fits && params.k.get() > crate::params::SEED_MAX_K {
        return Err(Error::GridTooLarge { size, what: SCATTER_LIMIT, limit: limits.max_storage_buffer_binding_size });
    }
    Ok(Allocated { mass, velocity, flux, heights, acc, scatter_fits })
}

/// What a grid too large to scatter exceeds, when K needs scattering.
const SCATTER_LIMIT: &str = "what K above 3 needs: 32 bytes a voxel in one storage binding, and the adapter's largest binding in bytes is";

/// Bytes per voxel of advection's accumulators (`ACC_WORDS` u32 in advect_scatter.wgsl).
const ACC_BYTES_PER_VOXEL: u64 = 8 * 4;
/// Bytes per voxel of the sand model's slope flux (`FLUX_FORMAT`) and local heights.
const FLUX_BYTES_PER_VOXEL: u64 = 16 + 4;

impl World {
    /// Device bytes per voxel of a world: mass and velocity, twice (ping-pong), the
    /// accumulators of scattering advection and the sand model's slope flux and heights.
    pub const DEVICE_BYTES_PER_VOXEL: u64 = 2 * State::BYTES_PER_VOXEL + ACC_BYTES_PER_VOXEL + FLUX_BYTES_PER_VOXEL;

    /// Creates a world holding `state` on `device`, in bricks of [`DEFAULT_BRICK_EDGE`] voxels.
    /// Fails if the grid exceeds the device's 3D texture limit or the parameters are invalid.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        pipelines: Arc<SimPipelines>,
        state: &State,
        params: SimParams,
    ) -> Result<Self> {
        Self::with_brick_edge(device, queue, pipelines, state, params, DEFAULT_BRICK_EDGE)
    }

    /// [`World::new`] with bricks of `brick_edge` voxels (4, 8, 16 or 32). Results
    /// are the same bits for every brick edge; only the cost differs.
    pub fn with_brick_edge(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        pipelines: Arc<SimPipelines>,
        state: &State,
        params: SimParams,
        brick_edge: u32,
    ) -> Result<Self> {
        params.validate()?;
        let size = state.size();
        let params_k = params.k;
        let limits = device.limits();
        check_texture_limits(&limits, pipelines.layout(), size)?;
        let brick_uniforms = BrickUniforms::new(size, brick_edge, &params)?;
        let Allocated { mass, velocity, flux, heights, acc, scatter_fits } = allocate(device, &limits, pipelines.layout(), size, &params)?;
        let view_dimension = Some(pipelines.layout().view_dimension());
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor { dimension: view_dimension, ..Default::default() });
        let mass_views = [view(&mass[0]), view(&mass[1])];
        let flux_view = view(&flux);
        let heights_view = view(&heights);
        let velocity_views = [view(&velocity[0]), view(&velocity[1])];
        let vv = &velocity_views;
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.step_uniforms"),
            size: std::mem::size_of::<StepUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut bricks = Bricks::new(device, &pipelines, brick_uniforms);
        let (slope_resting, slope_sending) = (&bricks.slope_resting, &bricks.slope_sending);
        let group_with = |label, layout, views: &[&wgpu::TextureView], buffers: &[&wgpu::Buffer]| {
            let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }];
            for (i, v) in views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: i as u32 + 1, resource: wgpu::BindingResource::TextureView(v) });
            }
            for (i, b) in buffers.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: (views.len() + i) as u32 + 1, resource: b.as_entire_binding() });
            }
            device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
        };
        let group = |label, layout, views: &[&wgpu::TextureView]| group_with(label, layout, views, &[]);
        let mv = &mass_views;
        let advect_groups = [0, 1].map(|m| {
            [0, 1].map(|v| group_with("loam.advect.group", &pipelines.advect_layout, &[&mv[m], &vv[v], &mv[1 - m], &vv[1 - v]], &[slope_resting]))
        });
        let wind_groups =
            [0, 1].map(|m| [0, 1].map(|v| group("loam.wind.group", &pipelines.wind_layout, &[&mv[m], &vv[v], &vv[1 - v]])));
        let overflow_groups = [0, 1].map(|m| group("loam.overflow.group", &pipelines.overflow_layout, &[&mv[m], &mv[1 - m]]));
        let scatter_groups = [0, 1].map(|m| {
            [0, 1].map(|v| {
                let views = [&mv[m], &vv[v], &mv[1 - m], &vv[1 - v]];
                group_with("loam.advect_scatter.group", &pipelines.scatter_layout, &views, &[&acc, &bricks.active, &bricks.must_resolve, slope_resting])
            })
        });

        let slope_heights_groups = [0, 1].map(|m| group("loam.slope_heights.group", &pipelines.slope_heights_layout, &[&mv[m], &heights_view]));
        let slope_flux_groups = [0, 1].map(|m| {
            [0, 1].map(|v| group_with("loam.slope_flux.group", &pipelines.slope_flux_layout, &[&mv[m], &vv[v], &flux_view, &heights_view], &[slope_sending]))
        });
        let slope_apply_groups = [0, 1].map(|m| {
            [0, 1].map(|v| {
                let views = [&mv[m], &vv[v], &flux_view, &mv[1 - m], &vv[1 - v], &heights_view];
                group_with("loam.slope_apply.group", &pipelines.slope_apply_layout, &views, &[slope_resting, slope_sending])
            })
        });
        bricks.write_uniforms(queue, brick_uniforms);
        bricks.wake_all(queue);
        let brush_moved = brush::moved_counters(device);
        let world = Self {
            pipelines,
            size,
            params,
            uniforms,
            mass,
            velocity,
            mass_views,
            velocity_views,
            brush_moved,
            advect_groups,
            wind_groups,
            overflow_groups,
            scatter_groups,
            slope_heights_groups,
            slope_flux_groups,
            slope_apply_groups,
            advection: if scatter_fits { Advection::default_for(params_k) } else { Advection::Gather },
            scatter_fits,
            scatter_limit: limits.max_storage_buffer_binding_size,
            current_mass: 0,
            current_velocity: 0,
            bricks,
            steps: 0,
        };
        world.write_uniforms(queue);
        world.write_state_textures(queue, state);
        Ok(world)
    }

    fn write_uniforms(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&self.params.uniforms(self.size)));
    }

    fn write_state_textures(&self, queue: &wgpu::Queue, state: &State) {
        write_grid_texture(queue, &self.mass[self.current_mass], self.size, bytemuck::cast_slice(&state.mass), 4);
        write_grid_texture(queue, &self.velocity[self.current_velocity], self.size, bytemuck::cast_slice(&state.velocity), 16);
    }

    /// Replaces the parameters of later steps. Steps recorded but not yet submitted also see the
    /// new values (they share one uniform buffer), so change parameters between submissions.
    /// Wakes every brick: the next step runs on the whole grid under the new parameters.
    pub fn set_params(&mut self, queue: &wgpu::Queue, params: SimParams) -> Result<()> {
        params.validate()?;
        if !self.scatter_fits && params.k.get() > crate::params::SEED_MAX_K {
            return Err(Error::GridTooLarge { size: self.size, what: SCATTER_LIMIT, limit: self.scatter_limit });
        }
        let bricks = BrickUniforms::new(self.size, self.bricks.uniforms.edge, &params)?;
        self.params = params;
        self.write_uniforms(queue);
        self.bricks.write_uniforms(queue, bricks);
        self.bricks.wake_all(queue);
        Ok(())
    }

    /// Replaces the state (same grid size) and wakes every brick.
    pub fn set_state(&mut self, queue: &wgpu::Queue, state: &State) -> Result<()> {
        if state.size() != self.size {
            return Err(Error::SizeMismatch { got: state.size(), expected: self.size });
        }
        self.write_state_textures(queue, state);
        self.bricks.wake_all(queue);
        Ok(())
    }

    /// Wakes the bricks overlapping voxels `lo..hi` (per axis; clamped to the grid). Call it
    /// after writing into the state textures yourself, or the bricks there may sleep on.
    pub fn wake_box(&self, queue: &wgpu::Queue, lo: [u32; 3], hi: [u32; 3]) {
        self.bricks.wake_box(queue, lo, hi);
    }

    /// How the grid is tiled in bricks.
    pub fn bricks(&self) -> &BrickUniforms {
        &self.bricks.uniforms
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// Grid size.
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Steps recorded so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The texture holding the current mass (R32Uint, `MASS_ONE` units per capacity), for
    /// surface extraction and rendering. It changes between steps: fetch it after each.
    pub fn mass_texture(&self) -> &wgpu::Texture {
        &self.mass[self.current_mass]
    }

    /// A view of [`World::mass_texture`].
    pub fn mass_view(&self) -> &wgpu::TextureView {
        &self.mass_views[self.current_mass]
    }

    /// How the grid textures are laid out (3D, or 2D arrays on GL).
    pub fn texture_layout(&self) -> TextureLayout {
        self.pipelines.layout()
    }

    /// The texture holding the current velocity (Rgba32Sint, `VEL_ONE` units per voxel/s, in
    /// x, y, z; w is the sand model's carried fraction of a voxel, see `shaders/contact.wgsl`).
    pub fn velocity_texture(&self) -> &wgpu::Texture {
        &self.velocity[self.current_velocity]
    }

    /// The kernels one step dispatches with the current parameters.
    pub fn plan(&self) -> Vec<Kernel> {
        step_plan(&self.params)
    }

    /// Records one step into `encoder`: the active-brick list (`loam.bricks`), then advection
    /// (with gravity), wind if any, and the overflow passes over it, each as its own compute pass
    /// labelled after its kernel.
    pub fn encode_step(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_step_timed(encoder, None);
    }

    /// [`World::encode_step`], writing a timestamp pair around each kernel into `timer` when given.
    pub fn encode_step_timed(&mut self, encoder: &mut wgpu::CommandEncoder, mut timer: Option<&mut GpuTimer>) {
        let plan_writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.bricks"));
        self.bricks.encode_plan(encoder, &self.pipelines.plan_bricks, &self.pipelines.prepare_bricks, plan_writes);
        let mut pass_number = 0;
        let plan = step_plan(&self.params);
        if plan.contains(&Kernel::Slope) {
            self.bricks.clear_slope_flags(encoder);
        }
        for kernel in plan {
            let (m, v) = (self.current_mass, self.current_velocity);
            match kernel {
                Kernel::Advect { k } => {
                    if let Some(gather) = self.pipelines.gather(k, self.params.model).filter(|_| self.advection == Advection::Gather) {
                        let writes = timer.as_deref_mut().and_then(|t| t.pass_writes(kernel.label()));
                        self.dispatch(encoder, kernel.label(), gather, &self.advect_groups[m][v], Listed::Active, 0, writes);
                    } else {
                        let group = &self.scatter_groups[m][v];
                        let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.advect.scatter"));
                        let (scatter, resolve) = self.pipelines.scatter(self.params.model);
                        self.dispatch(encoder, "loam.advect.scatter", scatter, group, Listed::Sources, 0, writes);
                        let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.resolve_bricks"));
                        self.bricks.encode_resolve_plan(encoder, &self.pipelines, writes);
                        let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.advect.resolve"));
                        self.dispatch(encoder, "loam.advect.resolve", resolve, group, Listed::Resolve, 0, writes);
                    }
                    self.current_mass = 1 - m;
                    self.current_velocity = 1 - v;
                }
                Kernel::Wind => {
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes(kernel.label()));
                    self.dispatch(encoder, kernel.label(), self.pipelines.pipeline(kernel, self.params.model), &self.wind_groups[m][v], Listed::Active, 0, writes);
                    self.current_velocity = 1 - v;
                }
                Kernel::Slope => {
                    // Over the bricks where sand does not fall (and their neighbours), in place:
                    // apply, then its result copied back (slope_bricks.wgsl).
                    let p = &self.pipelines;
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_bricks.heights"));
                    self.bricks.encode_slope_plan(encoder, p, SlopeList::Heights, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_heights"));
                    self.dispatch(encoder, "loam.slope_heights", &p.slope_heights, &self.slope_heights_groups[m], Listed::Slope, 0, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_bricks.flux"));
                    self.bricks.encode_slope_plan(encoder, p, SlopeList::Flux, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_flux"));
                    self.dispatch(encoder, "loam.slope_flux", &p.slope_flux, &self.slope_flux_groups[m][v], Listed::Slope, 0, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_bricks.apply"));
                    self.bricks.encode_slope_plan(encoder, p, SlopeList::Apply, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_apply"));
                    self.dispatch(encoder, "loam.slope_apply", &p.slope_apply, &self.slope_apply_groups[m][v], Listed::Slope, 0, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.slope_apply.copy_back"));
                    let back = &self.slope_apply_groups[1 - m][1 - v];
                    self.dispatch(encoder, "loam.slope_apply.copy_back", &p.slope_copy_back, back, Listed::Slope, 0, writes);
                }
                Kernel::Overflow(_) => {
                    // In place, near overfull voxels only: the pass, then its result copied back.
                    pass_number += 1;
                    let o = (pass_number % 2) as usize;
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.overflow_bricks"));
                    self.bricks.encode_overflow_plan(encoder, &self.pipelines, pass_number, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes(kernel.label()));
                    self.dispatch(encoder, kernel.label(), self.pipelines.pipeline(kernel, self.params.model), &self.overflow_groups[m], Listed::Overflow, o, writes);
                    let writes = timer.as_deref_mut().and_then(|t| t.pass_writes("loam.overflow.copy_back"));
                    let copy_back = &self.pipelines.copy_back;
                    self.dispatch(encoder, "loam.overflow.copy_back", copy_back, &self.overflow_groups[1 - m], Listed::Overflow, o, writes);
                }
            }
        }
        if pass_number > 0 {
            self.bricks.encode_overflow_end(encoder, pass_number);
        }
        self.bricks.end_step();
        self.steps += 1;
    }

    /// One compute pass of `pipeline` over the bricks of `listed`, setting the overfull flags
    /// `overfull` (0 for advection, the pass's parity for overflow).
    #[allow(clippy::too_many_arguments)] // a pass is all of these; a struct would only rename them
    fn dispatch(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        listed: Listed,
        overfull: usize,
        timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.set_bind_group(1, self.bricks.kernel_group(listed, overfull), &[]);
        let (args, offset) = self.bricks.indirect(listed);
        pass.dispatch_workgroups_indirect(args, offset);
    }

    /// How advection is computed.
    pub fn advection(&self) -> Advection {
        self.advection
    }

    /// Chooses how advection is computed (same bits either way). [`Advection::Gather`] applies
    /// to the seed's K only; a larger K scatters whatever is chosen. A world whose grid is too
    /// large for scattering's accumulators on this adapter keeps gathering.
    pub fn set_advection(&mut self, advection: Advection) {
        self.advection = if self.scatter_fits { advection } else { Advection::Gather };
    }

    /// Records `n` steps into one encoder and submits it.
    pub fn step(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, n: u32) {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.step") });
        for _ in 0..n {
            self.encode_step(&mut encoder);
        }
        queue.submit([encoder.finish()]);
    }

    /// Reads the current state back (waits for the GPU).
    pub fn read_state(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<State> {
        let mass: Vec<u32> = read_texture(device, queue, self.mass_texture(), self.size, 4)?;
        let velocity: Vec<[i32; 4]> = read_texture(device, queue, self.velocity_texture(), self.size, 16)?;
        State::from_fields(self.size, mass, velocity)
    }
}
