//! The body experiments of `loam report fidelity`: the `blade` scene's blade pushed 30 voxels
//! through a sand bed (its berm, and the force against the mass it pushes), GPU = CPU with
//! moving bodies, and what a body costs a step.

use loam_core::cpu::CpuWorld;
use loam_core::{Body, BodyShape, Heuristic, Model, Reach, Shape, SimParams, State, World};

use super::super::StepClock;
use crate::error::AppResult;
use crate::sim::{Gpu, Runner};

/// One reading of the blade.
#[derive(Clone, Debug)]
pub struct BladeRow {
    /// Voxels the blade has moved.
    pub pushed: f64,
    /// The berm's crest ahead of the blade, voxels above the bed's surface.
    pub berm: f64,
    /// Voxels of sand above the bed's surface (the berm and what spilled round it).
    pub pushed_mass: f64,
    /// The force on the blade along its motion (x), mean of the last 10 steps, voxel-mass ×
    /// voxels/s².
    pub force: f64,
}

/// The blade run.
#[derive(Clone, Debug)]
pub struct BladeRun {
    pub rows: Vec<BladeRow>,
    /// Sand voxels inside the blade, the most at any reading.
    pub sand_inside: usize,
    pub mass_exact: bool,
    /// The bed's surface: its first empty level.
    pub bed: u32,
}

/// Pushes the `blade` scene's blade 30 voxels, reading every 25 steps.
pub fn blade(on: Runner<'_>) -> AppResult<BladeRun> {
    let scene = crate::scene::load("blade")?;
    let blade = scene.bodies[0];
    let speed = blade.velocity[0] as f64;
    let dt = scene.params.dt as f64;
    let steps = (30.0 / (speed * dt)).round() as u32;
    let mut world = on.world(&scene.state, scene.params.clone())?;
    world.set_bodies(&scene.bodies)?;
    let size = scene.state.size();
    // The bed's surface: the first level above the sand of a column far from the blade.
    let probe = |y: u32| scene.state.mass[scene.state.index([size[0] - 1, y, size[2] / 2])];
    let bed = (0..size[1]).rev().find(|&y| probe(y) != 0).map_or(0, |y| y + 1);
    let depth = (0..size[1]).map(|y| probe(y) as f64).sum::<f64>() / loam_core::units::MASS_ONE as f64;
    let mut run = BladeRun { rows: Vec::new(), sand_inside: 0, mass_exact: true, bed };
    let mut forces = Vec::new();
    for step in 1..=steps {
        world.step(1);
        forces.push(world.body_forces()?.bodies[0].force[0]);
        if step % 25 != 0 && step != steps {
            continue;
        }
        let s = world.state()?;
        run.mass_exact &= s.total_mass() == scene.state.total_mass();
        // This step's pose: one step behind the one the world holds for the next.
        let next = world.bodies()[0];
        let at = Body { centre: [next.centre[0] - next.velocity[0] * dt as f32, next.centre[1], next.centre[2]], ..next };
        run.sand_inside = run.sand_inside.max((0..s.len()).filter(|&i| s.mass[i] != 0 && at.contains(s.position(i).map(|c| c as f32 + 0.5))).count());
        let BodyShape::Box { half_extents: h } = at.shape else { unreachable!("the blade is a box") };
        let z = ((at.centre[2] - h[2]).max(0.0) as u32, ((at.centre[2] + h[2]) as u32).min(size[2] - 1));
        let front = (at.centre[0] + h[0]).ceil() as u32;
        // Column heights (sum of densities) ahead of the blade across its width.
        let column = |x: u32, zz: u32| (0..size[1]).map(|y| s.mass[s.index([x, y, zz])] as f64).sum::<f64>() / loam_core::units::MASS_ONE as f64;
        let berm = (front..(front + 8).min(size[0])).map(|x| (z.0..=z.1).map(|zz| column(x, zz)).sum::<f64>() / (z.1 - z.0 + 1) as f64).fold(0.0, f64::max);
        let above: f64 = (0..s.len()).filter(|&i| s.position(i)[1] >= bed).map(|i| s.mass[i] as f64).sum::<f64>() / loam_core::units::MASS_ONE as f64;
        let recent = &forces[forces.len().saturating_sub(10)..];
        run.rows.push(BladeRow {
            pushed: step as f64 * speed * dt,
            berm: berm - depth,
            pushed_mass: above,
            force: recent.iter().sum::<f64>() / recent.len() as f64,
        });
    }
    Ok(run)
}

