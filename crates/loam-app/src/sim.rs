//! One simulation on either backend, for the commands: the GPU world or the CPU reference.

use std::sync::Arc;

use loam_core::cpu::CpuWorld;
use loam_core::{GpuContext, SimPipelines, State, World};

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
