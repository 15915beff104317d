//! Measuring the kernels: a plain copy kernel over the simulation's own storage as the roofline
//! (the bandwidth any kernel over this state can reach), a stopwatch that takes GPU time from
//! timestamp queries when the device has them and wall time after waiting for the queue
//! otherwise, and [`measure_kernels`], the per-kernel table that `loam bench` and a plain test
//! share (the criterion benchmarks in `benches/` use the same stopwatch and byte model).
//!
//! # Byte model
//! Effective bandwidth = bytes a kernel must minimally read + write per voxel × voxels / time,
//! with every texel read once and written once (neighbour reads served from cache):
//!
//! | kernel | reads | writes | bytes/voxel |
//! |---|---|---|---|
//! | `loam.copy` | mass 4 + velocity 16 | mass 4 + velocity 16 | 40 |
//! | `loam.advect.kN` | mass 4 + velocity 16 | mass 4 + velocity 16 | 40 |
//! | `loam.wind` | mass 4 + velocity 16 | velocity 16 | 36 |
//! | `loam.overflow.hN` | mass 4 | mass 4 | 8 |
//! | a step | the sum of its kernels' | | |
//! | marching cubes (4 passes) | mass 4 | 8 per active cell + 3 × 32 per triangle + 16, over the voxels | 4 + written / voxels |
//!
//! A kernel's *fraction of copy* is its effective bandwidth divided by the copy's on the same
//! grid and adapter: 1.0 means it moves its minimal bytes as fast as a copy does.

use std::sync::Arc;
use std::time::Instant;

use super::pipelines::{MASS_FORMAT, VELOCITY_FORMAT};
use super::timer::GpuTimer;
use super::resources::{grid_texture, write_grid_texture};
use crate::plan::Kernel;
use crate::shaders::{TextureLayout, BRICK};
use crate::{Error, Heuristic, Result, SimParams, SimPipelines, State, World};

/// WGSL of `loam.copy` (before the layout prelude and rewrite).
pub const COPY: &str = include_str!("../../../../shaders/copy.wgsl");
/// Bytes the copy kernel reads and writes per voxel.
pub const COPY_BYTES_PER_VOXEL: u64 = 40;

/// Bytes `kernel` must minimally read + write per voxel (see the module's byte model).
pub fn bytes_per_voxel(kernel: Kernel) -> u64 {
    match kernel {
        Kernel::Advect { .. } => 40,
        Kernel::Wind => 36,
        Kernel::Overflow(_) => 8,
    }
}

/// Bytes a whole step with `params` must minimally move per voxel.
pub fn step_bytes_per_voxel(params: &SimParams) -> u64 {
    crate::plan::step_plan(params).into_iter().map(bytes_per_voxel).sum()
}

/// The full WGSL source of the copy kernel for `layout`.
pub fn copy_source(layout: TextureLayout) -> String {
    crate::shaders::assemble(layout, &[COPY])
}

