//! `loam report stability`: extreme inputs, each checked after every step for finite values, no
//! negative density, exact mass and bounded speed, on the GPU and against the CPU reference.
//!
//! The state is fixed point (u32 mass, i32 velocity), so NaN, infinities and negative density
//! cannot be stored; the checks run on the converted floating-point fields all the same, so a
//! change of representation could not slip past them. Mass and speed are the real tests.

use loam_bench::stability::{cases, speed_bound, variants, Case};
use loam_core::cpu::CpuWorld;
use loam_core::{Model, SimParams, State, World};

use super::{check_out, header, write_outputs, CommonArgs, Progress};
use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

/// Outcome of one case and variant.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Case name.
    pub case: &'static str,
    /// Grid size.
    pub size: [u32; 3],
    /// The parameters it ran with, in words.
    pub params: String,
    /// Steps run.
    pub steps: u32,
    /// Every density and velocity finite at every step.
    pub finite: bool,
    /// Smallest density seen.
    pub min_density: f32,
    /// Initial and final mass units.
    pub mass: (u64, u64),
    /// Largest speed seen, voxels/s.
    pub max_speed: f32,
    /// The bound K/dt·√3 + (|g| + |wind|)·dt.
    pub speed_bound: f32,
    /// Whether the GPU's final state equals the CPU reference's bit for bit (None: not run).
    pub gpu_equals_cpu: Option<bool>,
}

impl Outcome {
    /// Whether every check passed.
    pub fn pass(&self) -> bool {
        self.finite && self.min_density >= 0.0 && self.mass.0 == self.mass.1 && self.max_speed <= self.speed_bound && self.gpu_equals_cpu != Some(false)
    }
}

fn check(state: &State, o: &mut Outcome) {
    for d in state.densities() {
        o.finite &= d.is_finite();
        o.min_density = o.min_density.min(d);
    }
    for v in state.velocities() {
        o.finite &= v.iter().all(|c| c.is_finite());
    }
    o.max_speed = o.max_speed.max(state.stats().max_speed);
}

/// Runs one case with `params` for `steps` steps on the GPU (when given) and the CPU.
pub fn run_case(gpu: Option<&Gpu>, case: &Case, params: SimParams, steps: u32) -> AppResult<Outcome> {
    let mut o = Outcome {
        case: case.name,
        size: case.state.size(),
        params: format!(
            "{} K={} h={} passes={} dt={} g={} wind={}",
            params.model,
            params.k,
            params.heuristics.iter().map(|h| h.number().to_string()).collect::<Vec<_>>().join(","),
            params.passes,
            {
                let inv = 1.0 / params.dt as f64;
                if (inv - inv.round()).abs() < 1e-3 && inv >= 1.5 { format!("1/{}", inv.round()) } else { format!("{}", params.dt) }
            },
            params.gravity,
            if params.wind == [0.0; 3] { "0".to_string() } else { format!("({}, {}, {})", params.wind[0], params.wind[1], params.wind[2]) }
        ),
        steps,
        finite: true,
        min_density: f32::INFINITY,
        mass: (case.state.total_mass(), 0),
        max_speed: 0.0,
        speed_bound: speed_bound(&params),
        gpu_equals_cpu: None,
    };
    let mut cpu = CpuWorld::new(case.state.clone(), params.clone())?;
    let mut world = match gpu {
        Some(g) => Some(World::new(&g.ctx.device, &g.ctx.queue, g.pipelines.clone(), &case.state, params)?),
        None => None,
    };
    let mut last = case.state.clone();
    for _ in 0..steps {
        cpu.step();
        let s = match (&mut world, gpu) {
            (Some(w), Some(g)) => {
                w.step(&g.ctx.device, &g.ctx.queue, 1);
                w.read_state(&g.ctx.device, &g.ctx.queue)?
            }
            _ => cpu.state().clone(),
        };
        check(&s, &mut o);
        last = s;
    }
    o.mass.1 = last.total_mass();
    if world.is_some() {
        o.gpu_equals_cpu = Some(last == *cpu.state());
    }
    Ok(o)
}

