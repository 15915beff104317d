//! A simulation world on the GPU: its state textures, the stages' bind groups and the brick
//! tiling. Pipelines are shared ([`SimPipelines`]). Its memory is allocated in
//! `world/allocate.rs`, brush strokes are in `world/brush.rs`, readbacks of its brick lists in
//! `world/inspect.rs`.

mod allocate;
mod bodies;
mod brush;
mod exchange;
mod inspect;
mod rest;

pub use rest::RunToRest;

use std::sync::Arc;

use allocate::{allocate, check_texture_limits, scatter_refused, Allocated, ACC_BYTES_PER_VOXEL, FLUX_BYTES_PER_VOXEL};

use super::bricks::Bricks;
use crate::model::DEFAULT_BRICK_EDGE;
use crate::tiling::BrickUniforms;
use super::pipelines::SimPipelines;
use super::resources::{read_texture_async, write_grid_texture};
use super::stages::advect::AdvectStage;
use super::stages::overflow::OverflowStage;
use super::stages::slope::SlopeStage;
use super::stages::wind::WindStage;
use super::stages::{Current, StepEncoder, WorldResources};
use super::timer::GpuTimer;
use crate::plan::{step_plan, Stage};
use crate::shaders::TextureLayout;
use crate::{Error, Result, SimParams, State, StepUniforms};

pub use super::stages::advect::Advection;

/// One simulation on the GPU. Mass and velocity live in ping-ponged 3D storage textures. Each
/// step runs only on the bricks that can change (see `gpu/bricks.rs`): a settled region sleeps
/// until sand moves near it, an edit touches it or the parameters change.
#[derive(Debug)]
pub struct World {
    pipelines: Arc<SimPipelines>,
    size: [u32; 3],
    params: SimParams,
    mass: [wgpu::Texture; 2],
    velocity: [wgpu::Texture; 2],
    /// What the stages bind: uniforms, views of the state, flux, heights, accumulators.
    resources: WorldResources,
    /// [poured lo, hi, dug lo, hi]: mass units moved by brush strokes since creation.
    brush_moved: wgpu::Buffer,
    stages: Stages,
    advection: Advection,
    /// Whether the accumulators of scattering fit the adapter's largest storage binding.
    scatter_fits: bool,
    current: Current,
    bricks: Bricks,
    /// The rock, as the state gave it (static: the kernels only read it).
    solid: crate::Solid,
    /// Sources and sinks, applied after every step; None without any.
    exchange: Option<exchange::GpuExchange>,
    /// What a world without sources and sinks counts as poured and drained (a world file's).
    exchanged_without: crate::Exchanged,
    /// Bodies (host side, shared with the CPU reference) and their buffers; the bricks near the
    /// rock alone (cached), and the poses of the last step with bodies.
    bodies: crate::body::Bodies,
    gpu_bodies: Option<bodies::GpuBodies>,
    rock_near_static: Option<Vec<u32>>,
    last_body_poses: Option<Vec<crate::Body>>,
    /// The device, for each step's staging buffer of body poses.
    device: wgpu::Device,
    steps: u64,
}

