//! The simulation on wgpu: device creation, pipelines (per device), worlds (per simulation).

pub mod bricks;
pub mod brush;
pub mod device;
pub mod pipelines;
pub mod resources;
pub(crate) mod stages;
pub mod timer;
pub mod world;
