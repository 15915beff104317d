//! Granular column collapses on the GPU, with and without flow: the front against time, the
//! runout against Lube et al. (2004), the times in τ = sqrt(H0 / g), measured as `loam report
//! fidelity` measures them (the front: the outer edge of the outermost one-voxel ring whose mean
//! height exceeds 0.25 voxel). Quicker than the report for a few columns at a chosen R0:
//!
//! `cargo run --release -p loam-core --example collapse -- [R0] [a,a,...] [--flow] [--repose DEG]`
//! (defaults: R0 = 8, a = 0.5,1,2,4, no flow, 33°).
//!
//! `... --example collapse -- --heaps VOXELS [DEG,DEG,...] [--flow] [--drop Y]` pours heaps
//! instead, as the report does (from a 4 × 4 source Y voxels up, default 17, 40 voxels/s at 4
//! voxels/s down; defaults 25,33,40), and gives each one's flank between 0.2 and 0.8 of its top
//! (`--profile`: and its mean height ring by ring, as the pour ends, as it ends without the
//! stream still falling, and at rest; `--watch`: the sand still sliding and the flank as it
//! relaxes after the pour).
//!
//! `--cpu` runs either on the CPU reference (the same bits; on a machine without a GPU, sooner
//! than a software adapter).

use std::sync::Arc;

use loam_core::analysis::Deposit;
use loam_core::cpu::CpuWorld;
use loam_core::{Exchange, GpuContext, RunToRest, Shape, SimParams, SimPipelines, Source, State, World};

/// A world on the GPU or on the CPU reference: what these runs ask of it.
enum Run<'a> {
    Gpu(&'a GpuContext, Box<World>),
    Cpu(Box<CpuWorld>),
}

impl<'a> Run<'a> {
    fn new(gpu: Option<(&'a GpuContext, &Arc<SimPipelines>)>, state: &State, params: SimParams) -> loam_core::Result<Self> {
        Ok(match gpu {
            Some((ctx, p)) => Run::Gpu(ctx, Box::new(World::new(&ctx.device, &ctx.queue, p.clone(), state, params)?)),
            None => Run::Cpu(Box::new(CpuWorld::new(state.clone(), params)?)),
        })
    }
    fn step(&mut self, n: u32) {
        match self {
            Run::Gpu(c, w) => w.step(&c.device, &c.queue, n),
            Run::Cpu(w) => w.step_n(n),
        }
    }
    fn set_exchange(&mut self, exchange: Exchange) -> loam_core::Result<()> {
        match self {
            Run::Gpu(c, w) => w.set_exchange(&c.device, exchange),
            Run::Cpu(w) => w.set_exchange(exchange),
        }
    }
    fn poured(&self) -> loam_core::Result<u64> {
        Ok(match self {
            Run::Gpu(c, w) => w.exchanged(&c.device, &c.queue)?.poured,
            Run::Cpu(w) => w.exchanged().poured,
        })
    }
    fn state(&self) -> loam_core::Result<State> {
        match self {
            Run::Gpu(c, w) => w.read_state(&c.device, &c.queue),
            Run::Cpu(w) => Ok(w.state().clone()),
        }
    }
    fn run_to_rest(&mut self, every: u32, max_steps: u32, observe: impl FnMut(u32, &State)) -> loam_core::Result<RunToRest> {
        match self {
            Run::Gpu(c, w) => w.run_to_rest(&c.device, &c.queue, every, max_steps, observe),
            Run::Cpu(w) => Ok(w.run_to_rest(every, max_steps, observe)),
        }
    }
}

/// A GPU and the simulation pipelines compiled for it.
type Gpu = (GpuContext, Arc<SimPipelines>);

/// The GPU, or None with `--cpu`; and the line that says which.
fn open(cpu: bool) -> loam_core::Result<(Option<Gpu>, String)> {
    if cpu {
        return Ok((None, "cpu reference (loam-core::cpu)".into()));
    }
    let ctx = loam_core::create_device_from_env()?;
    let pipelines = Arc::new(SimPipelines::new(&ctx.device));
    let line = ctx.adapter_line();
    Ok((Some((ctx, pipelines)), line))
}

/// Lube et al. (2004), axisymmetric: (R∞ − R0) / R0 against a.
fn lube(a: f64) -> f64 {
    if a < 1.7 {
        1.24 * a
    } else {
        1.6 * a.sqrt()
    }
}

/// `text` as a positive finite number, or a one-line error and exit status 2.
fn positive(text: &str, what: &str) -> f64 {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => v,
        _ => {
            eprintln!("collapse: {what} '{text}' is not a positive number");
            std::process::exit(2);
        }
    }
}

