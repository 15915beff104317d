//! CPU reference kernels: one Rust port per WGSL kernel, same name and structure, used as the
//! oracle of the GPU tests and as the `cpu` backend of the command line.

pub(crate) mod advect;
pub mod advect_scatter;
pub(crate) mod body;
pub mod bricks;
pub mod brush;
pub(crate) mod common;
pub(crate) mod contact;
pub(crate) mod overflow;
pub mod slope;
pub mod slope_apply;
pub(crate) mod wind;

pub use advect::advect;
pub use overflow::overflow;
pub use wind::wind;

use crate::plan::{step_plan, Stage};
use crate::{Advection, Result, SimParams, State};

/// A world stepped on the CPU by the reference kernels. Same results as [`crate::World`], bit for bit.
#[derive(Clone, Debug)]
pub struct CpuWorld {
    state: State,
    params: SimParams,
    spare_mass: Vec<u32>,
    spare_velocity: Vec<[i32; 4]>,
    /// The sand model's local heights (`slope::slope_heights`) and slope flux
    /// (`slope::slope_flux`), between the slope stage's kernels.
    heights: Vec<u32>,
    flux: Vec<slope::Flux>,
    /// How advection is computed: gathering (`advect::advect`, the default) or scattering
    /// (`advect_scatter`, as the GPU world does by default, with its accumulators). Same bits.
    advection: Advection,
    acc: Vec<u32>,
    /// Sources and sinks, their strokes under the current parameters, and what they moved.
    exchange: crate::Exchange,
    exchange_strokes: Vec<crate::Stroke>,
    exchanged: crate::Exchanged,
    /// Bodies, this step's frame of them (its solid is what the kernels read), their kernels'
    /// scratch and the forces of the last step.
    bodies: crate::body::Bodies,
    frame: Option<crate::body::BodyFrame>,
    body_scratch: body::BodyScratch,
    forces: crate::StepForces,
    steps: u64,
}

impl CpuWorld {
    /// A world starting from `state`.
    pub fn new(state: State, params: SimParams) -> Result<Self> {
        params.validate()?;
        let n = state.len();
        let spare_mass = crate::state::filled(n, 0, "the CPU world's spare mass field")?;
        let spare_velocity = crate::state::filled(n, [0; 4], "the CPU world's spare velocity field")?;
        let heights = crate::state::filled(n, 0, "the CPU world's local heights field")?;
        let flux = crate::state::filled(n, [0; 4], "the CPU world's slope flux field")?;
        Ok(Self { state, params, spare_mass, spare_velocity, heights, flux, advection: Advection::Gather,
            acc: Vec::new(),
            exchange: crate::Exchange::default(),
            exchange_strokes: Vec::new(),
            exchanged: crate::Exchanged::default(),
            bodies: crate::body::Bodies::default(),
            frame: None,
            body_scratch: body::BodyScratch { acc: Vec::new(), forces: Vec::new() },
            forces: crate::StepForces::default(),
            steps: 0,
        })
    }

    /// Replaces the parameters of later steps.
    pub fn set_params(&mut self, params: SimParams) -> Result<()> {
        params.validate()?;
        self.exchange_strokes = self.exchange.strokes(self.state.size(), self.state.solid(), &params)?;
        self.params = params;
        Ok(())
    }

    /// Sets the sources and sinks applied after every later step (as [`crate::World::set_exchange`])
    /// and zeroes their counters. Fails, changing nothing, on what that refuses.
    pub fn set_exchange(&mut self, exchange: crate::Exchange) -> Result<()> {
        self.exchange_strokes = exchange.strokes(self.state.size(), self.state.solid(), &self.params)?;
        self.exchange = exchange;
        self.exchanged = crate::Exchanged::default();
        Ok(())
    }

    /// [`CpuWorld::set_exchange`], with counters that go on from `so_far` (a world file's).
    pub fn resume_exchange(&mut self, exchange: crate::Exchange, so_far: crate::Exchanged) -> Result<()> {
        self.set_exchange(exchange)?;
        self.exchanged = so_far;
        Ok(())
    }

    /// The sources and sinks.
    pub fn exchange(&self) -> &crate::Exchange {
        &self.exchange
    }

    /// Steps taken (from 0, or from where [`CpuWorld::set_steps`] set the count).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Sets the step count a world goes on from (a world file's): it numbers the bodies' forces.
    pub fn set_steps(&mut self, steps: u64) {
        self.steps = steps;
    }

