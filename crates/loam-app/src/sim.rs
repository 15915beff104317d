//! One simulation on either backend, for the commands: the GPU world or the CPU reference.

use std::sync::Arc;

use loam_core::cpu::CpuWorld;
use loam_core::{Body, Exchange, GpuContext, RunToRest, SimParams, SimPipelines, State, World};

use crate::error::{AppError, AppResult};

/// Where a simulation runs.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// wgpu compute on the adapter the environment selects (WGPU_BACKEND, WGPU_ADAPTER_NAME).
    Gpu,
    /// The CPU reference kernels (same results, bit for bit).
    Cpu,
}

/// A GPU device with the simulation pipelines compiled for it.
pub struct Gpu {
    /// Adapter, device, queue.
    pub ctx: GpuContext,
    /// Pipelines, shared by all worlds.
    pub pipelines: Arc<SimPipelines>,
}

impl Gpu {
    /// Opens the adapter the environment selects.
    pub fn open() -> AppResult<Self> {
        let ctx = loam_core::create_device_from_env()?;
        let pipelines = Arc::new(SimPipelines::new(&ctx.device));
        Ok(Self { ctx, pipelines })
    }
}

/// Where a report's runs go: the GPU, or the CPU reference (the same results, bit for bit; on a
/// machine without a GPU, far sooner than a software adapter: docs/performance.md).
#[derive(Copy, Clone)]
pub enum Runner<'g> {
    Gpu(&'g Gpu),
    Cpu,
}

impl<'g> Runner<'g> {
    /// The GPU of `backend`, or the CPU reference.
    pub fn of(backend: Backend, gpu: &'g Gpu) -> Self {
        match backend {
            Backend::Gpu => Self::Gpu(gpu),
            Backend::Cpu => Self::Cpu,
        }
    }

    /// A simulation of `state` with `params`.
    pub fn world(&self, state: &State, params: SimParams) -> AppResult<Sim<'g>> {
        Ok(match *self {
            Self::Gpu(g) => Sim::Gpu(g, Box::new(World::new(&g.ctx.device, &g.ctx.queue, g.pipelines.clone(), state, params)?)),
            Self::Cpu => Sim::Cpu(Box::new(CpuWorld::new(state.clone(), params)?)),
        })
    }

    /// The adapter line, or "cpu reference (loam-core::cpu)".
    pub fn adapter(&self) -> String {
        match self {
            Self::Gpu(g) => g.ctx.adapter_line(),
            Self::Cpu => "cpu reference (loam-core::cpu)".to_string(),
        }
    }
}

/// A running simulation.
pub enum Sim<'g> {
    /// On the GPU.
    Gpu(&'g Gpu, Box<World>),
    /// On the CPU.
    Cpu(Box<CpuWorld>),
}

impl<'g> Sim<'g> {
    /// Starts a simulation that goes on from a world file's world; `gpu` is needed for the GPU
    /// backend.
    pub fn from_file(gpu: Option<&'g Gpu>, file: &loam_core::WorldFile) -> AppResult<Self> {
        match gpu {
            Some(g) => Ok(Self::Gpu(g, Box::new(file.gpu_world(&g.ctx.device, &g.ctx.queue, g.pipelines.clone())?))),
            None => Ok(Self::Cpu(Box::new(file.cpu_world()?))),
        }
    }

    /// The world file of the simulation whose current state is `state` (read with
    /// [`Sim::state`]; on the GPU, its counters are read back and waited for).
    pub fn world_file_of(&self, state: &State) -> AppResult<loam_core::WorldFile> {
        let (params, steps, bodies, exchange) = match self {
            Self::Gpu(_, w) => (w.params().clone(), w.steps(), w.bodies().to_vec(), w.exchange().cloned().unwrap_or_default()),
            Self::Cpu(w) => (w.params().clone(), w.steps(), w.bodies().to_vec(), w.exchange().clone()),
        };
        Ok(loam_core::WorldFile { state: state.clone(), params, steps, bodies, exchange, exchanged: self.exchanged()? })
    }

