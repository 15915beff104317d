//! # loam-bench
//!
//! Measuring Loam, outside the engine's API: a plain copy kernel over the simulation's own
//! storage as the roofline (the bandwidth any kernel over this state can reach), a stopwatch
//! that takes GPU time from timestamp queries when the device has them and wall time after
//! waiting for the queue otherwise, the per-kernel table of `loam bench`
//! ([`measure_kernels`]), the cases of the criterion benchmarks in `benches/` ([`CaseRunner`])
//! and the extreme inputs of `loam report stability` ([`stability`]).
//!
//! The byte model behind every "fraction of copy" is in [`bytes`].

pub mod bytes;
pub mod case;
pub mod copy;
pub mod measure;
pub mod stability;
pub mod stopwatch;

pub use loam_core::plan::Stage;
pub use bytes::{bytes_per_voxel, copy_bytes_per_voxel, extract_bytes_per_voxel, step_bytes_per_voxel};
pub use case::{Case, CaseRunner};
pub use copy::{CopyGrid, CopyKernel};
pub use measure::{bench_state, measure_kernels, measure_kernels_with, moving_state, scene_states, KernelReport, KernelRow, Scene};
pub use stopwatch::{Recorder, Sample, Stopwatch, TimeSource};
