//! # loam-core
//!
//! Real-time simulation of sand and soil on a voxel grid, on wgpu compute: soil advection after
//! Geiger (2015) as described by Jennings (2018), gravity, wind on exposed voxels and the four
//! overflow heuristics, with a CPU reference of every kernel that agrees with the GPU bit for bit.
//!
//! State is fixed point (see [`units`]): mass is an integer count of 1/65536 of a voxel's
//! capacity, so no step creates or destroys mass.
//!
//! A host needs [`State`], [`World`] (or [`CpuWorld`], the CPU reference, same bits),
//! [`SimParams`] and its types, [`surface::Surface`], [`Error`], the [`units`], the device
//! helpers ([`create_device_from_env`], [`gpu::device`], [`gpu::resources`]) and step timing
//! ([`FixedStep`], [`GpuTimer`]). The kernel registry, the WGSL, the step plan and the brick
//! tiling's internals are crate-private; the `internals` feature makes them public for
//! loam-bench and the tests.
//!
//! ```no_run
//! use std::sync::Arc;
//! use loam_core::{SimParams, SimPipelines, State, World};
//! # fn main() -> Result<(), loam_core::Error> {
//! let gpu = loam_core::create_device_from_env()?;            // or the host's own device
//! let pipelines = Arc::new(SimPipelines::new(&gpu.device)); // once per device
//! let mut state = State::new([32, 32, 32])?;
//! state.add_sphere([16.0, 20.0, 16.0], 6.0, 1.0)?;
//! let mut world = World::new(&gpu.device, &gpu.queue, pipelines, &state, SimParams::default())?;
//! let mut encoder = gpu.device.create_command_encoder(&Default::default());
//! world.encode_step(&mut encoder);                          // into the host's encoder
//! gpu.queue.submit([encoder.finish()]);
//! let after = world.read_state(&gpu.device, &gpu.queue)?;
//! assert_eq!(after.total_mass(), state.total_mass());
//! # Ok(()) }
//! ```

/// Declares modules a host does not need: public with the `internals` feature (loam-bench, this
/// crate's tests), crate-private otherwise.
macro_rules! internal_modules {
    ($($(#[$attr:meta])* mod $name:ident;)*) => {
        $(
            $(#[$attr])*
            #[cfg(feature = "internals")]
            pub mod $name;
            $(#[$attr])*
            #[cfg(not(feature = "internals"))]
            pub(crate) mod $name;
        )*
    };
}

pub mod analysis;
pub mod body;
pub mod cpu;
mod error;
pub mod exchange;
pub mod gpu;
mod memory;
pub mod model;
pub mod npy;
pub mod params;
pub mod shape;
pub mod solid;
pub mod state;
pub mod step;
pub mod stroke;
pub mod surface;
pub mod units;
pub mod world_file;

internal_modules! {
    /// The kernel registry: every compute kernel's WGSL parts, entry points and bindings.
    mod kernels;
    /// The step's stages in order, shared by the GPU world and the CPU reference.
    mod plan;
    /// WGSL sources and the generated constants prelude.
    mod shaders;
    /// How a grid is tiled in bricks.
    mod tiling;
}

pub use cpu::CpuWorld;
pub use error::{Error, Result};
pub use gpu::device::{adapter_line, create_device_from_env, GpuContext};
pub use gpu::pipelines::SimPipelines;
pub use gpu::timer::GpuTimer;
pub use gpu::world::{Advection, RunToRest, World};
pub use model::Model;
pub use params::{Heuristic, Reach, SimParams, StepUniforms};
pub use shaders::TextureLayout;
pub use body::{Body, BodyForce, BodyShape, StepForces};
pub use exchange::{Exchange, Exchanged, Sink, Source};
pub use shape::Shape;
pub use solid::Solid;
pub use state::{State, Stats};
pub use step::FixedStep;
pub use stroke::{Moved, Stroke};
pub use tiling::BrickUniforms;
pub use wgpu;
pub use world_file::WorldFile;