/// The copy pipeline for one device.
#[derive(Debug)]
pub struct CopyKernel {
    layout: TextureLayout,
    group_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

impl CopyKernel {
    /// Compiles `loam.copy` for `device` in the layout the simulation uses there.
    pub fn new(device: &wgpu::Device, layout: TextureLayout) -> Self {
        let vis = wgpu::ShaderStages::COMPUTE;
        let tex = |binding, sample_type| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: vis,
            ty: wgpu::BindingType::Texture { sample_type, view_dimension: layout.view_dimension(), multisampled: false },
            count: None,
        };
        let store = |binding, format| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: vis,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: layout.view_dimension(),
            },
            count: None,
        };
        let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("loam.copy.layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: vis,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                tex(1, wgpu::TextureSampleType::Uint),
                tex(2, wgpu::TextureSampleType::Sint),
                store(3, MASS_FORMAT),
                store(4, VELOCITY_FORMAT),
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("loam.copy"),
            source: wgpu::ShaderSource::Wgsl(copy_source(layout).into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("loam.copy"),
            bind_group_layouts: &[Some(&group_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("loam.copy"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("copy"),
            compilation_options: Default::default(),
            cache: None,
        });
        Self { layout, group_layout, pipeline }
    }
}

/// Two pairs of mass + velocity textures, made like a [`World`]'s, that the copy ping-pongs.
#[derive(Debug)]
pub struct CopyGrid {
    size: [u32; 3],
    _textures: Vec<wgpu::Texture>,
    _uniforms: wgpu::Buffer,
    groups: [wgpu::BindGroup; 2],
    current: usize,
}

impl CopyGrid {
    /// Textures of `size` voxels for `kernel`, filled from `state` when given (else zero).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, kernel: &CopyKernel, size: [u32; 3], state: Option<&State>) -> Result<Self> {
        crate::state::check_size(size)?;
        let texture = |label, format| grid_texture(device, kernel.layout, size, label, format);
        let textures = vec![
            texture("loam.copy.mass.0", MASS_FORMAT),
            texture("loam.copy.velocity.0", VELOCITY_FORMAT),
            texture("loam.copy.mass.1", MASS_FORMAT),
            texture("loam.copy.velocity.1", VELOCITY_FORMAT),
        ];
        if let Some(s) = state {
            if s.size() != size {
                return Err(Error::OutOfRange(format!("state size {:?} differs from {size:?}", s.size())));
            }
            let write = |t: &wgpu::Texture, bytes: &[u8], texel: u32| write_grid_texture(queue, t, size, bytes, texel);
            write(&textures[0], bytemuck::cast_slice(&s.mass), 4);
            write(&textures[1], bytemuck::cast_slice(&s.velocity), 16);
        }
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.copy.uniforms"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&uniforms, 0, bytemuck::cast_slice(&[size[0], size[1], size[2], 0]));
        let dim = Some(kernel.layout.view_dimension());
        let views: Vec<wgpu::TextureView> =
            textures.iter().map(|t| t.create_view(&wgpu::TextureViewDescriptor { dimension: dim, ..Default::default() })).collect();
        let group = |from: usize, to: usize| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("loam.copy.group"),
                layout: &kernel.group_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&views[2 * from]) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(&views[2 * from + 1]) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&views[2 * to]) },
                    wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(&views[2 * to + 1]) },
                ],
            })
        };
        let groups = [group(0, 1), group(1, 0)];
        Ok(Self { size, _textures: textures, _uniforms: uniforms, groups, current: 0 })
    }

    /// Records one copy (one compute pass labelled `loam.copy`), timed into `timer` when given.
    pub fn encode(&mut self, kernel: &CopyKernel, encoder: &mut wgpu::CommandEncoder, timer: Option<&mut GpuTimer>) {
        let timestamp_writes = timer.and_then(|t| t.pass_writes("loam.copy"));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("loam.copy"), timestamp_writes });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &self.groups[self.current], &[]);
        let g = self.size.map(|d| d.div_ceil(BRICK));
        pass.dispatch_workgroups(g[0], g[1], g[2]);
        drop(pass);
        self.current = 1 - self.current;
    }
}

/// Where a measured time comes from.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TimeSource {
    /// GPU timestamp queries around each compute pass (or around encoded work).
    GpuTimestamps,
    /// Host wall clock from submission until the queue is idle (includes submission overhead).
    WallClock,
}

impl TimeSource {
    /// A short name for tables and benchmark ids: `gpu` or `wall`.
    pub fn short(self) -> &'static str {
        match self {
            Self::GpuTimestamps => "gpu",
            Self::WallClock => "wall",
        }
    }

    /// A phrase for report headers.
    pub fn describe(self) -> &'static str {
        match self {
            Self::GpuTimestamps => "GPU time from timestamp queries",
            Self::WallClock => "wall time from submission until the queue is idle (no timestamp queries)",
        }
    }
}

/// What [`Stopwatch::run`] hands the work it times: the encoder and the pass timer (when the
/// device has timestamp queries).
pub struct Recorder<'a> {
    /// The encoder to record into.
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// Give to [`World::encode_step_timed`], [`CopyGrid::encode`] or
    /// [`crate::surface::Surface::encode_extract_timed`].
    pub timer: Option<&'a mut GpuTimer>,
}