    /// The force and torque the sand exerted on each body in the last step (on the GPU, read
    /// back and waited for).
    pub fn body_forces(&self) -> AppResult<loam_core::StepForces> {
        match self {
            Self::Gpu(g, w) => Ok(w.read_body_forces(&g.ctx.device, &g.ctx.queue)?),
            Self::Cpu(w) => Ok(w.body_forces().clone()),
        }
    }

    /// What the sources poured and the sinks drained (on the GPU, read back and waited for).
    pub fn exchanged(&self) -> AppResult<loam_core::Exchanged> {
        match self {
            Self::Gpu(g, w) => Ok(w.exchanged(&g.ctx.device, &g.ctx.queue)?),
            Self::Cpu(w) => Ok(w.exchanged()),
        }
    }

    /// Sets the sources and sinks of later steps and zeroes their counters.
    pub fn set_exchange(&mut self, exchange: Exchange) -> AppResult<()> {
        match self {
            Self::Gpu(g, w) => Ok(w.set_exchange(&g.ctx.device, exchange)?),
            Self::Cpu(w) => Ok(w.set_exchange(exchange)?),
        }
    }

    /// Sets the bodies of later steps.
    pub fn set_bodies(&mut self, bodies: &[Body]) -> AppResult<()> {
        match self {
            Self::Gpu(g, w) => Ok(w.set_bodies(&g.ctx.device, &g.ctx.queue, bodies)?),
            Self::Cpu(w) => Ok(w.set_bodies(bodies)?),
        }
    }

    /// The bodies as the next step will place them.
    pub fn bodies(&self) -> &[Body] {
        match self {
            Self::Gpu(_, w) => w.bodies(),
            Self::Cpu(w) => w.bodies(),
        }
    }

    /// Runs until the state rests or `max_steps`, `every` steps between readings
    /// ([`World::run_to_rest`]; the CPU's gives the same result).
    pub fn run_to_rest(&mut self, every: u32, max_steps: u32, observe: impl FnMut(u32, &State)) -> AppResult<RunToRest> {
        match self {
            Self::Gpu(g, w) => Ok(w.run_to_rest(&g.ctx.device, &g.ctx.queue, every, max_steps, observe)?),
            Self::Cpu(w) => Ok(w.run_to_rest(every, max_steps, observe)),
        }
    }

    /// Advances `n` steps (on the GPU, submitted; not waited for).
    pub fn step(&mut self, n: u32) {
        match self {
            Self::Gpu(g, w) => w.step(&g.ctx.device, &g.ctx.queue, n),
            Self::Cpu(w) => w.step_n(n),
        }
    }

    /// Waits until the submitted steps have run (on the CPU they already have).
    pub fn wait(&self) -> AppResult<()> {
        if let Self::Gpu(g, _) = self {
            g.ctx.device.poll(loam_core::wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(format!("waiting for the GPU: {e}")))?;
        }
        Ok(())
    }

    /// The current state (on the GPU, read back and waited for).
    pub fn state(&self) -> AppResult<State> {
        match self {
            Self::Gpu(g, w) => Ok(w.read_state(&g.ctx.device, &g.ctx.queue)?),
            Self::Cpu(w) => Ok(w.state().clone()),
        }
    }

    /// The adapter line, or "cpu reference".
    pub fn adapter(&self) -> String {
        match self {
            Self::Gpu(g, _) => g.ctx.adapter_line(),
            Self::Cpu(_) => "cpu reference (loam-core::cpu)".to_string(),
        }
    }

    /// "gpu" or "cpu".
    pub fn backend_name(&self) -> &'static str {
        match self {
            Self::Gpu(..) => "gpu",
            Self::Cpu(_) => "cpu",
        }
    }
}
