//! `loam report fidelity`: the sand model against granular physics, on the GPU:
//! - the angle of repose: a column released on the floor, its deposit's flank against `--repose`
//!   for 25°, 33° and 40°;
//! - the axisymmetric column collapse: runout (R∞ - R0) / R0 against aspect ratio a = H0 / R0,
//!   against Lube et al. (2004): about 1.24 a below a ≈ 1.7, about 1.6 a^0.5 above;
//! - free fall of a 0.6-density cube and of a full block against the ballistic path, in both
//!   models, and of a full ball (what it leaves above it) in the sand model;
//! - GPU = CPU bit for bit in the sand model (K = 1-3, every heuristic, with wind), and the cost
//!   of a sand step against a seed step on the same scene, same run;
//! - with rock: silo discharge against the orifice's diameter (Beverloo 1961), the fill height
//!   and gravity; sand at rest on a shelf, an hourglass that stays symmetric; GPU = CPU with rock
//!   and a source and a sink in both models, and what rock costs a step.
//!
//! Writes fidelity.md, fidelity.csv and runout.png; only once everything has run.

mod ball;
pub mod blade;
mod output;
mod rock_output;
pub mod runs;
pub mod silo;

use loam_core::cpu::CpuWorld;
use loam_core::analysis::power_law_fit;
use loam_core::{Heuristic, Model, Reach, SimParams, World};

use self::output::{csv, markdown, runout_plot, CollapseSet};
use self::runs::{collapse, free_fall, Collapse};
use super::{check_out, header, write_outputs, CommonArgs, Progress, StepClock};
use crate::error::{AppError, AppResult};
use crate::sim::{Backend, Gpu, Runner};

/// Lube et al. (2004), axisymmetric collapses: runout for aspect ratio `a`.
pub fn lube_runout(a: f64) -> f64 {
    if a < 1.7 {
        1.24 * a
    } else {
        1.6 * a.sqrt()
    }
}

/// The runout of a quasi-static rule (mass moved until the slope rests, no momentum): the
/// column's volume as a cone at the angle of repose θ, R∞/R0 = (3a / tan θ)^(1/3).
pub fn cone_runout(a: f64, repose_deg: f64) -> f64 {
    (3.0 * a / repose_deg.to_radians().tan()).cbrt() - 1.0
}

/// What the report runs.
struct Plan {
    repose: Vec<f32>,
    /// (aspect ratio, R0 in voxels).
    aspects: Vec<(f64, f64)>,
    /// R0 of the further a = 2 columns of the resolution study (beside the a = 2 of `aspects`).
    resolution: Vec<f64>,
    /// The angles of the heaps poured from a source, and the voxels each holds.
    heap_repose: Vec<f32>,
    heap_voxels: f64,
    /// The collapses run again with flow, and whether the resolution study is too (the quick
    /// run keeps to two, for its time: the test command runs it).
    flow_aspects: Vec<(f64, f64)>,
    flow_resolution: bool,
    repose_r0: f64,
    max_steps: u32,
    /// The silos.
    silos: silo::SiloPlan,
}

impl Plan {
    fn new(quick: bool) -> Self {
        if quick {
            Self {
                repose: vec![25.0, 33.0, 40.0],
                aspects: vec![(0.5, 6.0), (1.0, 6.0), (2.0, 4.0), (3.0, 4.0), (4.0, 4.0)],
                resolution: vec![6.0],
                heap_repose: vec![33.0],
                heap_voxels: 300.0,
                flow_aspects: vec![(2.0, 4.0), (4.0, 4.0)],
                flow_resolution: false,
                repose_r0: 6.0,
                max_steps: 2400,
                silos: silo::SiloPlan::new(true),
            }
        } else {
            // Columns of R0 >= 8 voxels at every a (issue 18), and a = 2 at R0 = 12 and 16 beside
            // the R0 = 8 one for the resolution study. With flow, the short columns again at
            // R0 = 16, and a = 0.5 at R0 = 24: at R0 = 8 they stand 4 and 8 voxels tall, and their
            // runout still grows with the resolution there (docs/fidelity.md, "Short columns,
            // finer", "Heaps that stop").
            let aspects = [(0.5, 8.0), (1.0, 8.0), (1.5, 8.0), (2.0, 8.0), (3.0, 8.0), (4.0, 8.0), (6.0, 8.0), (8.0, 8.0)];
            let flow_aspects = [&aspects[..], &[(0.5, 16.0), (1.0, 16.0), (0.5, 24.0)]].concat();
            Self {
                repose: vec![25.0, 33.0, 40.0],
                aspects: aspects.to_vec(),
                resolution: vec![12.0, 16.0],
                heap_repose: vec![25.0, 33.0, 40.0],
                // Twice the sand of 1,200 voxels: the flank is fitted over about twice the rings,
                // and the 1,200-voxel heaps' flanks scattered by up to 4° (docs/fidelity.md,
                // "Larger heaps and finer columns").
                heap_voxels: 2400.0,
                flow_aspects,
                flow_resolution: true,
                repose_r0: 8.0,
                max_steps: 4800,
                silos: silo::SiloPlan::new(false),
            }
        }
    }
}