    /// Sets the bodies of later steps (as [`crate::World::set_bodies`]). Fails, changing nothing,
    /// on a body outside the grid, with a non-finite pose or velocity, or too large.
    pub fn set_bodies(&mut self, bodies: &[crate::Body]) -> Result<()> {
        self.bodies.set(self.state.size(), bodies)
    }

    /// The bodies as the next step will place them.
    pub fn bodies(&self) -> &[crate::Body] {
        &self.bodies.bodies
    }

    /// The force and torque the sand exerted on each body in the last step.
    pub fn body_forces(&self) -> &crate::StepForces {
        &self.forces
    }

    /// The solid this step's kernels read: the rock, with the bodies' voxels while there are any.
    pub fn solid_now(&self) -> &crate::Solid {
        self.frame.as_ref().map_or(self.state.solid(), |f| &f.solid)
    }

    /// What the sources poured and the sinks drained since they were set.
    pub fn exchanged(&self) -> crate::Exchanged {
        self.exchanged
    }

    /// The sources' and sinks' strokes, after a step's stages.
    fn run_exchange(&mut self) {
        let size = self.state.size();
        for stroke in &self.exchange_strokes {
            // Built outside the rock already (Exchange::strokes), so no copy per step.
            let State { mass, velocity, .. } = &mut self.state;
            let moved = brush::brush_fields(stroke, size, mass, Some(velocity));
            self.exchanged.poured += moved.poured;
            self.exchanged.drained += moved.dug;
        }
    }

    /// Chooses how advection is computed: [`Advection::Gather`] (the default, any K) or
    /// [`Advection::Scatter`] (the GPU world's default; 32 more bytes a voxel). Same bits either
    /// way; fails only when the scatter's accumulators cannot be allocated.
    pub fn set_advection(&mut self, advection: Advection) -> Result<()> {
        if advection == Advection::Scatter && self.acc.is_empty() {
            let words = self.state.len() * crate::model::ACC_WORDS as usize;
            self.acc = crate::state::filled(words, 0, "the CPU world's scatter accumulators")?;
        }
        self.advection = advection;
        Ok(())
    }

    /// How advection is computed.
    pub fn advection(&self) -> Advection {
        self.advection
    }

    /// The parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Advances one step: the same stages, of the same kernels, in the same order as the GPU
    /// world (`World::encode_step`), from the same plan.
    pub fn step(&mut self) {
        let u = self.params.uniforms(self.state.size());
        self.begin_bodies(&u);
        for stage in step_plan(&self.params) {
            self.run_stage(stage, &u);
        }
        self.end_bodies(&u);
        self.run_exchange();
    }

    /// This step's bodies: their frame (the solid the kernels read) and their push.
    fn begin_bodies(&mut self, u: &crate::StepUniforms) {
        self.steps += 1;
        if self.bodies.is_idle() {
            self.frame = None;
            return;
        }
        let frame = self.bodies.frame(self.state.solid(), self.params.dt, crate::body::friction(&self.params));
        self.body_scratch.forces = vec![0; frame.steps.len() * crate::body::FORCE_WORDS / 2];
        if frame.pushes() {
            let State { mass, velocity, .. } = &mut self.state;
            body::body_push(u, &frame, mass, velocity, &mut self.body_scratch);
        }
        self.frame = Some(frame);
    }

    /// This step's contact with the moving bodies, and their forces.
    fn end_bodies(&mut self, u: &crate::StepUniforms) {
        let Some(frame) = &self.frame else {
            self.forces = crate::StepForces { step: self.steps, bodies: Vec::new() };
            return;
        };
        if frame.contacts() {
            let State { mass, velocity, .. } = &mut self.state;
            body::body_contact(u, frame, mass, velocity, &mut self.body_scratch);
        }
        let words = body::force_words(&self.body_scratch.forces);
        let bodies = frame.bodies.iter().enumerate().map(|(j, b)| crate::body::body_force(&words[j * crate::body::FORCE_WORDS..], b, self.params.dt)).collect();
        self.forces = crate::StepForces { step: self.steps, bodies };
    }

