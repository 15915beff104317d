//! The experiments of `loam report fidelity`: granular column collapses (runout and the flank's
//! angle) and free falls, each run on the GPU or the CPU reference ([`Runner`]) until the sand
//! is at rest.

use loam_core::analysis::{mass_share_in_box, vertical_extent, Deposit};
use loam_core::{SimParams, State};

use crate::error::AppResult;
use crate::sim::Runner;

/// Voxels of floor around the widest deposit a column is expected to leave.
const MARGIN: u32 = 6;
/// Steps between the checks for rest.
pub const CHECK_EVERY: u32 = 30;
/// Height (voxels) below which the ring-averaged deposit counts as ended: the runout edge.
pub const EDGE: f64 = 0.25;

/// One column collapse: a cylinder of radius `r0` and height `h0` released at rest on the floor.
#[derive(Clone, Debug)]
pub struct Collapse {
    /// Aspect ratio H0 / R0.
    pub aspect: f64,
    /// The cylinder's radius and height as rasterised (voxels): R0 from its floor area.
    pub r0: f64,
    pub h0: f64,
    /// The deposit's runout radius R∞ and (R∞ - R0) / R0.
    pub r_inf: f64,
    pub runout: f64,
    /// The deposit's flank angle in degrees.
    pub flank: Option<f64>,
    /// Steps until nothing moved (or the cap).
    pub steps: u32,
    /// Whether it came to rest before the cap.
    pub settled: bool,
    /// Mass exactly kept.
    pub mass_exact: bool,
    /// Milliseconds of wall time per step, queue idle included.
    pub ms_per_step: f64,
    /// The front ([`Deposit::front`] at [`EDGE`]: the outer edge of the outermost ring whose
    /// mean height exceeds it), at rest, and the radius holding 99% of the mass.
    pub front: f64,
    pub r99: f64,
    /// The deposit's largest column height over R0 (H∞ / R0).
    pub h_inf_over_r0: f64,
    /// The time unit of a collapse, τ = sqrt(H0 / g), in seconds.
    pub tau: f64,
    /// The front every [`CHECK_EVERY`] steps: (t / τ, front).
    pub fronts: Vec<(f64, f64)>,
    /// When the front first reached 95% of its way from R0 to its final place, in τ (None when it
    /// never moved).
    pub t95_tau: Option<f64>,
    /// When the state was first seen at rest, in τ: the check whose state the next check saw
    /// again, with every speed 0, and that one step more leaves as it is. An upper bound: the
    /// rest began at most CHECK_EVERY steps before it.
    pub rest_tau: Option<f64>,
}

impl Collapse {
    /// (R∞ − R0) / R0 with the front as R∞.
    pub fn front_runout(&self) -> f64 {
        (self.front - self.r0) / self.r0
    }
}

/// The state of a collapse: a cylinder of `r0` and `h0` voxels in a grid wide enough for its
/// deposit (estimated from Lube et al.'s law with 50% to spare).
pub fn cylinder(r0: f64, h0: f64) -> AppResult<State> {
    let a = h0 / r0;
    let half = (r0 * (1.0 + 1.5 * super::lube_runout(a))).ceil() as u32 + MARGIN;
    let side = 2 * half;
    let height = h0.ceil() as u32 + 4;
    let mut s = State::new([side, height, side])?;
    let c = half as f32 - 0.5;
    s.add_height_field(1.0, |x, z| if ((x - c).powi(2) + (z - c).powi(2)).sqrt() <= r0 as f32 { h0 as f32 } else { 0.0 })?;
    Ok(s)
}

/// Runs `state` with `params` to rest ([`loam_core::World::run_to_rest`], a check every `CHECK_EVERY`
/// steps), or `max_steps`, showing `observe` the steps run and the state at every check; returns
/// the final state, the steps run to the check that found it settled (it was already at rest at
/// the check before), whether it settled and the wall ms per step.
pub fn run_to_rest(on: Runner<'_>, state: &State, params: SimParams, max_steps: u32, observe: impl FnMut(u32, &State)) -> AppResult<(State, u32, bool, f64)> {
    let mut world = on.world(state, params)?;
    let start = std::time::Instant::now();
    let run = world.run_to_rest(CHECK_EVERY, max_steps, observe)?;
    Ok((run.state, run.steps, run.settled, start.elapsed().as_secs_f64() * 1e3 / run.steps.max(1) as f64))
}

