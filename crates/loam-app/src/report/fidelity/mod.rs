//! `loam report fidelity`: the sand model against granular physics, on the GPU:
//! - the angle of repose: a column released on the floor, its deposit's flank against `--repose`
//!   for 25°, 33° and 40°;
//! - the axisymmetric column collapse: runout (R∞ - R0) / R0 against aspect ratio a = H0 / R0,
//!   against Lube et al. (2004): about 1.24 a below a ≈ 1.7, about 1.6 a^0.5 above;
//! - free fall of a 0.6-density cube and of a full block against the ballistic path, in both
//!   models;
//! - GPU = CPU bit for bit in the sand model (K = 1-3, every heuristic, with wind), and the cost
//!   of a sand step against a seed step on the same scene, same run.
//!
//! Writes fidelity.md, fidelity.csv and runout.png; only once everything has run.

pub mod runs;

use loam_core::cpu::CpuWorld;
use loam_core::analysis::power_law_fit;
use loam_core::{Heuristic, Model, Reach, SimParams, World};

use self::runs::{collapse, free_fall, Collapse, FreeFall};
use super::plot::{render, Panel, Point};
use super::{check_out, header, write_outputs, CommonArgs, Progress, StepClock};
use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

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
    repose_r0: f64,
    max_steps: u32,
}

