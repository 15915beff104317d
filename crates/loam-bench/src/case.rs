//! The cases of the criterion benchmarks (`benches/kernels.rs`): what each dispatches and which
//! of its passes are timed, set up once and run again and again.

use std::sync::Arc;

use loam_core::plan::Stage;
use loam_core::surface::{Surface, SurfacePipelines, DEFAULT_ISO};
use loam_core::{Error, Heuristic, Reach, Result, SimParams, SimPipelines, World};

use crate::bytes::{bytes_per_voxel, copy_bytes_per_voxel, extract_bytes_per_voxel, step_bytes_per_voxel};
use crate::copy::{CopyGrid, CopyKernel};
use crate::measure::{bench_state, scene_states};
use crate::stopwatch::{Stopwatch, TimeSource};

/// One benchmark case: what is dispatched each time it runs, and which of its passes are timed.
#[derive(Clone, Debug, PartialEq)]
pub enum Case {
    /// The copy kernel.
    Copy,
    /// Advection (with gravity) alone: a step with no wind and no overflow passes.
    Advect {
        /// Neighbourhood size.
        k: Reach,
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
    /// A whole step of one of [`scene_states`]' scenes (by its row name), after its untimed
    /// settling steps; each run steps on from the last.
    Scene(&'static str),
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
            Case::Scene(name) => format!("scene/{}", name.trim_start_matches("scene: ").replace([' ', ','], "_").replace("__", "_")),
        }
    }

    /// The parameters of the world the case steps (`None` for the copy).
    fn params(&self) -> Option<SimParams> {
        match self {
            Case::Copy => None,
            Case::Advect { k } => Some(SimParams { k: *k, passes: 0, ..SimParams::default() }),
            Case::Overflow { h, passes } => Some(SimParams { heuristics: vec![*h], passes: *passes, ..SimParams::default() }),
            Case::Step(p) => Some(p.clone()),
            Case::Extract | Case::StepExtract => Some(SimParams::default()),
            Case::Scene(_) => None,
        }
    }

    /// The prefix of the labels whose GPU time counts.
    fn timed_prefix(&self) -> &'static str {
        match self {
            Case::Copy => "loam.copy",
            Case::Advect { .. } => "loam.advect",
            Case::Overflow { .. } => "loam.overflow",
            Case::Extract => "loam.surface",
            Case::Step(_) | Case::StepExtract | Case::Scene(_) => "loam.",
        }
    }
}

/// A [`Case`] set up on a [`bench_state`] grid, ready to run again and again.
pub struct CaseRunner {
    case: Case,
    voxels: f64,
    copy: Option<(CopyKernel, CopyGrid)>,
    world: Option<World>,
    surface: Option<(SurfacePipelines, Surface)>,
    last_bytes_per_voxel: f64,
}

impl CaseRunner {
    /// Builds the textures, world and surface `case` needs on a grid of `size`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, pipelines: &Arc<SimPipelines>, size: [u32; 3], case: Case) -> Result<Self> {
        let state = bench_state(size)?;
        let voxels = size.iter().map(|&d| d as f64).product::<f64>();
        let mut runner = Self { case: case.clone(), voxels, copy: None, world: None, surface: None, last_bytes_per_voxel: 0.0 };
        if let Case::Scene(name) = case {
            let scenes = scene_states(size)?;
            let scene = scenes.into_iter().find(|s| s.name == name).ok_or_else(|| Error::OutOfRange(format!("no scene called {name}")))?;
            let mut world = World::new(device, queue, pipelines.clone(), &scene.state, scene.params.clone())?;
            world.step(device, queue, scene.settle);
            runner.last_bytes_per_voxel = step_bytes_per_voxel(&scene.params) as f64;
            runner.world = Some(world);
            return Ok(runner);
        }
        let Some(params) = case.params() else {
            let k = CopyKernel::new(device, pipelines.layout());
            let g = CopyGrid::new(device, queue, &k, size, Some(&state))?;
            runner.copy = Some((k, g));
            runner.last_bytes_per_voxel = copy_bytes_per_voxel() as f64;
            return Ok(runner);
        };
        let world = World::new(device, queue, pipelines.clone(), &state, params.clone())?;
        runner.last_bytes_per_voxel = match &case {
            Case::Overflow { h, passes } => (bytes_per_voxel(Stage::Overflow(*h)) * *passes as u64) as f64,
            Case::Advect { k } => bytes_per_voxel(Stage::Advect { k: *k }) as f64,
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
        let gpu = watch.source() == TimeSource::GpuTimestamps;
        let time_step = self.case != Case::Extract;
        let sample = match (&mut self.copy, &mut self.world, &self.surface) {
            (Some((k, g)), _, _) => watch.run(device, queue, |r| g.encode(k, r.encoder, r.timer.as_deref_mut()))?,
            (_, Some(w), Some((sp, surface))) => watch.run(device, queue, |r| {
                w.encode_step_timed(r.encoder, if time_step { r.timer.as_deref_mut() } else { None });
                surface.encode_extract_timed(sp, device, r.encoder, w.mass_view(), DEFAULT_ISO, r.timer.as_deref_mut());
            })?,
            (_, Some(w), None) => watch.run(device, queue, |r| w.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?,
            _ => return Err(Error::OutOfRange(format!("case {} was not set up", self.case.name()))),
        };
        if let Some((_, surface)) = &self.surface {
            let counts = surface.read_counts(device, queue)?;
            let mc = extract_bytes_per_voxel(&counts, self.voxels);
            self.last_bytes_per_voxel = if self.case == Case::Extract { mc } else { step_bytes_per_voxel(&SimParams::default()) as f64 + mc };
        }
        Ok(if gpu { sample.gpu_ms(self.case.timed_prefix()) } else { sample.wall_ms })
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
