//! The stages of a GPU step. Each stage owns its pipelines (compiled once per device, held in
//! [`super::pipelines::SimPipelines`]) and, per world, its bind groups and the brick lists it
//! plans; it records itself with one `encode` call into a [`StepEncoder`]. The brick tiling
//! ([`super::bricks::Bricks`]) is a service they share. `World::encode_step` is the plan's list
//! of stages ([`crate::plan`]); the CPU reference ([`crate::cpu::CpuWorld`]) runs the same
//! stages under the same names.

pub(crate) mod advect;
pub(crate) mod overflow;
pub(crate) mod slope;
pub(crate) mod wind;

use super::bricks::{BrickList, Bricks, ListPlanner};
use super::timer::GpuTimer;
use crate::kernels::{ComputeKernel, Resource};

/// Which copy of each ping-ponged field holds the current state.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Current {
    pub mass: usize,
    pub velocity: usize,
}

/// A world's resources as the stages bind them, each named by what it holds.
#[derive(Debug)]
pub(crate) struct WorldResources {
    /// The step uniforms (`u` in the kernels).
    pub uniforms: wgpu::Buffer,
    pub mass: [wgpu::TextureView; 2],
    pub velocity: [wgpu::TextureView; 2],
    /// The sand model's slope flux and local heights.
    pub flux: wgpu::TextureView,
    pub heights: wgpu::TextureView,
    /// Scattering advection's accumulators.
    pub acc: wgpu::Buffer,
}

impl WorldResources {
    pub fn uniforms(&self) -> Resource<'_> {
        Resource::Buffer("u", &self.uniforms)
    }
    pub fn mass(&self, copy: usize) -> Resource<'_> {
        Resource::Texture("mass", &self.mass[copy])
    }
    pub fn velocity(&self, copy: usize) -> Resource<'_> {
        Resource::Texture("velocity", &self.velocity[copy])
    }
    pub fn flux(&self) -> Resource<'_> {
        Resource::Texture("flux", &self.flux)
    }
    pub fn heights(&self) -> Resource<'_> {
        Resource::Texture("heights", &self.heights)
    }

    /// The bindings of a kernel that reads copy `m` of the mass and `v` of the velocity and
    /// writes the others: the step uniforms and the four state textures, by name (a kernel's
    /// own bindings are added after them).
    pub fn state_pair(&self, m: usize, v: usize) -> Vec<(&'static str, Resource<'_>)> {
        vec![
            ("u", self.uniforms()),
            ("mass_in", self.mass(m)),
            ("velocity_in", self.velocity(v)),
            ("mass_out", self.mass(1 - m)),
            ("velocity_out", self.velocity(1 - v)),
        ]
    }
}

/// What a stage records into: the caller's encoder, the timer if any, the brick tiling, and
/// which copies of the fields are current (a stage that writes the other copy flips them).
pub(crate) struct StepEncoder<'a> {
    pub encoder: &'a mut wgpu::CommandEncoder,
    pub timer: Option<&'a mut GpuTimer>,
    pub bricks: &'a Bricks,
    pub current: Current,
}

/// Index of a kernel compiled for a world with rock (1) or without (0): `override ROCK` in
/// brick_list.wgsl. Every simulation kernel is compiled both ways, from the same layouts.
pub(crate) const ROCK_VARIANTS: [bool; 2] = [false, true];

/// `constants` with `ROCK` set to `rock`.
pub(crate) fn with_rock<'a>(constants: &[(&'a str, f64)], rock: bool) -> Vec<(&'a str, f64)> {
    let mut c = vec![("ROCK", f64::from(u8::from(rock)))];
    c.extend_from_slice(constants);
    c
}

impl StepEncoder<'_> {
    /// Which variant of the kernels this world runs: 1 with rock, 0 without.
    pub fn rock(&self) -> usize {
        usize::from(self.bricks.uniforms.rock != 0)
    }

    /// One compute pass of `kernel` (labelled and timed after it) with `group` as group 0, over
    /// the bricks of `list`, setting the overfull flags `overfull` (0 for advection, the pass's
    /// parity for overflow).
    pub fn dispatch(&mut self, kernel: &ComputeKernel, group: &wgpu::BindGroup, list: &BrickList, overfull: usize) {
        let timestamp_writes = self.timer.as_deref_mut().and_then(|t| t.pass_writes(kernel.label));
        let mut pass = self.encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(kernel.label), timestamp_writes });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.set_bind_group(1, list.kernel_group(self.bricks.last(), overfull), &[]);
        let (args, offset) = list.indirect();
        pass.dispatch_workgroups_indirect(args, offset);
    }

    /// Plans `list` with `planner` and its `group` (one pass labelled after the planner).
    pub fn plan(&mut self, planner: ListPlanner<'_>, group: &wgpu::BindGroup, list: &BrickList) {
        self.bricks.encode_list(self.encoder, planner, group, list, self.timer.as_deref_mut());
    }
}
