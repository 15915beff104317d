//! Simulation parameters, their validation, and the integer per-step constants derived from them.

use crate::model::{FAILURE_OVER_REST, FLOW_FRICTION_EXCESS};
use crate::units::{speed_to_units, MASS_ONE, VEL_ONE};
use crate::{Error, Result};

pub use crate::model::Model;

/// Default time step: 1/60 s.
pub const DEFAULT_DT: f32 = 1.0 / 60.0;
/// Default gravity in voxels per second squared (one voxel = one metre).
pub const DEFAULT_GRAVITY: f32 = 9.81;
/// Default number of overflow passes per step (the seed's original implementation used four).
pub const DEFAULT_PASSES: u32 = 4;
/// Most overflow passes a step may ask for.
pub const MAX_PASSES: u32 = 64;
/// Largest time step accepted, in seconds.
pub const MAX_DT: f32 = 10.0;
/// Largest |gravity| or |wind| component accepted, in voxels per second squared.
pub const MAX_ACCELERATION: f32 = 1.0e6;
/// The sand model's default angle of repose, in degrees (dry sand).
pub const DEFAULT_REPOSE: f32 = 33.0;
/// Angles of repose accepted, in degrees.
pub const REPOSE_RANGE: std::ops::RangeInclusive<f32> = 10.0..=60.0;

/// Largest neighbourhood size K the simulation accepts.
pub const MAX_K: u32 = 16;
/// Largest K of the seed (its experiments use 1 to 3), for which the gathering advection kernel
/// is compiled.
pub const SEED_MAX_K: u32 = 3;

/// The neighbourhood size K of the seed's advection (eq. 3.2): each voxel gathers from its
/// (2K+1)³ neighbourhood and speeds are held to K/dt per axis. Always within `1..=MAX_K`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Reach(u32);

impl Reach {
    /// K = 1, the seed's default.
    pub const ONE: Reach = Reach(1);

    /// K, checked to lie within `1..=MAX_K`.
    pub fn new(k: u32) -> Result<Self> {
        if (1..=MAX_K).contains(&k) {
            Ok(Self(k))
        } else {
            Err(Error::KOutOfRange { k, max: MAX_K })
        }
    }

    /// Every accepted K, smallest first.
    pub fn all() -> impl Iterator<Item = Reach> {
        (1..=MAX_K).map(Reach)
    }

    /// The seed's K (1 to [`SEED_MAX_K`]), smallest first.
    pub fn seed() -> impl Iterator<Item = Reach> {
        (1..=SEED_MAX_K).map(Reach)
    }

    /// K as a number.
    pub fn get(self) -> u32 {
        self.0
    }

    /// K - 1: the index of this K among [`Reach::all`].
    pub fn index(self) -> usize {
        (self.0 - 1) as usize
    }
}

impl Default for Reach {
    fn default() -> Self {
        Self::ONE
    }
}

impl TryFrom<u32> for Reach {
    type Error = Error;
    fn try_from(k: u32) -> Result<Self> {
        Self::new(k)
    }
}

impl std::fmt::Display for Reach {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// One of the seed's four overflow heuristics (section 3.1.1). See `shaders/overflow.wgsl` for
/// exactly which neighbours each one feeds.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Heuristic {
    /// 1: push the excess to the voxel above.
    PushUp = 1,
    /// 2: spread the excess evenly over the 6 face neighbours.
    Spread = 2,
    /// 3: spread over the 3x3 voxels of the layer above, centre-weighted (4/2/1 of 16).
    SpreadAbove = 3,
    /// 4: spread evenly over the 4 face neighbours on the same level.
    SpreadLevel = 4,
}

impl Heuristic {
    /// All four, in the seed's order.
    pub const ALL: [Heuristic; 4] = [Self::PushUp, Self::Spread, Self::SpreadAbove, Self::SpreadLevel];

    /// The heuristic with the seed's number 1..=4.
    pub fn from_number(n: u32) -> Result<Self> {
        match n {
            1 => Ok(Self::PushUp),
            2 => Ok(Self::Spread),
            3 => Ok(Self::SpreadAbove),
            4 => Ok(Self::SpreadLevel),
            _ => Err(Error::Heuristic(n.to_string())),
        }
    }

    /// The seed's number of this heuristic.
    pub fn number(self) -> u32 {
        self as u32
    }

