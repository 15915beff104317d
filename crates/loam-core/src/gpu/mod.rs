//! The simulation on wgpu: device creation, pipelines (per device), worlds (per simulation).

pub(crate) mod bricks;
pub mod device;
pub mod pipelines;
pub mod resources;
pub(crate) mod stages;
pub mod timer;
pub mod world;