/// One timed submission: GPU milliseconds per labelled pass (empty without timestamps) and
/// the wall time until the queue was idle.
#[derive(Clone, Debug, Default)]
pub struct Sample {
    /// (label, GPU ms) per timed pass, in recording order.
    pub labels: Vec<(&'static str, f64)>,
    /// Wall milliseconds from submission until the device was idle.
    pub wall_ms: f64,
}

impl Sample {
    /// GPU ms summed over labels starting with `prefix` (`""`: all).
    pub fn gpu_ms(&self, prefix: &str) -> f64 {
        self.labels.iter().filter(|(l, _)| l.starts_with(prefix)).map(|(_, t)| t).sum()
    }

    /// Number of labels starting with `prefix`.
    pub fn count(&self, prefix: &str) -> usize {
        self.labels.iter().filter(|(l, _)| l.starts_with(prefix)).count()
    }
}

/// Times submissions of GPU work, from timestamps when the device has `TIMESTAMP_QUERY`.
#[derive(Debug)]
pub struct Stopwatch {
    timer: Option<GpuTimer>,
}

impl Stopwatch {
    /// A stopwatch for submissions of up to `passes` timed passes: GPU timestamps when the
    /// device has them, unless `LOAM_WALL_CLOCK=1` asks for wall time.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, passes: u32) -> Self {
        if std::env::var("LOAM_WALL_CLOCK").as_deref() == Ok("1") {
            return Self::wall_clock();
        }
        Self { timer: GpuTimer::new(device, queue, passes) }
    }

    /// A stopwatch that always takes wall time (what a device without timestamps gets).
    pub fn wall_clock() -> Self {
        Self { timer: None }
    }

    /// Where this stopwatch's times come from.
    pub fn source(&self) -> TimeSource {
        if self.timer.is_some() {
            TimeSource::GpuTimestamps
        } else {
            TimeSource::WallClock
        }
    }