/// A collapse of aspect ratio `aspect` from a cylinder of radius `r0`, with `params` (the sand
/// model's unless they say otherwise).
pub fn collapse(on: Runner<'_>, aspect: f64, r0: f64, params: &SimParams, max_steps: u32) -> AppResult<Collapse> {
    let h0 = (aspect * r0).round().max(1.0);
    let start = cylinder(r0, h0)?;
    let before = Deposit::of(&start);
    let r0_area = (before.height.iter().filter(|&&h| h > 0.0).count() as f64 / std::f64::consts::PI).sqrt();
    let tau = (h0 / params.gravity.abs().max(1e-6) as f64).sqrt();
    let step_tau = params.dt as f64 / tau;
    let mut fronts = Vec::new();
    let (end, steps, settled, ms) = run_to_rest(on, &start, params.clone(), max_steps, |n, s| fronts.push((n as f64 * step_tau, Deposit::of(s).front(EDGE))))?;
    let deposit = Deposit::of(&end);
    let r_inf = deposit.radius(EDGE);
    let front = deposit.front(EDGE);
    let start_front = before.front(EDGE);
    let t95_tau = (front > start_front).then(|| fronts.iter().find(|p| p.1 >= start_front + 0.95 * (front - start_front)).map(|p| p.0)).flatten();
    let still = end.stats().max_speed == 0.0;
    Ok(Collapse {
        aspect: h0 / r0_area,
        r0: r0_area,
        h0,
        r_inf,
        runout: (r_inf - r0_area) / r0_area,
        flank: deposit.flank_angle(0.2, 0.8),
        steps,
        settled,
        mass_exact: end.total_mass() == start.total_mass(),
        ms_per_step: ms,
        front,
        r99: deposit.radius_holding(0.99),
        h_inf_over_r0: deposit.height.iter().copied().fold(0.0, f64::max) / r0_area,
        tau,
        fronts,
        t95_tau,
        rest_tau: (settled && still).then_some(steps.saturating_sub(CHECK_EVERY) as f64 * step_tau),
    })
}

/// One free fall: a body released at rest, measured after `steps` steps.
#[derive(Clone, Debug)]
pub struct FreeFall {
    /// What fell.
    pub body: &'static str,
    /// Its density.
    pub density: f32,
    /// Steps, and the ballistic drop g t² / 2 in voxels (t = steps * dt).
    pub steps: u32,
    pub ballistic_drop: f64,
    /// The drop of the centre of mass, voxels.
    pub drop: f64,
    /// The share of the mass inside the ballistic box (the body moved by the ballistic drop,
    /// grown by one voxel on every side).
    pub in_box: f64,
    /// Vertical spread (levels holding mass) over the start's, and the largest density.
    pub spread: f64,
    pub peak: f32,
}

/// A cube of `edge` voxels and `density`, released `fall` voxels above the floor, followed
/// for the steps it takes to fall `fall` - 2 voxels ballistically (before it lands).
pub fn free_fall(on: Runner<'_>, body: &'static str, edge: u32, density: f32, fall: u32, params: &SimParams) -> AppResult<FreeFall> {
    let side = edge + 8;
    let height = fall + edge + 2;
    let mut s = State::new([side, height, side])?;
    let lo = 4.0f32;
    let bottom = fall as f32;
    s.add_box([lo, bottom, lo], [lo + edge as f32 - 1.0, bottom + edge as f32 - 1.0, lo + edge as f32 - 1.0], density)?;
    let g = params.gravity as f64;
    let dt = params.dt as f64;
    let steps = ((2.0 * (fall as f64 - 2.0) / g).sqrt() / dt).floor() as u32;
    let mut world = on.world(&s, params.clone())?;
    world.step(steps);
    let end = world.state()?;
    let t = steps as f64 * dt;
    let ballistic_drop = 0.5 * g * t * t;
    let c0 = s.centre_of_mass().map_or(0.0, |c| c[1]);
    let c1 = end.centre_of_mass().map_or(0.0, |c| c[1]);
    let d = ballistic_drop.round() as i64;
    let (lo_i, e) = (lo as i64, edge as i64);
    let min = [lo_i - 1, bottom as i64 - d - 1, lo_i - 1];
    let max = [lo_i + e, bottom as i64 + e - d, lo_i + e];
    let (y0, y1, _) = vertical_extent(&s).unwrap_or((0, 0, 0.0));
    let (z0, z1, peak) = vertical_extent(&end).unwrap_or((0, 0, 0.0));
    Ok(FreeFall {
        body,
        density,
        steps,
        ballistic_drop,
        drop: c0 - c1,
        in_box: mass_share_in_box(&end, min, max),
        spread: (z1 - z0 + 1) as f64 / (y1 - y0 + 1) as f64,
        peak,
    })
}