impl Plan {
    fn new(quick: bool) -> Self {
        if quick {
            Self { repose: vec![25.0, 33.0, 40.0], aspects: vec![(0.5, 6.0), (1.0, 6.0), (2.0, 4.0), (3.0, 4.0), (4.0, 4.0)], repose_r0: 6.0, max_steps: 2400 }
        } else {
            let aspects = [(0.5, 8.0), (1.0, 8.0), (1.5, 8.0), (2.0, 4.0), (3.0, 4.0), (4.0, 4.0), (6.0, 4.0), (8.0, 4.0)];
            Self { repose: vec![25.0, 33.0, 40.0], aspects: aspects.to_vec(), repose_r0: 8.0, max_steps: 4800 }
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

fn cost(gpu: &Gpu) -> AppResult<Vec<Cost>> {
    let mut out = Vec::new();
    let mut clock = StepClock::new(gpu);
    for (scene, state) in [("drop 64³ (ball falling)", loam_bench::measure::bench_state([64; 3])?), ("column 64×40×64 (collapsing)", crate::scene::load("column")?.state)] {
        let mut ms = [0.0; 2];
        for (i, model) in Model::ALL.into_iter().enumerate() {
            let params = SimParams { model, ..SimParams::default() };
            let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params)?;
            ms[i] = clock.fastest_step(gpu, &mut world, 3, 5)?;
        }
        out.push(Cost { scene, seed_ms: ms[0], sand_ms: ms[1], source: clock.source().describe().to_string() });
    }
    Ok(out)
}

/// Runs `loam report fidelity`.
pub fn run(args: &CommonArgs) -> AppResult<()> {
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let plan = Plan::new(args.quick);
    let items = plan.repose.len() + plan.aspects.len() + 4 + 2;
    let progress = Progress::new("report fidelity", items);
    let base = SimParams::default();
    let mut repose = Vec::new();
    for &r in &plan.repose {
        progress.note(&format!("repose {r}°: column a = 1 collapsing"));
        let c = collapse(&gpu, 1.0, plan.repose_r0, &SimParams { repose: r, ..base.clone() }, plan.max_steps)?;
        progress.tick(&format!("repose {r}°: flank {:.1}°", c.flank.unwrap_or(f64::NAN)));
        repose.push((r, c));
    }
    let mut runout = Vec::new();
    for &(a, r0) in &plan.aspects {
        progress.note(&format!("collapse a = {a}: running"));
        let c = collapse(&gpu, a, r0, &base, plan.max_steps)?;
        progress.tick(&format!("collapse a = {a}: runout {:.2}", c.runout));
        runout.push(c);
    }
    let mut falls = Vec::new();
    for model in Model::ALL {
        let params = SimParams { model, passes: 4, ..SimParams::default() };
        for (body, density) in [("0.6-density cube", 0.6), ("full block", 1.0)] {
            progress.note(&format!("free fall: {body}, {model}"));
            falls.push((model, free_fall(&gpu, body, 6, density, 20, &params)?));
            progress.tick(body);
        }
    }
    progress.note("GPU = CPU in the sand model");
    let exact = exactness(&gpu, args.quick)?;
    progress.tick("exactness");
    progress.note("cost of a step, seed and sand");
    let costs = cost(&gpu)?;
    progress.tick("cost");
    progress.finish();

    let head = header(Some(&gpu), None);
    let md = markdown(&head, args.quick, &repose, &runout, &falls, &exact, &costs);
    let csv = csv(&repose, &runout, &falls);
    let png = runout_plot(&runout).map_err(|e| AppError::run(format!("runout plot: {e}")))?;
    write_outputs(&args.out, &[("fidelity.md", md.into_bytes()), ("fidelity.csv", csv.into_bytes()), ("runout.png", png)])?;
    let broken: Vec<&Exactness> = exact.iter().filter(|e| !e.identical || !e.mass_exact).collect();
    let lost = repose.iter().map(|r| &r.1).chain(&runout).any(|c| !c.mass_exact);
    eprintln!("loam report fidelity: wrote {}", args.out.join("fidelity.md").display());
    if !broken.is_empty() || lost {
        return Err(AppError::run(format!("{} GPU/CPU or mass checks failed (see fidelity.md)", broken.len() + lost as usize)));
    }
    Ok(())
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

fn markdown(head: &[String], quick: bool, repose: &[(f32, Collapse)], runout: &[Collapse], falls: &[(Model, FreeFall)], exact: &[Exactness], costs: &[Cost]) -> String {
    let mut s = String::from("# Loam fidelity report: the sand model against granular physics\n\n");
    for h in head {
        s.push_str(&format!("- {h}\n"));
    }
    s.push_str(&format!("- mode: {}\n\n", if quick { "--quick (smaller columns, fewer aspect ratios)" } else { "full" }));
    s.push_str("Columns are cylinders of full sand (density 1) released at rest on the floor, run until the state is a fixed point (checked every 30 steps), dt = 1/60 s, g = 9.81 voxels/s², K = 1, heuristic 1, 4 passes. The deposit is measured on its height field (sum of densities per column), averaged in rings of one voxel about the vertical through its centre of mass: R∞ is where that profile falls below 0.25 voxel, R0 is the cylinder's from its floor area, and the flank angle is the least-squares slope of the profile between 20% and 80% of its peak.\n\n");

    s.push_str("## Angle of repose\n\nA column of aspect ratio 1; target: flank within ±2° of `--repose`.\n\n| --repose | R0 (voxels) | flank | error | steps to rest | mass exact |\n|---|---|---|---|---|---|\n");
    for (r, c) in repose {
        let err = c.flank.map(|f| f - *r as f64);
        let ok = err.is_some_and(|e| e.abs() <= 2.0);
        s.push_str(&format!(
            "| {r}° | {:.2} | {}° | {}{}° | {}{} | {} |\n",
            c.r0,
            opt(c.flank, 2),
            if err.unwrap_or(0.0) >= 0.0 { "+" } else { "" },
            opt(err, 2),
            c.steps,
            if c.settled { "" } else { " (cap)" },
            if ok && c.mass_exact { "yes" } else if c.mass_exact { "yes (angle off target)" } else { "**no**" }
        ));
    }

    s.push_str("\n## Column collapse: runout against aspect ratio\n\nRunout (R∞ − R0)/R0 against a = H0/R0, beside Lube et al. (2004): 1.24·a below a ≈ 1.7, 1.6·a^0.5 above; and beside the quasi-static cone, (3a / tan 33°)^(1/3) − 1, what a rule without momentum leaves. Plotted in runout.png.\n\n| a | R0 | H0 | R∞ | runout | Lube et al. | ratio | quasi-static cone | flank | steps | ms/step |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for c in runout {
        let lube = lube_runout(c.aspect);
        s.push_str(&format!(
            "| {:.2} | {:.2} | {} | {:.2} | {:.3} | {:.3} | {:.2} | {:.3} | {}° | {}{} | {:.1} |\n",
            c.aspect,
            c.r0,
            c.h0,
            c.r_inf,
            c.runout,
            lube,
            c.runout / lube,
            cone_runout(c.aspect, 33.0),
            opt(c.flank, 1),
            c.steps,
            if c.settled { "" } else { " (cap)" },
            c.ms_per_step
        ));
    }
    let tall = fit_tall(runout);
    let short = fit_short(runout);
    s.push_str("\n| fit | measured | Lube et al. | target | met |\n|---|---|---|---|---|\n");
    if let Some((c, p)) = tall {
        s.push_str(&format!("| exponent, a ≥ 2 | {p:.3} | 0.5 | ±0.15 | {} |\n", if (p - 0.5).abs() <= 0.15 { "yes" } else { "no" }));
        s.push_str(&format!("| prefactor, a ≥ 2 | {c:.3} | 1.6 | ±30% | {} |\n", if (c / 1.6 - 1.0).abs() <= 0.3 { "yes" } else { "no" }));
    }
    if let Some(k) = short {
        s.push_str(&format!("| slope, a < 1.7 | {k:.3} | 1.24 | — | — |\n"));
    }
    let off_cone = runout.iter().map(|c| (c.runout / cone_runout(c.aspect, 33.0) - 1.0).abs()).fold(0.0, f64::max);
    s.push_str(&format!("\nWhat holds the runout back: the deposits lie within {:.0}% of the quasi-static cone's runout at every a measured.", 100.0 * off_cone));
    s.push_str(" Falling sand that lands on a slope does slide on with the tangential part of its speed (`loam.slope_apply`), but each time it meets sand it shares its momentum by the density-weighted mean of the seed's advection, and a part aimed at a full voxel comes back with zero velocity (the seed's locking), so the momentum that spreads a real collapse's base is lost within a few voxels. The exponent follows from the cone's geometry at these small R0; the prefactor needs momentum that survives contact.\n");

    s.push_str("\n## Free fall\n\nA 6³ cube released 20 voxels above the floor, followed for the steps it takes to fall 18 voxels ballistically (before it lands). The ballistic box is the cube moved by g t²/2, grown by one voxel on every side. Target for a full block in the sand model: at least 90% inside and the vertical spread within 25% of the start.\n\n| model | body | steps | ballistic drop | centre-of-mass drop | inside the box | vertical spread | peak density |\n|---|---|---|---|---|---|---|---|\n");
    for (m, f) in falls {
        s.push_str(&format!(
            "| {m} | {} | {} | {:.2} | {:.2} | {:.1}% | {:.2}× | {:.2} |\n",
            f.body,
            f.steps,
            f.ballistic_drop,
            f.drop,
            100.0 * f.in_box,
            f.spread,
            f.peak
        ));
    }
    if let Some((_, f)) = falls.iter().find(|(m, f)| *m == Model::Sand && f.density >= 1.0) {
        let met = f.in_box >= 0.9 && f.spread <= 1.25;
        s.push_str(&format!(
            "\nThe sand model's full block: {:.1}% inside, spread {:.2}× — target {}. In the sand model a full voxel falls by whole voxels (the fraction carried in its velocity's w), a full voxel that moves all of itself away is not locked against what arrives in its place, and sand rests only on full sand that reaches the floor (within 8 voxels): so a block released in the air falls as one piece. Below capacity the sand model keeps the seed's fractional motion (the 0.6-density cube spreads as in the seed), which is what lets slopes settle at the angle of repose. The seed's locking peels a block from below in both rows of the seed model.\n",
            100.0 * f.in_box,
            f.spread,
            if met { "met" } else { "**not met**" }
        ));
    }

    s.push_str("\n## Exactness in the sand model\n\nThe GPU's state after 40 steps against the CPU reference's, on a small collapsing column with a ball of density 0.8 (20×14×18).\n\n| configuration | GPU = CPU | mass exact |\n|---|---|---|\n");
    for e in exact {
        s.push_str(&format!("| {} | {} | {} |\n", e.what, if e.identical { "yes" } else { "**no**" }, if e.mass_exact { "yes" } else { "**no**" }));
    }

    s.push_str("\n## Cost of the sand model\n\nThe fastest of 5 steps after 3 warm-up steps, each model on the same scene in this run.\n\n| scene | seed (ms/step) | sand (ms/step) | sand / seed | times |\n|---|---|---|---|---|\n");
    for c in costs {
        s.push_str(&format!("| {} | {:.2} | {:.2} | {:.2} | {} |\n", c.scene, c.seed_ms, c.sand_ms, c.sand_ms / c.seed_ms, c.source));
    }
    s
}

fn csv(repose: &[(f32, Collapse)], runout: &[Collapse], falls: &[(Model, FreeFall)]) -> String {
    let mut s = String::from("experiment,parameter,value,measured,reference,steps\n");
    for (r, c) in repose {
        s.push_str(&format!("repose_flank_deg,repose,{r},{},{r},{}\n", opt(c.flank, 4), c.steps));
    }
    for c in runout {
        s.push_str(&format!("collapse_runout,aspect,{:.4},{:.4},{:.4},{}\n", c.aspect, c.runout, lube_runout(c.aspect), c.steps));
    }
    for (m, f) in falls {
        let body = f.body.replace(' ', "_");
        s.push_str(&format!("free_fall_in_box,{m}/{body},{},{:.4},0.9,{}\n", f.density, f.in_box, f.steps));
        s.push_str(&format!("free_fall_spread,{m}/{body},{},{:.4},1.25,{}\n", f.density, f.spread, f.steps));
        s.push_str(&format!("free_fall_drop,{m}/{body},{},{:.4},{:.4},{}\n", f.density, f.drop, f.ballistic_drop, f.steps));
    }
    s
}

fn runout_plot(runout: &[Collapse]) -> Result<Vec<u8>, String> {
    let mut points: Vec<Point> = runout
        .iter()
        .map(|c| Point { x: c.aspect, y: c.runout, front: false, series: "Loam, sand model".into(), tag: format!("a={:.1}", c.aspect) })
        .collect();
    let mut a = 0.4;
    while a <= 10.0 {
        points.push(Point { x: a, y: lube_runout(a), front: false, series: "Lube et al. 2004".into(), tag: String::new() });
        points.push(Point { x: a, y: cone_runout(a, 33.0), front: false, series: "quasi-static cone".into(), tag: String::new() });
        a *= 1.12;
    }
    let panel = Panel { title: "Column collapse: runout against aspect ratio".into(), x_label: "a = H0 / R0".into(), y_label: "(R∞ − R0) / R0".into(), points };
    render(&[panel], 1, 900, 560, "Axisymmetric collapses of full sand columns (repose 33°), against Lube et al. (2004)")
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