    /// Records `work` into a new encoder, submits it, waits until the device is idle and returns
    /// the times. Wall time starts at submission.
    pub fn run(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, work: impl FnOnce(&mut Recorder<'_>)) -> Result<Sample> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.stopwatch") });
        work(&mut Recorder { encoder: &mut encoder, timer: self.timer.as_mut() });
        if let Some(t) = &self.timer {
            t.resolve(&mut encoder);
        }
        let start = Instant::now();
        queue.submit([encoder.finish()]);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(Error::Poll)?;
        let wall_ms = start.elapsed().as_secs_f64() * 1e3;
        let labels = match self.timer.as_mut() {
            Some(t) => t.read(device)?,
            None => Vec::new(),
        };
        Ok(Sample { labels, wall_ms })
    }
}

/// The state the benchmarks and `loam bench` run on: a floor one eighth of the height deep and a
/// sphere of radius N/4 (N the smallest dimension) above the centre, both at density 1.0, so the
/// sphere falls, piles up and overflows.
pub fn bench_state(size: [u32; 3]) -> Result<State> {
    let mut s = State::new(size)?;
    let [x, y, z] = size.map(|d| d as f32);
    let floor = (y / 8.0).floor() - 1.0;
    if floor >= 0.0 {
        s.add_box([0.0, 0.0, 0.0], [x - 1.0, floor, z - 1.0], 1.0)?;
    }
    let n = x.min(y).min(z);
    s.add_sphere([(x - 1.0) / 2.0, (y - 1.0) * 0.625, (z - 1.0) / 2.0], (n / 4.0).max(0.5), 1.0)?;
    Ok(s)
}

/// One row of [`measure_kernels`].
#[derive(Clone, Debug, PartialEq)]
pub struct KernelRow {
    /// Kernel or composite name (`loam.copy`, `loam.advect.k2`, `step`, ...).
    pub name: String,
    /// Median milliseconds per dispatch (per pass for overflow).
    pub ms: f64,
    /// Minimal bytes per voxel (the byte model).
    pub bytes_per_voxel: f64,
    /// Effective bandwidth in GB/s.
    pub gb_per_s: f64,
    /// Effective bandwidth over the copy's.
    pub fraction_of_copy: f64,
    /// How `ms` was obtained, when it is not a plain timed dispatch.
    pub note: &'static str,
}

/// The result of [`measure_kernels`].
#[derive(Clone, Debug)]
pub struct KernelReport {
    /// Grid size.
    pub size: [u32; 3],
    /// Where the times come from.
    pub source: TimeSource,
    /// Timed repetitions per row (after warm-up).
    pub reps: u32,
    /// One row per kernel, the copy first.
    pub rows: Vec<KernelRow>,
}

/// Bytes per voxel that a marching-cubes extraction must minimally move: the mass read once
/// (4 per voxel) plus what it wrote — 8 per active cell, 3 vertices of
/// `size_of::<SurfaceVertex>()` per triangle and the 16-byte indirect arguments — over the voxels.
pub fn extract_bytes_per_voxel(counts: &crate::surface::SurfaceCounts, voxels: f64) -> f64 {
    let vertex = std::mem::size_of::<crate::surface::SurfaceVertex>() as f64;
    4.0 + (8.0 * counts.active_cells as f64 + 3.0 * vertex * counts.triangles as f64 + 16.0) / voxels
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Times the copy, advection for K = 1, 2, 3, wind, each overflow heuristic (per pass, from a
/// step of four passes), a default step (K = 1, four passes of heuristic 1), marching cubes
/// (iso 0.5, after an untimed step) and a step followed by the extraction, on a
/// [`bench_state`] grid of `size`, `reps` times each after one warm-up run, and reports each
/// one's effective bandwidth as a fraction of the copy's.
///
/// With timestamps every row is the GPU time of its own passes. Without, rows are wall times:
/// wind, overflow and extraction are then differences to a run without them (noisier).
pub fn measure_kernels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipelines: &Arc<SimPipelines>,
    size: [u32; 3],
    reps: u32,
) -> Result<KernelReport> {
    measure_kernels_with(device, queue, pipelines, size, reps, Stopwatch::new(device, queue, 64))
}

/// [`measure_kernels`] with a given stopwatch (e.g. [`Stopwatch::wall_clock`]).
pub fn measure_kernels_with(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    pipelines: &Arc<SimPipelines>,
    size: [u32; 3],
    reps: u32,
    mut watch: Stopwatch,
) -> Result<KernelReport> {
    use crate::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
    let reps = reps.max(1);
    let state = bench_state(size)?;
    let voxels = size.iter().map(|&d| d as f64).product::<f64>();
    let source = watch.source();
    let gpu = source == TimeSource::GpuTimestamps;

    // Runs `f` once untimed (warm-up) and then `reps` times; returns the median of `pick(sample)`.
    let timed = |watch: &mut Stopwatch, f: &mut dyn FnMut(&mut Recorder<'_>), pick: &dyn Fn(&Sample) -> f64| -> Result<f64> {
        let mut v = Vec::new();
        for i in 0..reps + 1 {
            let s = watch.run(device, queue, |r| f(r))?;
            if i >= 1 {
                v.push(pick(&s));
            }
        }
        Ok(median(&mut v))
    };

    let copy_kernel = CopyKernel::new(device, pipelines.layout());
    let mut grid = CopyGrid::new(device, queue, &copy_kernel, size, Some(&state))?;
    let copy_ms = timed(&mut watch, &mut |r| grid.encode(&copy_kernel, r.encoder, r.timer.as_deref_mut()), &|s| if gpu { s.gpu_ms("loam.copy") } else { s.wall_ms })?;
    let copy_rate = COPY_BYTES_PER_VOXEL as f64 * voxels / copy_ms;
    let row = |name: String, ms: f64, bpv: f64, note: &'static str| KernelRow {
        name,
        ms,
        bytes_per_voxel: bpv,
        gb_per_s: bpv * voxels / (ms * 1e6),
        fraction_of_copy: bpv * voxels / ms / copy_rate,
        note,
    };
    let mut rows = vec![row("loam.copy".into(), copy_ms, COPY_BYTES_PER_VOXEL as f64, "")];

    let world_for = |params: SimParams| World::new(device, queue, pipelines.clone(), &state, params);
    let base = SimParams { passes: 0, ..SimParams::default() };
    let mut advect_wall = [0.0; 3];
    for k in 1..=3u32 {
        let mut w = world_for(SimParams { k: crate::Reach::new(k)?, ..base.clone() })?;
        let ms = timed(&mut watch, &mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| if gpu { s.gpu_ms("loam.advect") } else { s.wall_ms })?;
        advect_wall[k as usize - 1] = ms;
        rows.push(row(Kernel::Advect { k: crate::Reach::new(k)? }.label().into(), ms, 40.0, ""));
    }
    {
        let mut w = world_for(SimParams { wind: [20.0, 0.0, 0.0], ..base.clone() })?;
        let ms = timed(&mut watch, &mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| if gpu { s.gpu_ms("loam.wind") } else { s.wall_ms })?;
        let (ms, note) = if gpu { (ms, "") } else { ((ms - advect_wall[0]).max(1e-6), "wall(step with wind) - wall(advect)") };
        rows.push(row(Kernel::Wind.label().into(), ms, 36.0, note));
    }
    for h in Heuristic::ALL {
        let passes = 4;
        let mut w = world_for(SimParams { heuristics: vec![h], passes, ..base.clone() })?;
        let ms = timed(&mut watch, &mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| {
            if gpu {
                s.gpu_ms("loam.overflow") / s.count("loam.overflow").max(1) as f64
            } else {
                s.wall_ms
            }
        })?;
        let (ms, note) = if gpu { (ms, "per pass") } else { (((ms - advect_wall[0]) / passes as f64).max(1e-6), "per pass, (wall(step) - wall(advect)) / 4") };
        rows.push(row(Kernel::Overflow(h).label().into(), ms, 8.0, note));
    }
    let step_params = SimParams::default();
    let step_bpv = step_bytes_per_voxel(&step_params) as f64;
    let mut w = world_for(step_params)?;
    let step_ms = timed(&mut watch, &mut |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()), &|s| if gpu { s.gpu_ms("loam.") } else { s.wall_ms })?;
    rows.push(row("step (K=1, 4 x h1)".into(), step_ms, step_bpv, "sum of its passes"));