/// A heap poured from a source onto the floor and run to rest.
#[derive(Clone, Debug)]
pub struct PouredHeap {
    /// The angle of repose asked for, degrees.
    pub repose: f32,
    /// Whether the sand model ran with flow.
    pub flow: bool,
    /// The heap's flank ([`Deposit::flank_angle`] between 20% and 80% of its top), degrees.
    pub flank: Option<f64>,
    /// Its top and foot (the front at [`EDGE`]), voxels.
    pub top: f64,
    pub foot: f64,
    /// Steps pouring and to rest after, and whether it came to rest before the cap.
    pub steps: u32,
    pub settled: bool,
    /// What the source poured is all there, to the unit, and every speed is 0 at rest.
    pub books_exact: bool,
    pub still: bool,
    /// Voxels poured.
    pub voxels: f64,
}

/// The source's rate (voxels per second), the speed it pours at (down) and its height. Its
/// 4 × 1 × 4 voxels at 4 voxels/s pass up to 64 voxels/s below capacity, so it pours all 40 it is
/// asked for (docs/fidelity.md, 2026-12-25: a 2 × 1 × 2 source at 3 voxels/s, at most 12,
/// delivered 10.8).
pub const HEAP_RATE: f32 = 40.0;
pub const HEAP_POUR_SPEED: f32 = 4.0;
const HEAP_SOURCE_Y: f32 = 17.0;
/// Half the side of the source's square, voxels (about the grid's centre, between voxels).
const HEAP_SOURCE_HALF: f32 = 1.5;
/// The most steps the pour may take: three times what the rate asks for.
fn heap_max_pour_steps(voxels: f64, dt: f32) -> u32 {
    (3.0 * voxels / HEAP_RATE as f64 / dt as f64).ceil() as u32
}

/// Pours `voxels` from a 4 × 1 × 4 source [`HEAP_SOURCE_Y`] voxels above the floor at
/// [`HEAP_RATE`], in a grid wide enough for a cone at `repose` with room to spare, then removes
/// the source and runs to rest (for at most `max_steps`).
pub fn poured_heap(on: Runner<'_>, repose: f32, flow: bool, voxels: f64, max_steps: u32) -> AppResult<PouredHeap> {
    use loam_core::{Exchange, Shape, Source};
    let tan = (repose as f64).to_radians().tan();
    let radius = (3.0 * voxels / (std::f64::consts::PI * tan)).cbrt();
    let side = 2 * (radius * 1.5).ceil() as u32 + 2 * MARGIN;
    let state = State::new([side, HEAP_SOURCE_Y as u32 + 3, side])?;
    let c = side as f32 / 2.0 - 0.5;
    let params = SimParams { repose, flow, ..SimParams::default() };
    let mut world = on.world(&state, params.clone())?;
    let h = HEAP_SOURCE_HALF;
    let source = Source { region: Shape::Box { min: [c - h, HEAP_SOURCE_Y, c - h], max: [c + h, HEAP_SOURCE_Y, c + h] }, rate: HEAP_RATE, velocity: [0.0, -HEAP_POUR_SPEED, 0.0] };
    world.set_exchange(Exchange { sources: vec![source], sinks: vec![] })?;
    let target = (voxels * loam_core::units::MASS_ONE as f64) as u64;
    let mut steps = 0;
    let mut poured = 0;
    let max_pour = heap_max_pour_steps(voxels, params.dt);
    while steps < max_pour && poured < target {
        world.step(CHECK_EVERY);
        steps += CHECK_EVERY;
        poured = world.exchanged()?.poured;
    }
    let heap_now = world.state()?;
    let books_exact = heap_now.total_mass() == poured;
    let (end, rest_steps, settled, _) = run_to_rest(on, &heap_now, params, max_steps, |_, _| {})?;
    let deposit = Deposit::of(&end);
    let top = deposit.height.iter().copied().fold(0.0, f64::max);
    Ok(PouredHeap {
        repose,
        flow,
        flank: deposit.flank_angle(0.2, 0.8),
        top,
        foot: deposit.front(EDGE),
        steps: steps + rest_steps,
        settled,
        books_exact: books_exact && end.total_mass() == poured,
        still: end.stats().max_speed == 0.0,
        voxels: poured as f64 / loam_core::units::MASS_ONE as f64,
    })
}