/// One GPU = CPU check in the sand model.
struct Exactness {
    what: String,
    identical: bool,
    mass_exact: bool,
}

/// The cost of a step in each model on the same scene.
struct Cost {
    scene: &'static str,
    seed_ms: f64,
    sand_ms: f64,
    /// The sand model with flow.
    flow_ms: f64,
    source: String,
}

/// The fit of the runout law over aspect ratios of at least 2: (prefactor, exponent).
fn fit_tall(rows: &[Collapse]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = rows.iter().filter(|c| c.aspect >= 1.9).map(|c| (c.aspect, c.runout)).collect();
    power_law_fit(&pts)
}

/// The least-squares slope through the origin of runout against a below a = 1.7.
fn fit_short(rows: &[Collapse]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = rows.iter().filter(|c| c.aspect < 1.7).map(|c| (c.aspect, c.runout)).collect();
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    (sxx > 0.0).then(|| pts.iter().map(|p| p.0 * p.1).sum::<f64>() / sxx)
}

fn exactness(gpu: &Gpu, quick: bool) -> AppResult<Vec<Exactness>> {
    let mut state = loam_core::State::new([20, 14, 18])?;
    state.add_box([8.0, 0.0, 7.0], [11.0, 11.0, 10.0], 1.0)?;
    state.add_sphere([4.0, 9.0, 4.0], 2.5, 0.8)?;
    let mut out = Vec::new();
    let heuristics: Vec<&str> = if quick { vec!["1", "2,1"] } else { vec!["1", "2", "3", "4", "2,1"] };
    for k in 1..=3 {
        for h in &heuristics {
            let params = SimParams {
                k: Reach::new(k)?,
                heuristics: Heuristic::parse_sequence(h)?,
                wind: [6.0, 0.0, -3.0],
                model: Model::Sand,
                ..SimParams::default()
            };
            let mut cpu = CpuWorld::new(state.clone(), params.clone())?;
            let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params)?;
            cpu.step_n(40);
            world.step(&gpu.ctx.device, &gpu.ctx.queue, 40);
            let g = world.read_state(&gpu.ctx.device, &gpu.ctx.queue)?;
            out.push(Exactness {
                what: format!("K={k}, heuristics {h}, wind (6, 0, -3), 40 steps"),
                identical: g == *cpu.state(),
                mass_exact: g.total_mass() == state.total_mass() && cpu.state().total_mass() == state.total_mass(),
            });
        }
    }
    Ok(out)
}

/// GPU = CPU with rock, a source and a sink, in both models (every heuristic, K = 1-3, wind).
fn exactness_with_rock(gpu: &Gpu, quick: bool) -> AppResult<Vec<Exactness>> {
    let mut state = loam_core::State::new([18, 22, 16])?;
    state.add_rock(&loam_core::Shape::Hopper { centre: [9.0, 6.0, 8.0], bottom_radius: 2.0, top_radius: 7.0, height: 7.0, wall: 1.5 })?;
    state.fill(&loam_core::Shape::Hopper { centre: [9.0, 6.0, 8.0], bottom_radius: 2.0, top_radius: 7.0, height: 7.0, wall: 0.0 }, 0.9)?;
    let exchange = loam_core::Exchange {
        sources: vec![loam_core::Source { region: loam_core::Shape::Sphere { centre: [9.0, 17.0, 8.0], radius: 2.0 }, rate: 30.0, velocity: [0.0, -2.0, 0.0] }],
        sinks: vec![loam_core::Sink { min: [0, 0, 0], max: [17, 1, 15] }],
    };
    let heuristics: Vec<&str> = if quick { vec!["2"] } else { vec!["1", "2", "3", "4", "2,1"] };
    let mut out = Vec::new();
    for model in Model::ALL {
        for k in 1..=3 {
            for h in &heuristics {
                let params = SimParams { k: Reach::new(k)?, heuristics: Heuristic::parse_sequence(h)?, wind: [6.0, 0.0, -3.0], model, ..SimParams::default() };
                let mut cpu = CpuWorld::new(state.clone(), params.clone())?;
                cpu.set_exchange(exchange.clone())?;
                let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params)?;
                world.set_exchange(&gpu.ctx.device, exchange.clone())?;
                cpu.step_n(40);
                world.step(&gpu.ctx.device, &gpu.ctx.queue, 40);
                let g = world.read_state(&gpu.ctx.device, &gpu.ctx.queue)?;
                let ex = world.exchanged(&gpu.ctx.device, &gpu.ctx.queue)?;
                out.push(Exactness {
                    what: format!("rock, {model}, K={k}, heuristics {h}, wind (6, 0, -3), a source and a sink, 40 steps"),
                    identical: g == *cpu.state() && ex == cpu.exchanged(),
                    mass_exact: state.total_mass() + ex.poured - ex.drained == g.total_mass(),
                });
            }
        }
    }
    Ok(out)
}