/// The report as Markdown.
pub fn markdown(head: &[String], quick: bool, steps: u32, cases: &[Case], rows: &[Outcome]) -> String {
    let mut s = String::from("# Loam stability report\n\n");
    for h in head {
        s.push_str(&format!("- {h}\n"));
    }
    s.push_str(&format!(
        "- mode: {} ({} steps per case; variants {})\n\n",
        if quick { "--quick" } else { "full" },
        steps,
        if quick { "K=1 with heuristic 1, K=3 with heuristic 2, each in both models" } else { "K = 1, 2, 3 x heuristics 1-4, and K=2 with 2,1,2,1, each in both models (seed, sand)" }
    ));
    s.push_str(
        "Each case runs on the GPU, its state read back after every step, and on the CPU reference. Checks: every \
         density and velocity finite, no negative density, total mass exactly equal (integer units of 1/65536 of a \
         capacity), the largest speed of a non-empty voxel within K/dt·√3 + (|g| + |wind|)·dt, and the GPU's final \
         state equal to the CPU's bit for bit. The state is fixed point, so NaN and negative density cannot be stored; \
         mass and speed are the checks with teeth.\n\n",
    );
    s.push_str("| case | input |\n|---|---|\n");
    for c in cases {
        s.push_str(&format!("| {} | {} |\n", c.name, c.what));
    }
    s.push('\n');
    let failed = rows.iter().filter(|r| !r.pass()).count();
    s.push_str(&format!("**{} of {} runs pass{}.**\n\n", rows.len() - failed, rows.len(), if failed > 0 { "; failures are listed first in bold" } else { "" }));
    s.push_str("| case | grid | parameters | steps | finite | min density | mass start → end (units) | max speed / bound (voxels/s) | GPU = CPU | outcome |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    let mut ordered: Vec<&Outcome> = rows.iter().filter(|r| !r.pass()).collect();
    ordered.extend(rows.iter().filter(|r| r.pass()));
    for r in ordered {
        let [x, y, z] = r.size;
        let outcome = if r.pass() { "pass".to_string() } else { "**FAIL**".to_string() };
        s.push_str(&format!(
            "| {} | {x}×{y}×{z} | {} | {} | {} | {} | {} → {}{} | {:.3} / {:.3} | {} | {} |\n",
            r.case,
            r.params,
            r.steps,
            if r.finite { "yes" } else { "**no**" },
            r.min_density,
            r.mass.0,
            r.mass.1,
            if r.mass.0 == r.mass.1 { " (exact)" } else { " **(changed)**" },
            r.max_speed,
            r.speed_bound,
            match r.gpu_equals_cpu {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "not run",
            },
            outcome
        ));
    }
    s
}

/// Runs `loam report stability`.
pub fn run(args: &CommonArgs) -> AppResult<()> {
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let cases = cases()?;
    let variants = variants(args.quick);
    let steps = if args.quick { 10 } else { 60 };
    let progress = Progress::new("report stability", cases.len() * variants.len() * Model::ALL.len());
    let mut rows = Vec::new();
    for case in &cases {
        for model in Model::ALL {
            for (k, h) in &variants {
                let params = SimParams { k: *k, heuristics: h.clone(), model, ..case.params.clone() };
                progress.note(&format!("{} {model} K={k}: running {steps} steps", case.name));
                let o = run_case(Some(&gpu), case, params, steps)?;
                progress.tick(&format!("{} {model} K={k}: {}", case.name, if o.pass() { "pass" } else { "FAIL" }));
                rows.push(o);
            }
        }
    }
    progress.finish();
    let md = markdown(&header(Some(&gpu), None), args.quick, steps, &cases, &rows);
    write_outputs(&args.out, &[("stability.md", md.into_bytes())])?;
    let failed: Vec<String> = rows.iter().filter(|r| !r.pass()).map(|r| format!("{} ({})", r.case, r.params)).collect();
    if failed.is_empty() {
        eprintln!("loam report stability: all {} runs pass; wrote {}", rows.len(), args.out.join("stability.md").display());
        Ok(())
    } else {
        Err(AppError::run(format!("{} stability runs failed (see {}): {}", failed.len(), args.out.join("stability.md").display(), failed.join("; "))))
    }
}