/// A comma-separated list of positive numbers, each checked as [`positive`].
fn positives(text: &str, what: &str) -> Vec<f64> {
    text.split(',').map(|x| positive(x, what)).collect()
}

fn main() -> loam_core::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |name: &str| args.iter().position(|a| a == name);
    // The value after a flag; a flag given without one is an error.
    let value = |name: &str| {
        flag(name).map(|i| match args.get(i + 1) {
            Some(v) if !v.starts_with("--") => v.clone(),
            _ => {
                eprintln!("collapse: {name} needs a value");
                std::process::exit(2);
            }
        })
    };
    let flow = flag("--flow").is_some();
    let repose = value("--repose").map_or(33.0, |v| positive(&v, "--repose")) as f32;
    let heaps = value("--heaps").map(|v| positive(&v, "--heaps"));
    let drop = value("--drop").map_or(17.0, |v| positive(&v, "--drop")).round() as f32;
    // The positional arguments: those that are neither a flag nor the value after one.
    let values = [flag("--repose"), flag("--heaps"), flag("--drop")].map(|i| i.map(|i| i + 1));
    let plain: Vec<&String> = args.iter().enumerate().filter(|&(i, a)| !a.starts_with("--") && !values.contains(&Some(i))).map(|(_, a)| a).collect();
    if let Some(voxels) = heaps {
        let angles: Vec<f32> = plain.first().map_or_else(|| vec![25.0, 33.0, 40.0], |s| positives(s, "angle").into_iter().map(|a| a as f32).collect());
        return pour_heaps(voxels, &angles, flow, drop, flag("--profile").is_some(), flag("--cpu").is_some(), flag("--watch").is_some());
    }
    let r0 = plain.first().map_or(8.0, |a| positive(a, "R0"));
    let aspects = plain.get(1).map_or_else(|| vec![0.5, 1.0, 2.0, 4.0], |s| positives(s, "a"));
    let (gpu, line) = open(flag("--cpu").is_some())?;
    let gpu = gpu.as_ref().map(|(c, p)| (c, p));
    println!("{line}; R0 = {r0}, repose {repose}°, flow {flow}");
    let params = SimParams { repose, flow, ..SimParams::default() };
    for &a in &aspects {
        let h0 = (a * r0).round().max(1.0);
        let half = (r0 * (1.0 + 1.6 * lube(a))).ceil() as u32 + 6;
        let mut start = State::new([2 * half, h0 as u32 + 4, 2 * half])?;
        let c = half as f32 - 0.5;
        start.add_height_field(1.0, |x, z| if ((x - c).powi(2) + (z - c).powi(2)).sqrt() <= r0 as f32 { h0 as f32 } else { 0.0 })?;
        let before = Deposit::of(&start);
        let r0_area = (before.height.iter().filter(|&&h| h > 0.0).count() as f64 / std::f64::consts::PI).sqrt();
        let tau_steps = (h0 / params.gravity as f64).sqrt() / params.dt as f64;
        let mut world = Run::new(gpu, &start, params.clone())?;
        let mut fronts = Vec::new();
        let run = world.run_to_rest(30, 6000, |steps, now| fronts.push((steps as f64 / tau_steps, Deposit::of(now).front(0.25))))?;
        // At rest since the check before the one that found it settled, when every speed is 0.
        let rest = (run.settled && run.state.stats().max_speed == 0.0).then(|| (run.steps - 30) as f64 / tau_steps);
        let last = run.state;
        let end = Deposit::of(&last);
        let front = end.front(0.25);
        let runout = (front - r0_area) / r0_area;
        let start_front = before.front(0.25);
        let t95 = fronts.iter().find(|p| p.1 >= start_front + 0.95 * (front - start_front)).map_or(f64::NAN, |p| p.0);
        let a_area = h0 / r0_area;
        println!(
            "a {a_area:.2}: front {front:.2}, runout {runout:.3} against Lube's {:.3} ({:.2}), R99 {:.2}, H∞/R0 {:.2}, flank {:.1}°, front at 95% by {t95:.2} τ, at rest by {} τ",
            lube(a_area),
            runout / lube(a_area),
            end.radius_holding(0.99),
            end.height.iter().copied().fold(0.0, f64::max) / r0_area,
            end.flank_angle(0.2, 0.8).unwrap_or(f64::NAN),
            rest.map_or("—".into(), |t| format!("{t:.2}")),
        );
    }
    Ok(())
}

