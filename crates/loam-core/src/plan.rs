//! What one step runs: its stages in order, decided once for the GPU world and the CPU reference
//! alike, so that a scene that does not use a feature does not pay for it. A stage is a Rust
//! file in `gpu/stages/` (its pipelines, lists, bind groups and `encode`), its WGSL in
//! `shaders/` and its CPU port in `cpu/` under the same names.

use crate::params::{Heuristic, Reach, SimParams};

/// One stage of a step.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Advection with neighbourhood K (includes gravity): `loam.advect` (gather) or
    /// `loam.advect.scatter` then `loam.advect.resolve`.
    Advect {
        /// Neighbourhood size.
        k: Reach,
    },
    /// `loam.wind`: only when the wind is non-zero.
    Wind,
    /// The sand model's slope rule: `loam.slope_heights`, `loam.slope_flux`, then
    /// `loam.slope_apply` (each over its list).
    Slope,
    /// One `loam.overflow` pass.
    Overflow(Heuristic),
}

/// The stages of one step, in order.
pub fn step_plan(params: &SimParams) -> Vec<Stage> {
    let mut plan = vec![Stage::Advect { k: params.k }];
    if params.has_wind() {
        plan.push(Stage::Wind);
    }
    if params.model == crate::Model::Sand {
        plan.push(Stage::Slope);
    }
    for pass in 0..params.passes {
        plan.push(Stage::Overflow(params.heuristic_of_pass(pass)));
    }
    plan
}

/// `loam.advect.kN` for every accepted K.
const ADVECT_LABELS: [&str; crate::params::MAX_K as usize] = [
    "loam.advect.k1",
    "loam.advect.k2",
    "loam.advect.k3",
    "loam.advect.k4",
    "loam.advect.k5",
    "loam.advect.k6",
    "loam.advect.k7",
    "loam.advect.k8",
    "loam.advect.k9",
    "loam.advect.k10",
    "loam.advect.k11",
    "loam.advect.k12",
    "loam.advect.k13",
    "loam.advect.k14",
    "loam.advect.k15",
    "loam.advect.k16",
];

impl Stage {
    /// The compute passes the GPU records for this stage (scattering advection's three; the
    /// gather records one): what a timer needs room for.
    pub fn gpu_passes(&self) -> u32 {
        match self {
            Stage::Advect { .. } => 3,
            Stage::Wind => 1,
            Stage::Slope => 7,
            Stage::Overflow(_) => 3,
        }
    }

    /// The stage's label (`loam.advect.k1`, `loam.wind`, `loam.slope`, `loam.overflow.h2`): its
    /// passes' label where it is one kernel.
    pub fn label(&self) -> &'static str {
        match self {
            Stage::Advect { k } => ADVECT_LABELS[k.index()],
            Stage::Wind => "loam.wind",
            Stage::Slope => "loam.slope",
            Stage::Overflow(Heuristic::PushUp) => "loam.overflow.h1",
            Stage::Overflow(Heuristic::Spread) => "loam.overflow.h2",
            Stage::Overflow(Heuristic::SpreadAbove) => "loam.overflow.h3",
            Stage::Overflow(Heuristic::SpreadLevel) => "loam.overflow.h4",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_pays_only_for_what_it_uses() {
        let calm = SimParams { passes: 0, ..SimParams::seed() };
        assert_eq!(step_plan(&calm), vec![Stage::Advect { k: Reach::ONE }], "no wind, no passes: advection only");
        let k3 = Reach::new(3).unwrap();
        let windy = SimParams { k: k3, wind: [5.0, 0.0, 0.0], passes: 3, heuristics: Heuristic::parse_sequence("2,1").unwrap(), ..SimParams::seed() };
        assert_eq!(
            step_plan(&windy),
            vec![
                Stage::Advect { k: k3 },
                Stage::Wind,
                Stage::Overflow(Heuristic::Spread),
                Stage::Overflow(Heuristic::PushUp),
                Stage::Overflow(Heuristic::Spread)
            ]
        );
        // A wind too weak to change a velocity unit in one step dispatches nothing.
        let whisper = SimParams { wind: [1e-9, 0.0, 0.0], passes: 0, ..SimParams::seed() };
        assert_eq!(step_plan(&whisper).len(), 1);
        // The sand model adds its slope kernel after wind, before the passes.
        let sand = SimParams { wind: [5.0, 0.0, 0.0], passes: 1, ..SimParams::default() };
        assert_eq!(step_plan(&sand), vec![Stage::Advect { k: Reach::ONE }, Stage::Wind, Stage::Slope, Stage::Overflow(Heuristic::PushUp)]);
    }
}