    fn run_stage(&mut self, stage: Stage, u: &crate::StepUniforms) {
        let s = &mut self.state;
        let solid = match &self.frame {
            Some(f) => &f.solid,
            None => s.solid(),
        };
        match stage {
            Stage::Advect { k } => {
                match self.advection {
                    Advection::Gather => advect(u, k.get(), (&s.mass, &s.velocity, solid), &mut self.spare_mass, &mut self.spare_velocity),
                    Advection::Scatter => {
                        let inputs = (&s.mass[..], &s.velocity[..], solid);
                        advect_scatter::scatter(u, inputs, &mut self.acc);
                        advect_scatter::resolve(u, inputs, &mut self.acc, &mut self.spare_mass, &mut self.spare_velocity);
                    }
                }
                std::mem::swap(&mut s.mass, &mut self.spare_mass);
                std::mem::swap(&mut s.velocity, &mut self.spare_velocity);
            }
            Stage::Wind => {
                wind(u, (&s.mass, &s.velocity, solid), &mut self.spare_velocity);
                std::mem::swap(&mut s.velocity, &mut self.spare_velocity);
            }
            Stage::Slope => {
                slope::slope_heights(u, (&s.mass, solid), &mut self.heights);
                slope::slope_flux(u, (&s.mass, &s.velocity, &self.heights, solid), &mut self.flux);
                let inputs = (&s.mass[..], &s.velocity[..], &self.flux[..], &self.heights[..], solid);
                slope_apply::slope_apply(u, inputs, &mut self.spare_mass, &mut self.spare_velocity);
                std::mem::swap(&mut s.mass, &mut self.spare_mass);
                std::mem::swap(&mut s.velocity, &mut self.spare_velocity);
            }
            Stage::Overflow(h) => {
                overflow(u, h.number(), (&s.mass, solid), &mut self.spare_mass);
                std::mem::swap(&mut s.mass, &mut self.spare_mass);
            }
        }
    }

    /// [`CpuWorld::step`], also returning the bricks (of `bricks`' tiling) that some kernel of
    /// the step changed: what the GPU world's kernels flag, so the next step's list is
    /// [`bricks::plan_bricks`] of it.
    pub fn step_tracked(&mut self, tiling: &crate::tiling::BrickUniforms) -> Vec<bool> {
        let mut changed = vec![false; tiling.total as usize];
        let u = self.params.uniforms(self.state.size());
        let size = self.state.size();
        for stage in step_plan(&self.params) {
            let before = self.state.clone();
            self.run_stage(stage, &u);
            bricks::mark_changed(tiling, size, &before.mass, &self.state.mass, &mut changed);
            bricks::mark_changed(tiling, size, &before.velocity, &self.state.velocity, &mut changed);
            if stage == Stage::Slope {
                // A brick that sends stays awake, as `loam.slope_flux` flags it.
                bricks::mark_where(tiling, size, self.flux.iter().map(|f| *f != [0; 4]), &mut changed);
            }
        }
        let before = self.state.clone();
        self.run_exchange();
        bricks::mark_changed(tiling, size, &before.mass, &self.state.mass, &mut changed);
        changed
    }

    /// Advances `n` steps.
    pub fn step_n(&mut self, n: u32) {
        for _ in 0..n {
            self.step();
        }
    }

    /// [`crate::World::run_to_rest`] on the CPU: steps `every` steps at a time until two states
    /// alike are confirmed a fixed point by one step more, or `max_steps`; `observe` sees the
    /// steps run so far and each state. The same readings, so the same result, as the GPU's.
    pub fn run_to_rest(&mut self, every: u32, max_steps: u32, mut observe: impl FnMut(u32, &State)) -> crate::RunToRest {
        let mut last = self.state.clone();
        let mut steps = 0;
        while steps < max_steps {
            self.step_n(every);
            steps += every;
            observe(steps, &self.state);
            if self.state == last {
                self.step();
                if self.state == last {
                    return crate::RunToRest { state: last, steps, settled: true };
                }
                // A cycle, not a rest: go on from the state one step on.
                steps += 1;
            }
            last = self.state.clone();
        }
        crate::RunToRest { state: last, steps, settled: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_world_scatters_or_gathers_to_the_same_bits() {
        let mut state = State::new([12, 20, 10]).unwrap();
        state.add_box([0.0, 0.0, 0.0], [11.0, 3.0, 9.0], 1.0).unwrap();
        state.add_sphere([6.0, 12.0, 5.0], 4.0, 0.8).unwrap();
        let params = SimParams { wind: [6.0, 0.0, 2.0], ..SimParams::default() };
        let mut gather = CpuWorld::new(state.clone(), params.clone()).unwrap();
        let mut scatter = CpuWorld::new(state, params).unwrap();
        scatter.set_advection(Advection::Scatter).unwrap();
        gather.step_n(30);
        scatter.step_n(30);
        assert_eq!(gather.state().mass, scatter.state().mass);
        assert_eq!(gather.state().velocity, scatter.state().velocity);
        assert_ne!(gather.state().velocity.iter().filter(|v| **v != [0; 4]).count(), 0, "the ball is still moving");
    }
}