    /// Parses `"2"` or a per-pass sequence such as `"2,1,2,1"`.
    pub fn parse_sequence(text: &str) -> Result<Vec<Heuristic>> {
        let seq: Result<Vec<_>> = text
            .split(',')
            .map(|t| {
                let t = t.trim();
                t.parse::<u32>()
                    .map_err(|_| Error::Heuristic(format!("'{t}'")))
                    .and_then(Self::from_number)
            })
            .collect();
        let seq = seq?;
        if seq.is_empty() {
            return Err(Error::EmptyHeuristicSequence);
        }
        Ok(seq)
    }
}

/// Parameters of a simulation step.
#[derive(Clone, Debug, PartialEq)]
pub struct SimParams {
    /// Time step in seconds.
    pub dt: f32,
    /// Gravity in voxels per second squared, acting along -y.
    pub gravity: f32,
    /// Neighbourhood size K (eq. 3.2). Speeds are held to K/dt voxels per second.
    pub k: Reach,
    /// Overflow heuristic per pass; pass `i` uses `heuristics[i % len]`.
    pub heuristics: Vec<Heuristic>,
    /// Overflow passes per step (0 turns overflow management off).
    pub passes: u32,
    /// Wind acceleration in voxels per second squared, applied to exposed voxels.
    pub wind: [f32; 3],
    /// The rules of a step.
    pub model: Model,
    /// The sand model's angle of repose in degrees ([`REPOSE_RANGE`]): steeper surfaces fail,
    /// and tan(repose) is the friction coefficient of sliding sand. The seed model ignores it.
    pub repose: f32,
    /// Flow with inertia in the sand model (off by default, and not in the seed model): gravity
    /// pushes resting and flowing sand down the gradient of the depth of the sand above it (a
    /// shallow granular layer's pressure, DEEP_WINDOW levels deep) and Coulomb friction,
    /// tan(repose) + FLOW_FRICTION_EXCESS, stops it; so a column slumps and spreads instead
    /// of eroding from its top. docs/fidelity.md measures both.
    pub flow: bool,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            dt: DEFAULT_DT,
            gravity: DEFAULT_GRAVITY,
            k: Reach::ONE,
            heuristics: vec![Heuristic::PushUp],
            passes: DEFAULT_PASSES,
            wind: [0.0; 3],
            model: Model::Sand,
            repose: DEFAULT_REPOSE,
            flow: false,
        }
    }
}

impl SimParams {
    /// The defaults under the seed's rules ([`Model::Seed`]): the thesis's system as it was.
    pub fn seed() -> Self {
        Self { model: Model::Seed, ..Self::default() }
    }

    /// Checks every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if !self.dt.is_finite() {
            return Err(Error::NonFinite(format!("dt ({})", self.dt)));
        }
        if !(self.dt > 0.0 && self.dt <= MAX_DT) {
            return Err(Error::OutOfRange(format!("dt {:?} s must be above 0 and at most {MAX_DT}", self.dt)));
        }
        if !self.gravity.is_finite() {
            return Err(Error::NonFinite(format!("gravity ({})", self.gravity)));
        }
        if self.gravity.abs() > MAX_ACCELERATION {
            return Err(Error::OutOfRange(format!("gravity {:?} exceeds {MAX_ACCELERATION:e}", self.gravity)));
        }
        if self.flow && self.model != Model::Sand {
            return Err(Error::OutOfRange("flow needs the sand model".into()));
        }
        if self.passes > MAX_PASSES {
            return Err(Error::OutOfRange(format!("{} overflow passes exceed {MAX_PASSES}", self.passes)));
        }
        if self.passes > 0 && self.heuristics.is_empty() {
            return Err(Error::EmptyHeuristicSequence);
        }
        if !REPOSE_RANGE.contains(&self.repose) {
            return Err(Error::OutOfRange(format!(
                "angle of repose {:?}° must be from {} to {}°",
                self.repose,
                REPOSE_RANGE.start(),
                REPOSE_RANGE.end()
            )));
        }
        for (axis, w) in ["x", "y", "z"].iter().zip(self.wind) {
            if !w.is_finite() {
                return Err(Error::NonFinite(format!("wind {axis} ({w})")));
            }
            if w.abs() > MAX_ACCELERATION {
                return Err(Error::OutOfRange(format!("wind {axis} {w:?} exceeds {MAX_ACCELERATION:e}")));
            }
        }
        Ok(())
    }

    /// The heuristic of overflow pass `pass`.
    pub fn heuristic_of_pass(&self, pass: u32) -> Heuristic {
        self.heuristics[pass as usize % self.heuristics.len()]
    }

    /// Whether a step dispatches the wind kernel: only when some wind component is non-zero
    /// after conversion to velocity units.
    pub fn has_wind(&self) -> bool {
        self.uniforms([1, 1, 1]).wind_step != [0; 3]
    }

    /// The largest speed per axis a step allows, in voxels per second: K / dt.
    pub fn max_speed(&self) -> f32 {
        crate::units::units_to_speed(self.uniforms([1, 1, 1]).max_speed)
    }

    /// The integer per-step constants the kernels read (for a valid `self`).
    pub fn uniforms(&self, size: [u32; 3]) -> StepUniforms {
        let tan = (self.repose as f64).to_radians().tan();
        // The height (in mass units) a stable surface may rise over a run of `run` voxels.
        let rise = |run: f64| (tan * FAILURE_OVER_REST * run * MASS_ONE as f64).round() as u32;
        let limit = 1i64 << 30;
        let max_speed = ((self.k.get() as f64 / self.dt as f64) * VEL_ONE as f64).floor().min(limit as f64) as i32;
        StepUniforms {
            size,
            dt: self.dt,
            wind_step: self.wind.map(|w| speed_to_units(w * self.dt)),
            gravity_step: speed_to_units(self.gravity * self.dt),
            max_speed,
            k: self.k.get() as i32,
            model: self.model as u32,
            flow: self.flow as u32,
            repose_rise: rise(1.0),
            repose_rise_diagonal: rise(std::f64::consts::SQRT_2),
            friction_step: speed_to_units(tan as f32 * self.gravity.abs() * self.dt),
            flow_friction_step: speed_to_units((tan + FLOW_FRICTION_EXCESS) as f32 * self.gravity.abs() * self.dt),
        }
    }
}