/// A world's stages (their bind groups and lists).
#[derive(Debug)]
struct Stages {
    advect: AdvectStage,
    wind: WindStage,
    slope: SlopeStage,
    overflow: OverflowStage,
}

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
        let limits = device.limits();
        check_texture_limits(&limits, pipelines.layout(), size)?;
        let brick_uniforms = BrickUniforms { rock: u32::from(!state.solid().is_empty()), ..BrickUniforms::new(size, brick_edge, &params)? };
        let Allocated { mass, velocity, flux, heights, acc, scatter_fits } = allocate(device, &limits, pipelines.layout(), size, &params, pipelines.advect.scatters())?;
        let view_dimension = Some(pipelines.layout().view_dimension());
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor { dimension: view_dimension, ..Default::default() });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.step_uniforms"),
            size: std::mem::size_of::<StepUniforms>() as u64,
            // Bound as storage where lavapipe would recompile a kernel at each dispatch (defs.rs).
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let resources = WorldResources {
            uniforms,
            mass: [view(&mass[0]), view(&mass[1])],
            velocity: [view(&velocity[0]), view(&velocity[1])],
            flux: view(&flux),
            heights: view(&heights),
            acc,
        };
        let mut bricks = Bricks::new(device, &pipelines.bricks, brick_uniforms, state.len())?;
        let (p, r) = (&*pipelines, &resources);
        let stages = Stages {
            advect: AdvectStage::new(device, &p.advect, &p.bricks, &bricks, r)?,
            wind: WindStage::new(device, &p.wind, r)?,
            slope: SlopeStage::new(device, &p.slope, &p.bricks, &bricks, r)?,
            overflow: OverflowStage::new(device, &p.overflow, &p.bricks, &bricks, r)?,
        };
        bricks.write_uniforms(queue, brick_uniforms);
        bricks.wake_all(queue);
        let world = Self {
            pipelines,
            size,
            mass,
            velocity,
            resources,
            brush_moved: brush::moved_counters(device),
            stages,
            advection: if scatter_fits { Advection::default_for(params.k) } else { Advection::Gather },
            scatter_fits,
            current: Current::default(),
            bricks,
            solid: state.solid().clone(),
            exchange: None,
            bodies: crate::body::Bodies::default(),
            gpu_bodies: None,
            rock_near_static: None,
            last_body_poses: None,
            device: device.clone(),
            steps: 0,
            exchanged_without: crate::Exchanged::default(),
            params,
        };
        world.write_uniforms(queue);
        world.write_state_textures(queue, state);
        Ok(world)
    }

    fn write_uniforms(&self, queue: &wgpu::Queue) {
        queue.write_buffer(&self.resources.uniforms, 0, bytemuck::bytes_of(&self.params.uniforms(self.size)));
    }

    fn write_state_textures(&self, queue: &wgpu::Queue, state: &State) {
        self.bricks.write_solid(queue, state.solid(), &self.params);
        write_grid_texture(queue, &self.mass[self.current.mass], self.size, bytemuck::cast_slice(&state.mass), 4);
        write_grid_texture(queue, &self.velocity[self.current.velocity], self.size, bytemuck::cast_slice(&state.velocity), 16);
    }

    /// Replaces the parameters of later steps. Steps recorded but not yet submitted also see the
    /// new values (they share one uniform buffer), so change parameters between submissions.
    /// Wakes every brick: the next step runs on the whole grid under the new parameters.
    pub fn set_params(&mut self, queue: &wgpu::Queue, params: SimParams) -> Result<()> {
        params.validate()?;
        if !self.scatter_fits && params.k.get() > crate::params::SEED_MAX_K {
            return Err(scatter_refused(self.pipelines.advect.scatters(), self.size, &self.device.limits()));
        }
        let bricks = BrickUniforms { rock: self.bricks.uniforms.rock, ..BrickUniforms::new(self.size, self.bricks.uniforms.edge, &params)? };
        self.rewrite_exchange(queue, &params)?;
        // The solid is rewritten from the rock: the next step writes the bodies in again.
        self.rock_near_static = None;
        self.bodies.invalidate();
        self.params = params;
        self.write_uniforms(queue);
        self.bricks.write_uniforms(queue, bricks);
        // The reach of the rock checks follows K.
        self.bricks.write_solid(queue, &self.solid, &self.params);
        self.bricks.wake_all(queue);
        Ok(())
    }

    /// Replaces the state (same grid size), its rock included, and wakes every brick.
    pub fn set_state(&mut self, queue: &wgpu::Queue, state: &State) -> Result<()> {
        if state.size() != self.size {
            return Err(Error::SizeMismatch { got: state.size(), expected: self.size });
        }
        if let Some(ex) = &self.exchange {
            self.check_exchange(&ex.exchange, state.solid(), &self.params)?;
        }
        self.solid = state.solid().clone();
        self.rewrite_exchange(queue, &self.params)?;
        self.rock_near_static = None;
        self.bodies.invalidate();
        let rock = u32::from(!self.solid.is_empty() || !self.bodies.bodies.is_empty());
        if rock != self.bricks.uniforms.rock {
            let uniforms = BrickUniforms { rock, ..self.bricks.uniforms };
            self.bricks.write_uniforms(queue, uniforms);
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
        &self.mass[self.current.mass]
    }

    /// A view of [`World::mass_texture`].
    pub fn mass_view(&self) -> &wgpu::TextureView {
        &self.resources.mass[self.current.mass]
    }

    /// How the grid textures are laid out (3D, or 2D arrays on GL).
    pub fn texture_layout(&self) -> TextureLayout {
        self.pipelines.layout()
    }

    /// The texture holding the current velocity (Rgba32Sint, `VEL_ONE` units per voxel/s, in
    /// x, y, z; w is the sand model's carried fraction of a voxel, see `shaders/contact.wgsl`).
    pub fn velocity_texture(&self) -> &wgpu::Texture {
        &self.velocity[self.current.velocity]
    }

    /// Compute passes a step records for moving bodies, beyond [`World::passes_per_step`]:
    /// `loam.body.push`, `loam.body.settle` and `loam.body.contact`.
    pub const BODY_PASSES: u32 = 3;

    /// The most compute passes one step records with `params` (the brick list's, then each
    /// stage's): the capacity a [`GpuTimer`] needs to time every pass of a step without bodies
    /// ([`World::BODY_PASSES`] more with them).
    pub fn passes_per_step(params: &SimParams) -> u32 {
        1 + step_plan(params).iter().map(|s| s.gpu_passes()).sum::<u32>()
    }

    /// Records one step into `encoder`: the active-brick list (`loam.bricks`), then advection
    /// (with gravity), wind if any, and the overflow passes over it, each as its own compute pass
    /// labelled after its kernel.
    pub fn encode_step(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_step_timed(encoder, None);
    }

    /// [`World::encode_step`], writing a timestamp pair around each pass (the bodies' too) into
    /// `timer` when given, as far as its capacity goes.
    pub fn encode_step_timed(&mut self, encoder: &mut wgpu::CommandEncoder, mut timer: Option<&mut GpuTimer>) {
        let frame = self.begin_bodies(encoder, timer.as_deref_mut());
        let (p, stages, params) = (&*self.pipelines, &self.stages, &self.params);
        let plan = step_plan(params);
        let mut step = StepEncoder { encoder, timer: timer.as_deref_mut(), bricks: &self.bricks, current: self.current };
        self.bricks.encode_plan(step.encoder, &p.bricks, step.timer.as_deref_mut());
        if plan.contains(&Stage::Slope) {
            stages.slope.begin_step(&mut step);
        }
        let mut overflow_passes = 0;
        for stage in plan {
            match stage {
                Stage::Advect { k } => stages.advect.encode(&p.advect, &mut step, k, params.model, self.advection),
                Stage::Wind => stages.wind.encode(&p.wind, &mut step),
                Stage::Slope => stages.slope.encode(&p.slope, &mut step, params.flow),
                Stage::Overflow(h) => {
                    overflow_passes += 1;
                    stages.overflow.encode(&p.overflow, &mut step, h, overflow_passes);
                }
            }
        }
        stages.overflow.finish(&mut step, overflow_passes);
        self.current = step.current;
        self.bricks.end_step();
        self.end_bodies(encoder, frame, timer);
        // Sources and sinks, between this step and the next, as a brush stroke would be.
        self.encode_exchange(encoder);
        self.steps += 1;
    }

    /// How advection is computed.
    pub fn advection(&self) -> Advection {
        self.advection
    }

    /// Chooses how advection is computed (same bits either way). [`Advection::Gather`] applies
    /// to the seed's K only; a larger K scatters whatever is chosen. A world whose grid is too
    /// large for scattering's accumulators on this adapter, or on a device that allows fewer
    /// storage buffers per stage than scattering binds (WebGPU's default 8), keeps gathering.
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

    /// Reads the current state back (waits for the GPU; in a browser use [`World::read_state_async`]).
    pub fn read_state(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<State> {
        super::resources::block_on_readback("World::read_state", self.read_state_async(device, queue))
    }

    /// Reads the current state back without blocking (what a browser page can do). The future
    /// borrows nothing (it can be spawned); the copies are submitted when it is first polled,
    /// so the state it reads is the world's as of then.
    pub fn read_state_async(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> impl std::future::Future<Output = Result<State>> + 'static {
        let (device, queue) = (device.clone(), queue.clone());
        let (mass, velocity) = (self.mass_texture().clone(), self.velocity_texture().clone());
        let (size, solid) = (self.size, self.solid.clone());
        async move {
            let mass: Vec<u32> = read_texture_async(&device, &queue, &mass, size, 4).await?;
            let velocity: Vec<[i32; 4]> = read_texture_async(&device, &queue, &velocity, size, 16).await?;
            let mut state = State::from_fields(size, mass, velocity)?;
            state.set_solid_unchecked(solid);
            Ok(state)
        }
    }

    /// Sets the step count a world goes on from (a world file's): it numbers the bodies' forces.
    pub fn set_steps(&mut self, steps: u64) {
        self.steps = steps;
    }

    /// The rock (static: what the state given to [`World::new`] or [`World::set_state`] held).
    pub fn solid(&self) -> &crate::Solid {
        &self.solid
    }
}