fn cost(gpu: &Gpu) -> AppResult<Vec<Cost>> {
    let mut out = Vec::new();
    let mut clock = StepClock::new(gpu);
    for (scene, state) in [("drop 64³ (ball falling)", loam_bench::measure::bench_state([64; 3])?), ("column 64×40×64 (collapsing)", crate::scene::load("column")?.state)] {
        let mut ms = [0.0; 3];
        let runs = [SimParams::seed(), SimParams::default(), SimParams { flow: true, ..SimParams::default() }];
        for (i, params) in runs.into_iter().enumerate() {
            let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params)?;
            ms[i] = clock.fastest_step(gpu, &mut world, 3, 5)?;
        }
        out.push(Cost { scene, seed_ms: ms[0], sand_ms: ms[1], flow_ms: ms[2], source: clock.source().describe().to_string() });
    }
    Ok(out)
}

/// What rock costs a step: `loam bench`'s drop r10 (64³, a ball falling onto a floor 4 voxels
/// deep) with its floor of sand and of rock, and its hourglass, same run, after the bench's
/// untimed steps.
fn rock_cost(gpu: &Gpu) -> AppResult<RockCost> {
    use loam_bench::measure::{hourglass_state, rock_drop_state, small_drop_state, DROP_SETTLE, HOURGLASS_SETTLE};
    let mut clock = StepClock::new(gpu);
    let mut ms = [0.0; 3];
    for (i, (state, settle)) in [(small_drop_state([64; 3])?, DROP_SETTLE), (rock_drop_state([64; 3])?, DROP_SETTLE), (hourglass_state([64; 3])?, HOURGLASS_SETTLE)].into_iter().enumerate() {
        let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, SimParams::default())?;
        ms[i] = clock.fastest_step(gpu, &mut world, settle, 5)?;
    }
    Ok(RockCost { sand_floor_ms: ms[0], rock_floor_ms: ms[1], hourglass_ms: ms[2], source: clock.source().describe().to_string() })
}

/// The cost of a step with a rock floor against the same floor of sand.
struct RockCost {
    sand_floor_ms: f64,
    hourglass_ms: f64,
    rock_floor_ms: f64,
    source: String,
}

/// The resolution study at a = 2: the a = 2 collapse of `runout` and `finer`, those of the
/// plan's further R0 ([`resolution_runs`]).
fn resolution_study(runout: &[Collapse], finer: Vec<Collapse>) -> Vec<Collapse> {
    runout.iter().filter(|c| (c.aspect - 2.0).abs() < 0.25).cloned().chain(finer).collect()
}

/// The a = 2 collapses at the plan's further R0 of the resolution study, with `params`.
fn resolution_runs(on: Runner<'_>, plan: &Plan, params: &SimParams, progress: &Progress) -> AppResult<Vec<Collapse>> {
    let mut runs = Vec::new();
    for &r0 in &plan.resolution {
        progress.note(&format!("collapse a = 2, R0 = {r0}{}: running", if params.flow { " with flow" } else { "" }));
        let c = collapse(on, 2.0, r0, params, plan.max_steps)?;
        progress.tick(&format!("collapse a = 2, R0 = {r0}: runout {:.2}", c.front_runout()));
        runs.push(c);
    }
    Ok(runs)
}

/// What a scoped thread returned; its panic, if it panicked, goes on in the caller.
fn joined<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
}

