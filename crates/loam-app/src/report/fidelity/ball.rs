//! A full ball in free fall (issue 18: "a falling ball leaves no trail"): the drop scene's ball,
//! radius 8, taller than the eight levels the sand model's rest looks down, released at rest
//! and read back every few steps until it is within two voxels of the floor.

use loam_core::units::MASS_ONE;
use loam_core::{Model, SimParams, State};

use crate::error::AppResult;
use crate::sim::Runner;

/// The ball's radius (the drop scene's), voxels.
const RADIUS: f32 = 8.0;
/// Steps between readbacks.
const READ_EVERY: u32 = 5;

/// What a falling ball left behind it, at the worst readback.
#[derive(Clone, Debug)]
pub struct BallFall {
    pub model: Model,
    /// Steps followed, and the ballistic drop g t² / 2 after them (voxels).
    pub steps: u32,
    pub ballistic_drop: f64,
    /// The largest distance (voxels) of the highest full voxel from the ballistic top.
    pub top_error: f64,
    /// The most levels the drawn surface (density 0.5 or more) reached above the highest full
    /// voxel, and the most mass above that voxel, as a share of the ball.
    pub drawn_above: u32,
    pub dust: f64,
    pub mass_exact: bool,
}

/// A ball of full sand, radius [`RADIUS`], released 8 voxels above the floor of a 20 × 44 × 20
/// grid, in `model`.
pub fn ball_fall(on: Runner<'_>, model: Model) -> AppResult<BallFall> {
    let mut s = State::new([20, 44, 20])?;
    s.add_sphere([10.0, 32.0, 10.0], RADIUS, 1.0)?;
    let (top0, bottom0) = (levels(&s, 1).max().unwrap_or(0) as f64, levels(&s, 1).min().unwrap_or(0) as f64);
    let params = SimParams { model, passes: 4, ..SimParams::default() };
    let (g, dt) = (params.gravity as f64, params.dt as f64);
    let mut world = on.world(&s, params)?;
    let total = s.total_mass();
    let mut out = BallFall { model, steps: 0, ballistic_drop: 0.0, top_error: 0.0, drawn_above: 0, dust: 0.0, mass_exact: true };
    loop {
        let next = out.steps + READ_EVERY;
        // Step n advects with the velocity after n - 1 gravity kicks.
        let drop = g * dt * dt * next as f64 * (next as f64 - 1.0) / 2.0;
        if drop > bottom0 - 2.0 {
            return Ok(out);
        }
        world.step(READ_EVERY);
        let now = world.state()?;
        out.steps = next;
        out.ballistic_drop = drop;
        let full_top = levels(&now, MASS_ONE).max().unwrap_or(0);
        let drawn_top = levels(&now, MASS_ONE.div_ceil(2)).max().unwrap_or(0);
        let dust: u64 = (0..now.len()).filter(|&i| now.position(i)[1] > full_top).map(|i| now.mass[i] as u64).sum();
        out.top_error = out.top_error.max((full_top as f64 - (top0 - drop)).abs());
        out.drawn_above = out.drawn_above.max(drawn_top.saturating_sub(full_top));
        out.dust = out.dust.max(dust as f64 / total as f64);
        out.mass_exact &= now.total_mass() == total;
    }
}

/// The levels of the voxels holding at least `mass` units.
fn levels(s: &State, mass: u32) -> impl Iterator<Item = u32> + '_ {
    (0..s.len()).filter(move |&i| s.mass[i] >= mass).map(|i| s.position(i)[1])
}

/// fidelity.md's section.
pub fn section(falls: &[BallFall]) -> String {
    let mut s = String::from("\n### A full ball\n\nThe drop scene's ball: full sand of radius 8 (2,109 voxels, 17 levels, more than the 8 the sand model's rest looks down), released at rest and read back every 5 steps until it is within two voxels of the floor, in the sand model (the seed's ball peels from below until no voxel of it is full). Issue 18 asks that it leave no trail; read here as the drawn surface (density 0.5 or more) reaching at most two levels above the ball's full sand, and at most 0.1% of its mass above that.\n\n| model | steps | ballistic drop | full top against the ballistic top (most) | surface above the full sand (most levels) | mass above the full sand (most) | mass exact |\n|---|---|---|---|---|---|---|\n");
    for f in falls {
        s.push_str(&format!(
            "| {} | {} | {:.2} | {:.2} | {} | {:.3}% | {} |\n",
            f.model,
            f.steps,
            f.ballistic_drop,
            f.top_error,
            f.drawn_above,
            100.0 * f.dust,
            if f.mass_exact { "yes" } else { "**no**" }
        ));
    }
    if let Some(f) = falls.iter().find(|f| f.model == Model::Sand) {
        let met = f.drawn_above <= 2 && f.dust <= 0.001;
        s.push_str(&format!(
            "\nThe sand model's ball: {} these bounds. What rides above it is its single top voxel: its sixteen full levels below all rest in the first step, so the slope rule fails it then, and it follows the ball one step behind (docs/fidelity.md, \"The drop scene's ball\").\n",
            if met { "within" } else { "**outside**" }
        ));
    }
    s
}

/// fidelity.csv's rows.
pub fn csv(falls: &[BallFall]) -> String {
    falls
        .iter()
        .map(|f| {
            format!(
                "ball_fall_dust,{m},{RADIUS},{:.6},0.001,{s}\nball_fall_drawn_above,{m},{RADIUS},{},2,{s}\nball_fall_top_error,{m},{RADIUS},{:.4},1.5,{s}\n",
                f.dust,
                f.drawn_above,
                f.top_error,
                m = f.model,
                s = f.steps
            )
        })
        .collect()
}