/// Pours `voxels` of sand at each angle of repose as `loam report fidelity` does, runs the heap to
/// rest and prints its flank.
fn pour_heaps(voxels: f64, angles: &[f32], flow: bool, source_y: f32, profile: bool, cpu: bool, watch: bool) -> loam_core::Result<()> {
    let (gpu, line) = open(cpu)?;
    let gpu = gpu.as_ref().map(|(c, p)| (c, p));
    println!("{line}; heaps of {voxels} voxels, flow {flow}, poured from {source_y} voxels up");
    for &repose in angles {
        let tan = (repose as f64).to_radians().tan();
        let radius = (3.0 * voxels / (std::f64::consts::PI * tan)).cbrt();
        let side = 2 * (radius * 1.5).ceil() as u32 + 12;
        let c = side as f32 / 2.0 - 0.5;
        let params = SimParams { repose, flow, ..SimParams::default() };
        let mut world = Run::new(gpu, &State::new([side, source_y as u32 + 3, side])?, params)?;
        // The report's source (loam-app report/fidelity/runs.rs): 4 × 1 × 4 voxels, 40 voxels/s.
        let source = Source { region: Shape::Box { min: [c - 1.5, source_y, c - 1.5], max: [c + 1.5, source_y, c + 1.5] }, rate: 40.0, velocity: [0.0, -4.0, 0.0] };
        world.set_exchange(Exchange { sources: vec![source], sinks: vec![] })?;
        let target = (voxels * loam_core::units::MASS_ONE as f64) as u64;
        let mut steps = 0;
        while world.poured()? < target && steps < 20_000 {
            world.step(30);
            steps += 30;
        }
        let poured = world.poured()? as f64 / loam_core::units::MASS_ONE as f64;
        // The profile as the pour ends (the stream still in the air counts in its columns).
        let poured_profile = if profile { Some(Deposit::of(&world.state()?).radial_profile(1.0)) } else { None };
        // And without the stream: in each column only the sand up to its first empty voxel.
        let landed_profile = if profile { Some(Deposit::of(&landed(&world.state()?)).radial_profile(1.0)) } else { None };
        world.set_exchange(Exchange::default())?;
        // `--watch`: how the heap relaxes after the pour, every 30 steps.
        let run = world.run_to_rest(30, 40_000 - steps, |n, s| {
            if watch && (n <= 300 || n % 150 == 0) {
                let one = loam_core::units::VEL_ONE as f64;
                let sliding: Vec<f64> = (0..s.len()).filter(|&i| s.mass[i] != 0).map(|i| (s.velocity[i][0] as f64).hypot(s.velocity[i][2] as f64) / one).filter(|&v| v > 0.0).collect();
                let fastest = sliding.iter().copied().fold(0.0, f64::max);
                let flank = Deposit::of(s).flank_angle(0.2, 0.8).unwrap_or(f64::NAN);
                let holding = (0..s.len()).filter(|&i| s.mass[i] != 0).count();
                println!("  {n} steps after the pour: {} of the {holding} voxels holding sand sliding, fastest {fastest:.2} voxels/s, flank {flank:.2}°", sliding.len());
            }
        })?;
        steps += run.steps;
        let deposit = Deposit::of(&run.state);
        let top = deposit.height.iter().copied().fold(0.0, f64::max);
        let rest = if run.settled { "at rest" } else { "not at rest" };
        println!("repose {repose}°: {poured:.0} voxels poured, flank {:.2}°, top {top:.2}, foot {:.2}, {steps} steps, {rest}", deposit.flank_angle(0.2, 0.8).unwrap_or(f64::NAN), deposit.front(0.25));
        if let Some(at_pour_end) = poured_profile {
            let rings = |p: &[(f64, f64)]| p.iter().filter(|(_, h)| *h > 0.0).map(|(r, h)| format!("{r:.1}:{h:.2}")).collect::<Vec<_>>().join(" ");
            println!("  mean height by ring (radius:height) as the pour ends: {}", rings(&at_pour_end));
            if let Some(landed) = &landed_profile {
                println!("  as the pour ends, the sand in the air left out: {}", rings(landed));
            }
            println!("  and at rest: {}", rings(&deposit.radial_profile(1.0)));
        }
    }
    Ok(())
}

/// `state` with only the sand that lies on the floor in each column: from the bottom up to the
/// first empty voxel or the first falling faster than a fall from rest through one voxel, √(2g)
/// (the stream still falling through the air above the heap left out).
fn landed(state: &State) -> State {
    let falling = -((2.0f64 * 9.81).sqrt() * loam_core::units::VEL_ONE as f64) as i32;
    let mut s = state.clone();
    let [sx, sy, sz] = s.size();
    for z in 0..sz {
        for x in 0..sx {
            let mut gap = false;
            for y in 0..sy {
                let i = s.index([x, y, z]);
                gap = gap || s.mass[i] == 0 || s.velocity[i][1] < falling;
                if gap {
                    s.mass[i] = 0;
                }
            }
        }
    }
    s
}