/// Per-step constants as the kernels read them (`StepUniforms` in `shaders/common.wgsl`).
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct StepUniforms {
    /// Grid size in voxels.
    pub size: [u32; 3],
    /// Time step in seconds.
    pub dt: f32,
    /// Wind acceleration times dt, in velocity units.
    pub wind_step: [i32; 3],
    /// Gravity times dt, in velocity units.
    pub gravity_step: i32,
    /// Speed bound per axis, in velocity units.
    pub max_speed: i32,
    /// The neighbourhood size K.
    pub k: i32,
    /// The model: 0 seed, 1 sand.
    pub model: u32,
    /// Padding.
    /// 1 with flow ([`SimParams::flow`]), else 0.
    pub flow: u32,
    /// How far (mass units) a stable surface may rise over one voxel: tan(repose) *
    /// FAILURE_OVER_REST * MASS_ONE.
    pub repose_rise: u32,
    /// The same over a diagonal step of √2 voxels.
    pub repose_rise_diagonal: u32,
    /// The speed Coulomb friction takes from sliding sand in one step: tan(repose) * |g| * dt,
    /// in velocity units.
    pub friction_step: i32,
    /// The speed Coulomb friction takes from resting and flowing sand in one step (the sand
    /// model's slope_apply, with flow): (tan(repose) + FLOW_FRICTION_EXCESS) · g · dt, velocity
    /// units.
    pub flow_friction_step: i32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flows_friction_at_the_default_angle_is_the_step_it_was_and_grows_as_tan_plus_an_excess() {
        let step = |repose: f32| SimParams { repose, flow: true, ..SimParams::default() }.uniforms([8, 8, 8]).flow_friction_step;
        // The friction was 1.25 · tan(repose): at 33° the excess gives the same integer step,
        // so every measurement of flow at the default angle stands as it was.
        let before = speed_to_units(((DEFAULT_REPOSE as f64).to_radians().tan() * 1.25) as f32 * DEFAULT_GRAVITY * DEFAULT_DT);
        assert_eq!(step(DEFAULT_REPOSE), before);
        // Elsewhere it is tan(repose) + FLOW_FRICTION_EXCESS: more than before at 25°, less at 40°.
        let (gentle, steep) = (step(25.0), step(40.0));
        assert_eq!(gentle, speed_to_units((25f64.to_radians().tan() + FLOW_FRICTION_EXCESS) as f32 * DEFAULT_GRAVITY * DEFAULT_DT));
        assert!(gentle > speed_to_units((25f64.to_radians().tan() * 1.25) as f32 * DEFAULT_GRAVITY * DEFAULT_DT));
        assert!(steep < speed_to_units((40f64.to_radians().tan() * 1.25) as f32 * DEFAULT_GRAVITY * DEFAULT_DT));
    }
}