    // Marching cubes on the same world: sized once so that the timed runs do not overflow.
    let surface_pipelines = SurfacePipelines::new(device, pipelines.layout());
    let mut surface = Surface::new(device, size, 1024)?;
    let counts = surface.extract_checked(&surface_pipelines, device, queue, w.mass_view(), DEFAULT_ISO)?;
    surface.reserve(device, counts.active_cells.saturating_mul(2).max(1024), counts.triangles.saturating_mul(2).max(1024))?;
    let extract_ms = timed(
        &mut watch,
        &mut |r| {
            w.encode_step(r.encoder);
            surface.encode_extract_timed(&surface_pipelines, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
        },
        &|s| if gpu { s.gpu_ms("loam.surface") } else { s.wall_ms },
    )?;
    let counts = surface.read_counts(device, queue)?;
    let mc_bpv = extract_bytes_per_voxel(&counts, voxels);
    let (mc_ms, mc_note) = if gpu { (extract_ms, "4 passes; bytes from this run's counts") } else { ((extract_ms - step_ms).max(1e-6), "wall(step + extract) - wall(step)") };
    rows.push(row("loam.surface (MC)".into(), mc_ms, mc_bpv, mc_note));
    let both_ms = timed(
        &mut watch,
        &mut |r| {
            w.encode_step_timed(r.encoder, r.timer.as_deref_mut());
            surface.encode_extract_timed(&surface_pipelines, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
        },
        &|s| if gpu { s.gpu_ms("loam.") } else { s.wall_ms },
    )?;
    rows.push(row("step + extract".into(), both_ms, step_bpv + mc_bpv, "sum of its passes"));
    Ok(KernelReport { size, source, reps, rows })
}

/// One benchmark case: what is dispatched each time it runs, and which of its passes are timed.
#[derive(Clone, Debug, PartialEq)]
pub enum Case {
    /// The copy kernel.
    Copy,
    /// Advection (with gravity) alone: a step with no wind and no overflow passes.
    Advect {
        /// Neighbourhood size.
        k: u32,
    },
    /// `passes` overflow passes of heuristic `h` after a K = 1 advection; only the overflow
    /// passes are timed.
    Overflow {
        /// Heuristic.
        h: Heuristic,
        /// Passes per step.
        passes: u32,
    },
    /// A step with `params` (all its passes timed).
    Step(SimParams),
    /// Marching cubes at iso 0.5 after an untimed default step.
    Extract,
    /// A default step followed by marching cubes, all timed.
    StepExtract,
}

impl Case {
    /// A name for benchmark ids: `copy`, `advect/k2`, `overflow/h3/p17`, `step`, `marching_cubes`, `step_extract`.
    pub fn name(&self) -> String {
        match self {
            Case::Copy => "copy".into(),
            Case::Advect { k } => format!("advect/k{k}"),
            Case::Overflow { h, passes } => format!("overflow/h{}/p{passes}", h.number()),
            Case::Step(_) => "step".into(),
            Case::Extract => "marching_cubes".into(),
            Case::StepExtract => "step_extract".into(),
        }
    }
}

/// A [`Case`] set up on a [`bench_state`] grid, ready to run again and again.
pub struct CaseRunner {
    case: Case,
    voxels: f64,
    copy: Option<(CopyKernel, CopyGrid)>,
    world: Option<World>,
    surface: Option<(crate::surface::SurfacePipelines, crate::surface::Surface)>,
    last_bytes_per_voxel: f64,
}

impl CaseRunner {
    /// Builds the textures, world and surface `case` needs on a grid of `size`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, pipelines: &Arc<SimPipelines>, size: [u32; 3], case: Case) -> Result<Self> {
        use crate::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
        let state = bench_state(size)?;
        let voxels = size.iter().map(|&d| d as f64).product::<f64>();
        let mut runner = Self { case: case.clone(), voxels, copy: None, world: None, surface: None, last_bytes_per_voxel: 0.0 };
        let params = match &case {
            Case::Copy => {
                let k = CopyKernel::new(device, pipelines.layout());
                let g = CopyGrid::new(device, queue, &k, size, Some(&state))?;
                runner.copy = Some((k, g));
                runner.last_bytes_per_voxel = COPY_BYTES_PER_VOXEL as f64;
                return Ok(runner);
            }
            Case::Advect { k } => SimParams { k: crate::Reach::new(*k)?, passes: 0, ..SimParams::default() },
            Case::Overflow { h, passes } => SimParams { heuristics: vec![*h], passes: *passes, ..SimParams::default() },
            Case::Step(p) => p.clone(),
            Case::Extract | Case::StepExtract => SimParams::default(),
        };
        let world = World::new(device, queue, pipelines.clone(), &state, params.clone())?;
        runner.last_bytes_per_voxel = match &case {
            Case::Overflow { passes, .. } => 8.0 * *passes as f64,
            Case::Advect { .. } => 40.0,
            _ => step_bytes_per_voxel(&params) as f64,
        };
        if matches!(case, Case::Extract | Case::StepExtract) {
            let sp = SurfacePipelines::new(device, pipelines.layout());
            let mut surface = Surface::new(device, size, 1024)?;
            let counts = surface.extract_checked(&sp, device, queue, world.mass_view(), DEFAULT_ISO)?;
            surface.reserve(device, counts.active_cells.saturating_mul(2).max(1024), counts.triangles.saturating_mul(2).max(1024))?;
            runner.surface = Some((sp, surface));
        }
        runner.world = Some(world);
        Ok(runner)
    }

    /// The case.
    pub fn case(&self) -> &Case {
        &self.case
    }

    /// Runs the case once (one submission, waited for) and returns its milliseconds: the GPU
    /// time of its timed passes with timestamps, else the wall time of the whole submission
    /// (for `Overflow` and `Extract` that includes the untimed step).
    pub fn run(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, watch: &mut Stopwatch) -> Result<f64> {
        use crate::surface::DEFAULT_ISO;
        let gpu = watch.source() == TimeSource::GpuTimestamps;
        let (prefix, sample) = match (&self.case, &mut self.copy, &mut self.world, &self.surface) {
            (Case::Copy, Some((k, g)), _, _) => ("loam.copy", watch.run(device, queue, |r| g.encode(k, r.encoder, r.timer.as_deref_mut()))?),
            (Case::Extract, _, Some(w), Some((sp, surface))) => (
                "loam.surface",
                watch.run(device, queue, |r| {
                    w.encode_step(r.encoder);
                    surface.encode_extract_timed(sp, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
                })?,
            ),
            (Case::StepExtract, _, Some(w), Some((sp, surface))) => (
                "loam.",
                watch.run(device, queue, |r| {
                    w.encode_step_timed(r.encoder, r.timer.as_deref_mut());
                    surface.encode_extract_timed(sp, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
                })?,
            ),
            (case, _, Some(w), _) => {
                let prefix = match case {
                    Case::Overflow { .. } => "loam.overflow",
                    Case::Advect { .. } => "loam.advect",
                    _ => "loam.",
                };
                (prefix, watch.run(device, queue, |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?)
            }
            _ => return Err(Error::OutOfRange(format!("case {} was not set up", self.case.name()))),
        };
        if let Some((_, surface)) = &self.surface {
            let counts = surface.read_counts(device, queue)?;
            let mc = extract_bytes_per_voxel(&counts, self.voxels);
            self.last_bytes_per_voxel = if self.case == Case::Extract { mc } else { step_bytes_per_voxel(&SimParams::default()) as f64 + mc };
        }
        Ok(if gpu { sample.gpu_ms(prefix) } else { sample.wall_ms })
    }

    /// Minimal bytes per voxel of what [`CaseRunner::run`] times (for extraction, from the last
    /// run's counts).
    pub fn bytes_per_voxel(&self) -> f64 {
        self.last_bytes_per_voxel
    }

    /// Voxels of the grid.
    pub fn voxels(&self) -> f64 {
        self.voxels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GPU tests in this binary take turns (concurrent device creation has crashed wgpu before).
    static GPU_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[test]
    fn copy_shader_validates_in_both_layouts() {
        for layout in [TextureLayout::Volume, TextureLayout::Layers] {
            let src = copy_source(layout);
            let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{layout:?}: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
                .validate(&module)
                .unwrap_or_else(|e| panic!("{layout:?}: {e:?}"));
            assert!(module.entry_points.iter().any(|e| e.name == "copy" && e.workgroup_size == [BRICK; 3]));
        }
    }

    #[test]
    fn byte_model_sums_the_plan() {
        assert_eq!(step_bytes_per_voxel(&SimParams::default()), 40 + 4 * 8);
        let p = SimParams { wind: [1.0, 0.0, 0.0], passes: 2, ..SimParams::default() };
        assert_eq!(step_bytes_per_voxel(&p), 40 + 36 + 2 * 8);
    }

    /// The test device; `None` (skip) only with LOAM_SKIP_GPU_TESTS=1, else a missing adapter fails.
    fn test_device() -> Option<crate::GpuContext> {
        match crate::create_device_from_env() {
            Ok(c) => Some(c),
            Err(e) if std::env::var("LOAM_SKIP_GPU_TESTS").as_deref() == Ok("1") => {
                eprintln!("skipping: {e}");
                None
            }
            Err(e) => panic!("no adapter: {e} (set LOAM_SKIP_GPU_TESTS=1 to skip)"),
        }
    }

    /// The measuring code behind `loam bench` and the criterion benchmarks, run once on a small
    /// grid (`cargo test` covers it). Needs an adapter unless LOAM_SKIP_GPU_TESTS=1.
    #[test]
    fn measure_kernels_runs_once() {
        let _turn = GPU_LOCK.lock().unwrap_or_else(|p| p.into_inner());
        let Some(ctx) = test_device() else { return };
        let pipelines = Arc::new(SimPipelines::new(&ctx.device));
        // The wall-clock path (adapters without timestamps) as well as the adapter's own.
        let wall = measure_kernels_with(&ctx.device, &ctx.queue, &pipelines, [8, 8, 8], 1, Stopwatch::wall_clock()).unwrap();
        assert_eq!(wall.source, TimeSource::WallClock);
        assert_eq!(wall.rows.len(), 12);
        assert!(wall.rows.iter().all(|r| r.ms > 0.0 && r.fraction_of_copy > 0.0), "{:?}", wall.rows);
        let report = crate::gpu::device::validated(&ctx.device, || measure_kernels(&ctx.device, &ctx.queue, &pipelines, [8, 12, 8], 1))
            .unwrap()
            .unwrap();
        let names: Vec<&str> = report.rows.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names[..4], ["loam.copy", "loam.advect.k1", "loam.advect.k2", "loam.advect.k3"]);
        assert!(names.contains(&"loam.overflow.h4") && names.contains(&"loam.wind"));
        assert_eq!(names[names.len() - 2..], ["loam.surface (MC)", "step + extract"]);
        assert_eq!(report.rows.len(), 12);
        for r in &report.rows {
            assert!(r.ms.is_finite() && r.ms > 0.0, "{r:?}");
            assert!(r.fraction_of_copy.is_finite() && r.fraction_of_copy > 0.0, "{r:?}");
        }
        // The extraction wrote triangles, so its byte model exceeds the 4-byte read.
        assert!(report.rows[10].bytes_per_voxel > 4.0, "{:?}", report.rows[10]);
        assert!((report.rows[0].fraction_of_copy - 1.0).abs() < 1e-9);
    }

    /// Every benchmark case of `benches/kernels.rs`, run once (what `cargo bench -- --test`
    /// does, but under `cargo test`).
    #[test]
    fn every_bench_case_runs_once() {
        let _turn = GPU_LOCK.lock().unwrap_or_else(|p| p.into_inner());
        let Some(ctx) = test_device() else { return };
        let pipelines = Arc::new(SimPipelines::new(&ctx.device));
        let mut watch = Stopwatch::new(&ctx.device, &ctx.queue, 64);
        let mut wall = Stopwatch::wall_clock();
        let mut cases = vec![Case::Copy, Case::Extract, Case::StepExtract, Case::Step(SimParams::default())];
        cases.extend((1..=3).map(|k| Case::Advect { k }));
        cases.extend(Heuristic::ALL.map(|h| Case::Overflow { h, passes: 17 }));
        for case in cases {
            let mut r = CaseRunner::new(&ctx.device, &ctx.queue, &pipelines, [8, 8, 8], case.clone()).unwrap();
            let ms = crate::gpu::device::validated(&ctx.device, || r.run(&ctx.device, &ctx.queue, &mut watch)).unwrap().unwrap();
            assert!(ms.is_finite() && ms > 0.0, "{}: {ms}", case.name());
            let wall_ms = r.run(&ctx.device, &ctx.queue, &mut wall).unwrap();
            assert!(wall_ms.is_finite() && wall_ms > 0.0, "{} (wall): {wall_ms}", case.name());
            assert!(r.bytes_per_voxel() >= 4.0, "{}: {}", case.name(), r.bytes_per_voxel());
            if let Case::Overflow { passes, .. } = case {
                assert_eq!(r.bytes_per_voxel(), 8.0 * passes as f64);
            }
        }
    }

    #[test]
    fn bench_state_holds_a_floor_and_a_sphere() {
        let s = bench_state([32, 32, 32]).unwrap();
        assert!(s.total_mass() > 32 * 32 * 4 * crate::units::MASS_ONE as u64);
        assert!(bench_state([1, 1, 1]).unwrap().total_mass() > 0);
    }
}