/// Arguments of `loam report fidelity`.
#[derive(Debug, clap::Args)]
pub struct FidelityArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Where the physics runs (collapses, heaps, falls, silos, the blade, the hourglass): the GPU,
    /// or the CPU reference (the same figures, bit for bit; without a GPU, sooner than a
    /// software adapter). GPU = CPU, the costs and the shelf's sleep need the GPU either way.
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
}

/// Runs `loam report fidelity`.
pub fn run(fidelity_args: &FidelityArgs) -> AppResult<()> {
    let args = &fidelity_args.common;
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let on = Runner::of(fidelity_args.backend, &gpu);
    let parallel = matches!(on, Runner::Cpu);
    let plan = Plan::new(args.quick);
    let items = plan.repose.len() + 2 * plan.heap_repose.len() + plan.aspects.len() + plan.flow_aspects.len() + plan.resolution.len() * (1 + plan.flow_resolution as usize) + 4 + 1 + 2 + plan.silos.items() + 3 + 3;
    let progress = Progress::new("report fidelity", items);
    let base = SimParams::default();
    let flowing = SimParams { flow: true, ..base.clone() };
    // The physics in three independent groups. On the CPU reference they run side by side (each
    // run is one thread); on the GPU one after another, since they share its queue.
    let columns = || -> AppResult<_> {
        let mut repose = Vec::new();
        for &r in &plan.repose {
            progress.note(&format!("repose {r}°: column a = 1 collapsing"));
            let c = collapse(on, 1.0, plan.repose_r0, &SimParams { repose: r, ..base.clone() }, plan.max_steps)?;
            progress.tick(&format!("repose {r}°: flank {:.1}°", c.flank.unwrap_or(f64::NAN)));
            repose.push((r, c));
        }
        let mut runout = Vec::new();
        for &(a, r0) in &plan.aspects {
            progress.note(&format!("collapse a = {a}: running"));
            let c = collapse(on, a, r0, &base, plan.max_steps)?;
            progress.tick(&format!("collapse a = {a}: runout {:.2}", c.runout));
            runout.push(c);
        }
        Ok((repose, runout))
    };
    let heaps_and_flow = || -> AppResult<_> {
        let finer = resolution_runs(on, &plan, &base, &progress)?;
        let mut heaps = Vec::new();
        for flow in [false, true] {
            for &r in &plan.heap_repose {
                progress.note(&format!("heap poured at {r}°{}", if flow { " with flow" } else { "" }));
                let h = runs::poured_heap(on, r, flow, plan.heap_voxels, plan.max_steps)?;
                progress.tick(&format!("heap poured at {r}°: flank {:.1}°", h.flank.unwrap_or(f64::NAN)));
                heaps.push(h);
            }
        }
        let mut runout_flow = Vec::new();
        for &(a, r0) in &plan.flow_aspects {
            progress.note(&format!("collapse a = {a} with flow: running"));
            let c = collapse(on, a, r0, &flowing, plan.max_steps)?;
            progress.tick(&format!("collapse a = {a} with flow: runout {:.2}", c.front_runout()));
            runout_flow.push(c);
        }
        Ok((finer, heaps, runout_flow))
    };
    let falls_silos_blade = || -> AppResult<_> {
        let mut falls = Vec::new();
        for model in Model::ALL {
            let params = SimParams { model, passes: 4, ..SimParams::default() };
            for (body, density) in [("0.6-density cube", 0.6), ("full block", 1.0)] {
                progress.note(&format!("free fall: {body}, {model}"));
                falls.push((model, free_fall(on, body, 6, density, 20, &params)?));
                progress.tick(body);
            }
        }
        // The seed model's ball peels from below until no voxel of it is full: nothing to measure from.
        progress.note("free fall: a full ball, sand model");
        let balls = vec![ball::ball_fall(on, Model::Sand)?];
        progress.tick("a full ball");
        let silos = silo::discharges(on, &plan.silos, &progress)?;
        progress.note("a blade pushed 30 voxels through a sand bed");
        let blade_run = blade::blade(on)?;
        progress.tick(&format!("blade: berm {:.1} voxels", blade_run.rows.last().map_or(f64::NAN, |r| r.berm)));
        Ok((falls, balls, silos, blade_run))
    };
    let (first, second, third) = if parallel {
        std::thread::scope(|scope| {
            let second = scope.spawn(heaps_and_flow);
            let third = scope.spawn(falls_silos_blade);
            let first = columns();
            (first, joined(second), joined(third))
        })
    } else {
        (columns(), heaps_and_flow(), falls_silos_blade())
    };
    let ((repose, runout), (finer, heaps, runout_flow), (falls, balls, silos, blade_run)) = (first?, second?, third?);
    let resolution = resolution_study(&runout, finer);
    let resolution_flow = if plan.flow_resolution { resolution_study(&runout_flow, resolution_runs(on, &plan, &flowing, &progress)?) } else { Vec::new() };
    let sets = [
        CollapseSet { name: "The sand model", runout: &runout, resolution: &resolution },
        CollapseSet { name: "With flow", runout: &runout_flow, resolution: &resolution_flow },
    ];
    progress.note("rest on a shelf, the hourglass's symmetry");
    let rest = silo::rest_and_symmetry(&gpu, on)?;
    progress.tick("rest and symmetry");
    progress.note("GPU = CPU in the sand model");
    let mut exact = exactness(&gpu, args.quick)?;
    progress.tick("exactness");
    progress.note("GPU = CPU with rock, a source and a sink");
    exact.extend(exactness_with_rock(&gpu, args.quick)?);
    progress.tick("exactness with rock");
    progress.note("cost of rock");
    let rock_costs = rock_cost(&gpu)?;
    progress.tick("cost of rock");
    progress.note("GPU = CPU with moving bodies");
    exact.extend(blade::exactness_with_bodies(&gpu, args.quick)?);
    progress.tick("exactness with bodies");
    progress.note("cost of a body");
    let body_cost = blade::body_cost(&gpu)?;
    progress.tick("cost of a body");
    progress.note("cost of a step, seed and sand");
    let costs = cost(&gpu)?;
    progress.tick("cost");
    progress.finish();

    let mut head = header(Some(&gpu), None);
    // The physics's figures are the same bits on either; GPU = CPU and the costs are the adapter's.
    head.push(format!(
        "physics (collapses, heaps, falls, silos, blade, hourglass) run on: {}{}",
        on.adapter(),
        if parallel { ", three at a time (their ms/step is wall time beside the others)" } else { "" }
    ));
    let rock = rock_output::RockFigures { silos: &silos, rest: &rest, cost: &rock_costs };
    let mut md = markdown(&head, args.quick, &repose, &runout, &sets, &falls, &exact, &costs);
    md = md.replacen("\n## Column collapse: runout", &format!("{}\n## Column collapse: runout", output::heap_section(&heaps)), 1);
    md = md.replacen("\n## Exactness in the sand model", &format!("{}\n## Exactness in the sand model", ball::section(&balls)), 1);
    md += &rock_output::rock_section(&rock);
    md += &blade::section(&blade_run, &body_cost);
    let mut csv = csv(&repose, &runout, &falls);
    csv += &output::collapse_time_csv(&sets);
    csv += &output::heap_csv(&heaps);
    csv += &rock_output::rock_csv(&rock);
    csv += &blade::csv(&blade_run);
    csv += &ball::csv(&balls);
    let measured: Vec<(f64, f64)> = runout.iter().map(|c| (c.aspect, c.runout)).collect();
    let png = runout_plot(&measured).map_err(|e| AppError::run(format!("runout plot: {e}")))?;
    write_outputs(&args.out, &[("fidelity.md", md.into_bytes()), ("fidelity.csv", csv.into_bytes()), ("runout.png", png)])?;
    let broken: Vec<&Exactness> = exact.iter().filter(|e| !e.identical || !e.mass_exact).collect();
    let lost = repose.iter().map(|r| &r.1).chain(&runout).chain(&resolution).chain(&runout_flow).chain(&resolution_flow).any(|c| !c.mass_exact)
        || !silos.books_exact()
        || !rest.mass_exact
        || !blade_run.mass_exact
        || balls.iter().any(|b| !b.mass_exact)
        || heaps.iter().any(|h| !h.books_exact);
    eprintln!("loam report fidelity: wrote {}", args.out.join("fidelity.md").display());
    if !broken.is_empty() || lost {
        return Err(AppError::run(format!("{} GPU/CPU or mass checks failed (see fidelity.md)", broken.len() + lost as usize)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_laws_are_the_published_ones() {
        assert!((lube_runout(1.0) - 1.24).abs() < 1e-12 && (lube_runout(4.0) - 3.2).abs() < 1e-12);
        // A cone at 33° holding a cylinder of a = 1: R∞³ = 3 R0³ a / tan 33°.
        let r = cone_runout(1.0, 33.0) + 1.0;
        assert!((r.powi(3) * 33f64.to_radians().tan() / 3.0 - 1.0).abs() < 1e-12);
    }
}