/// GPU = CPU with three moving bodies (a blade, a sphere pressed in and turning, a capsule
/// sliding and turning) over rock, in both models, K = 1-3, with wind: state and forces.
pub(super) fn exactness_with_bodies(gpu: &Gpu, quick: bool) -> AppResult<Vec<super::Exactness>> {
    let size = [20, 14, 16];
    let mut state = State::new(size)?;
    state.add_rock(&Shape::Box { min: [0.0, 0.0, 0.0], max: [19.0, 0.0, 8.0] })?;
    state.fill(&Shape::Box { min: [0.0, 0.0, 0.0], max: [19.0, 4.0, 15.0] }, 1.0)?;
    let bodies = [
        Body::new(BodyShape::Box { half_extents: [0.8, 2.5, 3.5] }, [3.0, 4.0, 4.8]).moving([6.0, 0.0, 0.0]),
        Body { angular_velocity: [0.0, 0.0, 1.5], ..Body::new(BodyShape::Sphere { radius: 2.5 }, [14.0, 6.5, 11.2]).moving([0.0, -4.0, 0.0]) },
        Body { angular_velocity: [0.0, 0.8, 0.0], rotation: [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2], ..Body::new(BodyShape::Capsule { radius: 1.5, half_height: 2.0 }, [10.0, 5.0, 12.8]).moving([-3.0, 0.0, -2.0]) },
    ];
    let heuristics: Vec<&str> = if quick { vec!["2"] } else { vec!["1", "2", "3", "4", "2,1"] };
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut out = Vec::new();
    for model in Model::ALL {
        for k in 1..=3 {
            for h in &heuristics {
                let params = SimParams { k: Reach::new(k)?, heuristics: Heuristic::parse_sequence(h)?, wind: [6.0, 0.0, -3.0], model, ..SimParams::default() };
                let mut cpu = CpuWorld::new(state.clone(), params.clone())?;
                cpu.set_bodies(&bodies)?;
                let mut world = World::new(device, queue, gpu.pipelines.clone(), &state, params)?;
                world.set_bodies(device, queue, &bodies)?;
                cpu.step_n(20);
                world.step(device, queue, 20);
                let g = world.read_state(device, queue)?;
                let forces = world.read_body_forces(device, queue)?;
                out.push(super::Exactness {
                    what: format!("three moving bodies on rock, {model}, K={k}, heuristics {h}, wind (6, 0, -3), 20 steps, forces included"),
                    identical: g == *cpu.state() && forces == *cpu.body_forces(),
                    mass_exact: g.total_mass() == state.total_mass(),
                });
            }
        }
    }
    Ok(out)
}

/// The `blade` scene's step with its blade moving, with it still in the bed (60 and 300 steps
/// after it was set there), still above the bed (touching no sand), and without it, same run.
pub struct BodyCost {
    pub moving_ms: f64,
    pub still_ms: f64,
    pub settled_ms: f64,
    pub above_ms: f64,
    pub without_ms: f64,
    pub source: String,
}

pub fn body_cost(gpu: &Gpu) -> AppResult<BodyCost> {
    let scene = crate::scene::load("blade")?;
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut clock = StepClock::new(gpu);
    let still = Body { velocity: [0.0; 3], ..scene.bodies[0] };
    let above = Body { centre: [still.centre[0], still.centre[1] + 8.0, still.centre[2]], ..still };
    let mut ms = [0.0; 5];
    for (i, (bodies, warm)) in [(scene.bodies.clone(), 60), (vec![still], 60), (vec![still], 300), (vec![above], 60), (vec![], 60)].iter().enumerate() {
        let mut world = World::new(device, queue, gpu.pipelines.clone(), &scene.state, scene.params.clone())?;
        world.set_bodies(device, queue, bodies)?;
        // Past the first steps: the blade is in the bed and pushes its berm, or the bed settles
        // round the still one.
        ms[i] = clock.fastest_step(gpu, &mut world, *warm, 5)?;
    }
    Ok(BodyCost { moving_ms: ms[0], still_ms: ms[1], settled_ms: ms[2], above_ms: ms[3], without_ms: ms[4], source: clock.source().describe().to_string() })
}

/// The section of fidelity.md on bodies.
pub fn section(run: &BladeRun, cost: &BodyCost) -> String {
    let mut s = format!(
        "\n## A blade through a sand bed (bodies)\n\nThe `blade` scene: a box 2 voxels thick, 12 high and 16 wide moving at 8 voxels/s along x through a bed 8 voxels deep (its surface at y = {}) on rock 2 deep, cutting its top 5 voxels; sand model, heuristic 2, dt = 1/60 s. Berm: the crest of the column heights (sum of densities) within 8 voxels ahead of the blade, averaged across its width, above the bed's surface. Pushed mass: sand above the bed's surface. Force: along x, on the blade, the mean of the last 10 steps (− is against the motion). Mass exact at every reading: {}; sand voxels inside the blade at any reading: {}.\n\n| pushed (voxels) | berm (voxels) | pushed mass (voxels) | force x | force / pushed mass (voxels/s²) |\n|---|---|---|---|---|\n",
        run.bed,
        if run.mass_exact { "yes" } else { "**no**" },
        run.sand_inside
    );
    for r in &run.rows {
        s.push_str(&format!("| {:.1} | {:.2} | {:.1} | {:.0} | {:.2} |\n", r.pushed, r.berm, r.pushed_mass, r.force, r.force / r.pushed_mass.max(1e-9)));
    }
    s.push_str(&format!(
        "\n### Cost of a body\n\nThe `blade` scene, the fastest of 5 steps after 60 untimed (300 where said), same run. A body's kernels run only over its own box, and a still body is rock: nothing of it is dispatched. What a body costs beyond that is the sand it disturbs: set into the bed, its push lifts the sand it displaces to the surface beside it, where the overflow passes spread what is over capacity for about 80 steps; the bed then sleeps round it.\n\n| blade | ms/step | against no blade | times |\n|---|---|---|---|\n| moving | {:.2} | {:.2} | {} |\n| still, set into the bed | {:.2} | {:.2} | {} |\n| still, set into the bed, after 300 steps | {:.2} | {:.2} | {} |\n| still, above the bed (touching no sand) | {:.2} | {:.2} | {} |\n| none | {:.2} | 1.00 | {} |\n",
        cost.moving_ms,
        cost.moving_ms / cost.without_ms,
        cost.source,
        cost.still_ms,
        cost.still_ms / cost.without_ms,
        cost.source,
        cost.settled_ms,
        cost.settled_ms / cost.without_ms,
        cost.source,
        cost.above_ms,
        cost.above_ms / cost.without_ms,
        cost.source,
        cost.without_ms,
        cost.source
    ));
    s
}

/// fidelity.csv rows of the blade.
pub fn csv(run: &BladeRun) -> String {
    run.rows.iter().map(|r| format!("blade,pushed/berm/pushed_mass,{:.1}/{:.3}/{:.2},{:.1},,\n", r.pushed, r.berm, r.pushed_mass, r.force)).collect()
}
