//! The rock experiments of `loam report fidelity`: silo discharge against Beverloo's law, and
//! rest and symmetry with rock (a shelf in mid-air, an hourglass).

use loam_core::{Exchange, Heuristic, Model, Shape, SimParams, Sink, State, World};

use crate::error::{AppError, AppResult};
use crate::report::{check_out, header, write_outputs, CommonArgs, Progress};
use crate::sim::{Backend, Gpu, Runner};

/// Steps between the readbacks that time a discharge.
const READ_EVERY: u32 = 10;
/// Voxels of catch chamber under a silo's floor (its bottom two layers drain).
const CATCH: u32 = 6;
/// The silo's wall thickness, voxels.
const WALL: f32 = 2.0;

/// One discharge: a flat-bottomed silo of inner width `width` with a round orifice of diameter
/// `d` in its floor, filled `fill` voxels high with full sand, drained by a sink below.
#[derive(Clone, Debug)]
pub struct Discharge {
    pub d: f64,
    pub width: f64,
    pub fill: f64,
    pub gravity: f64,
    /// Voxels of sand in the silo at the start.
    pub start: f64,
    /// The discharge rate while 95% to `SiloPlan::until` of the sand remains, voxels/s; None if
    /// it never got there.
    pub rate: Option<f64>,
    /// Seconds at which 95% and `SiloPlan::until` remained.
    pub t95: Option<f64>,
    pub t_until: Option<f64>,
    pub steps: u32,
    /// start + poured − drained = now at every readback.
    pub books_exact: bool,
}

/// The state of a silo and its sink; the first level above its floor.
pub fn silo(d: f64, width: f64, fill: f64) -> AppResult<(State, Exchange, u32)> {
    let side = (width as f32 + 2.0 * WALL + 1.0).ceil() as u32 | 1;
    // An odd side: the silo is symmetric about its centre voxel.
    let c = (side / 2) as f32;
    let floor = CATCH + 2;
    let height = floor + fill.ceil() as u32 + 4;
    let mut s = State::new([side, height, side])?;
    let top = side as f32;
    s.add_rock(&Shape::Plate { min: [0.0, CATCH as f32, 0.0], max: [top, CATCH as f32 + 1.0, top], hole_centre: [c, c], hole_radius: d as f32 / 2.0 })?;
    let r = width as f32 / 2.0;
    s.add_rock(&Shape::Cylinder { centre: [c, floor as f32, c], radius: r, height: height as f32, wall: WALL })?;
    s.fill(&Shape::Cylinder { centre: [c, floor as f32, c], radius: r, height: fill as f32 - 1.0, wall: 0.0 }, 1.0)?;
    let sink = Sink { min: [0, 0, 0], max: [side - 1, 1, side - 1] };
    Ok((s, Exchange { sources: vec![], sinks: vec![sink] }, floor))
}

/// The sand model's parameters for the silos: heuristic 2 (sand spreads sideways from an
/// overfull voxel, as it does through an orifice), gravity `g`.
pub fn silo_params(g: f64) -> SimParams {
    SimParams { model: Model::Sand, gravity: g as f32, heuristics: vec![Heuristic::Spread], ..SimParams::default() }
}

/// Runs one discharge until the fraction `plan.until` of the sand remains in the silo, or
/// `max_steps` (with `plan.flow`, the sand model's flow with inertia).
pub fn discharge(on: Runner<'_>, d: f64, width: f64, fill: f64, g: f64, plan: &SiloPlan, max_steps: u32) -> AppResult<Discharge> {
    let (state, exchange, floor) = silo(d, width, fill)?;
    let (flow, until) = (plan.flow, plan.until);
    let params = SimParams { flow, ..silo_params(g) };
    let dt = params.dt as f64;
    let mut world = on.world(&state, params)?;
    world.set_exchange(exchange)?;
    let in_silo = |s: &State| -> u64 { (0..s.len()).filter(|&i| s.position(i)[1] >= floor).map(|i| s.mass[i] as u64).sum() };
    let start = in_silo(&state) as f64;
    let (mut t95, mut t_until) = (None, None);
    let (mut steps, mut books_exact) = (0, true);
    let mut last = (0.0, 1.0);
    while steps < max_steps && t_until.is_none() {
        world.step(READ_EVERY);
        steps += READ_EVERY;
        let now = world.state()?;
        let ex = world.exchanged()?;
        books_exact &= state.total_mass() + ex.poured - ex.drained == now.total_mass();
        let (t, f) = (steps as f64 * dt, in_silo(&now) as f64 / start);
        // The time each fraction was crossed, interpolated between readbacks.
        let cross = |level: f64| last.0 + (t - last.0) * (last.1 - level) / (last.1 - f);
        if t95.is_none() && f <= 0.95 {
            t95 = Some(cross(0.95));
        }
        if f <= until {
            t_until = Some(cross(until));
        }
        last = (t, f);
    }
    let rate = t95.zip(t_until).map(|(a, b)| (0.95 - until) * start / loam_core::units::MASS_ONE as f64 / (b - a));
    Ok(Discharge { d, width, fill, gravity: g, start: start / loam_core::units::MASS_ONE as f64, rate, t95, t_until, steps, books_exact })
}

/// The silos a report drains: orifice diameters, the one whose fill height and gravity vary,
/// and the steps each may take (three times as many for the tall fill and g / 4).
#[derive(Clone, Debug)]
pub struct SiloPlan {
    pub orifices: Vec<f64>,
    pub varied_orifice: f64,
    pub max_steps: u32,
    /// The fraction of the sand left that ends each discharge's measured window (from 95%).
    pub until: f64,
    /// The sand model's flow with inertia (`SimParams::flow`).
    pub flow: bool,
}

impl SiloPlan {
    /// The quick run: D = 4, 5 and 6 (three points fit three parameters exactly), W while 95% to
    /// 85% remains (the test command runs it: the silos were most of its time at 70%); the full
    /// one: D = 4 to 16 (issue 17's range), the fill and gravity varied at D = 8, W from 95% to 70%.
    pub fn new(quick: bool) -> Self {
        if quick {
            Self { orifices: vec![4.0, 5.0, 6.0], varied_orifice: 4.0, max_steps: 3000, until: 0.85, flow: false }
        } else {
            Self { orifices: vec![4.0, 6.0, 8.0, 10.0, 12.0, 16.0], varied_orifice: 8.0, max_steps: 12000, until: 0.70, flow: false }
        }
    }

    /// Other orifices (`loam report silo --orifices`): the varied one stays the plan's if it is
    /// among them, else it is the first given.
    pub fn with_orifices(self, orifices: Vec<f64>) -> Self {
        let varied_orifice = if orifices.contains(&self.varied_orifice) { self.varied_orifice } else { orifices[0] };
        Self { orifices, varied_orifice, ..self }
    }

    /// The discharges this plan runs, for a progress bar.
    pub fn items(&self) -> usize {
        self.orifices.len() + 2 + usize::from(!self.orifices.contains(&self.varied_orifice))
    }
}

/// A silo's inner width for orifice `d`: 2.5 D, and at least 10 voxels.
pub fn silo_width(d: f64) -> f64 {
    (2.5 * d).max(10.0)
}

/// A silo's fill height for its width: 1.5 widths.
pub fn silo_fill(width: f64) -> f64 {
    1.5 * width
}

/// Every discharge of a plan: one silo per orifice, and the varied orifice's with 3× the fill
/// and at g / 4.
#[derive(Clone, Debug)]
pub struct SiloSet {
    /// Silos of every orifice, 1.5 widths of fill, g.
    pub silos: Vec<Discharge>,
    /// The silo whose fill height and gravity vary, as it is, with 3× the fill, and at g / 4.
    pub base: Discharge,
    pub tall: Discharge,
    pub weak: Discharge,
    /// Whether the sand flowed with inertia.
    pub flow: bool,
    /// The fraction of the sand left that ended each measured window.
    pub until: f64,
}

impl SiloSet {
    /// start + poured − drained = now at every readback of every discharge.
    pub fn books_exact(&self) -> bool {
        self.silos.iter().chain([&self.base, &self.tall, &self.weak]).all(|s| s.books_exact)
    }
}

/// Drains every silo of `plan`, ticking `progress` once a discharge.
pub fn discharges(on: Runner<'_>, plan: &SiloPlan, progress: &Progress) -> AppResult<SiloSet> {
    let steps = plan.max_steps;
    let mut silos = Vec::new();
    for &d in &plan.orifices {
        progress.note(&format!("silo D = {d}: discharging"));
        let w = silo_width(d);
        let run = discharge(on, d, w, silo_fill(w), 9.81, plan, steps)?;
        progress.tick(&format!("silo D = {d}: W {:.1} voxels/s", run.rate.unwrap_or(f64::NAN)));
        silos.push(run);
    }
    let d = plan.varied_orifice;
    let w = silo_width(d);
    progress.note(&format!("silo D = {d}, 3x the fill"));
    let tall = discharge(on, d, w, 3.0 * silo_fill(w), 9.81, plan, 3 * steps)?;
    progress.tick("silo, 3x the fill");
    progress.note(&format!("silo D = {d}, g / 4"));
    let weak = discharge(on, d, w, silo_fill(w), 9.81 / 4.0, plan, 3 * steps)?;
    progress.tick("silo, g / 4");
    let base = match silos.iter().find(|s| s.d == d) {
        Some(s) => s.clone(),
        None => {
            let run = discharge(on, d, w, silo_fill(w), 9.81, plan, steps)?;
            progress.tick(&format!("silo D = {d}"));
            run
        }
    };
    Ok(SiloSet { silos, base, tall, weak, flow: plan.flow, until: plan.until })
}

/// Arguments of `loam report silo`.
#[derive(Debug, clap::Args)]
pub struct SiloArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// With the sand model's flow with inertia (`--flow` of `loam simulate`).
    #[arg(long)]
    pub flow: bool,
    /// Orifice diameters in voxels, comma-separated, each from 2 to 64 (default: 4,6,8,10,12,16;
    /// with --quick 4,5,6).
    #[arg(long, value_delimiter = ',')]
    pub orifices: Option<Vec<f64>>,
    /// Where the silos run: the GPU, or the CPU reference (the same figures, bit for bit; without
    /// a GPU, sooner than a software adapter).
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
}

/// The orifices asked for, checked: at least one, each finite and from 2 to 64 voxels.
fn checked_orifices(orifices: &[f64]) -> AppResult<Vec<f64>> {
    if orifices.is_empty() {
        return Err(AppError::input("--orifices: give at least one diameter"));
    }
    if let Some(d) = orifices.iter().find(|d| !(2.0..=64.0).contains(*d)) {
        return Err(AppError::input(format!("--orifices: {d} is not a diameter from 2 to 64 voxels")));
    }
    Ok(orifices.to_vec())
}

/// Runs `loam report silo`: the fidelity report's silos alone (its full run takes hours; these
/// take minutes), written as silo.md and silo.csv.
pub fn run(silo_args: &SiloArgs) -> AppResult<()> {
    let args = &silo_args.common;
    check_out(&args.out)?;
    let mut plan = SiloPlan::new(args.quick);
    if let Some(o) = &silo_args.orifices {
        plan = plan.with_orifices(checked_orifices(o)?);
    }
    plan.flow = silo_args.flow;
    // The CPU reference needs no adapter.
    let gpu = match silo_args.backend {
        Backend::Gpu => Some(Gpu::open()?),
        Backend::Cpu => None,
    };
    let on = gpu.as_ref().map_or(Runner::Cpu, Runner::Gpu);
    let progress = Progress::new("report silo", plan.items());
    let set = discharges(on, &plan, &progress)?;
    progress.finish();
    let mut md = String::from("# Loam silo report: discharge against Beverloo (1961)\n\n");
    for line in header(gpu.as_ref(), None) {
        md.push_str(&format!("- {line}\n"));
    }
    let ds: Vec<String> = plan.orifices.iter().map(|d| d.to_string()).collect();
    md.push_str(&format!("- run: {}, D = {}{}\n", if args.quick { "quick" } else { "full" }, ds.join(", "), if plan.flow { ", with flow" } else { "" }));
    md += &super::rock_output::silo_section(&set);
    let csv = format!("experiment,parameter,value,measured,reference,steps\n{}", super::rock_output::silo_csv(&set));
    write_outputs(&args.out, &[("silo.md", md.into_bytes()), ("silo.csv", csv.into_bytes())])?;
    eprintln!("loam report silo: wrote {}", args.out.join("silo.md").display());
    if !set.books_exact() {
        return Err(AppError::run("a silo's books did not balance: start + poured − drained ≠ now (see silo.md)"));
    }
    Ok(())
}

/// W = C (D − k)^n with k ≥ 0 free: the k (to 0.01 voxel, below the smallest D) whose power-law
/// fit of W against D − k has the least squared error in logs. Returns (C, k, n, rms error in
/// log W).
pub fn beverloo_fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let d_min = points.iter().map(|p| p.0).fold(f64::MAX, f64::min);
    let mut best: Option<(f64, f64, f64, f64)> = None;
    let mut k = 0.0;
    while k < d_min - 0.5 {
        let shifted: Vec<(f64, f64)> = points.iter().map(|&(d, w)| (d - k, w)).collect();
        if let Some((c, n)) = loam_core::analysis::power_law_fit(&shifted) {
            let err = (shifted.iter().map(|&(x, w)| (w.ln() - (c * x.powf(n)).ln()).powi(2)).sum::<f64>() / shifted.len() as f64).sqrt();
            if best.is_none_or(|b| err < b.3) {
                best = Some((c, k, n, err));
            }
        }
        k += 0.01;
    }
    best
}

/// Rest and symmetry with rock.
#[derive(Clone, Debug)]
pub struct RestAndSymmetry {
    /// Sand dropped on a rock shelf in mid-air: voxels still moving, active bricks, after `shelf_steps`.
    pub shelf_moving: usize,
    pub shelf_active: usize,
    pub shelf_steps: u32,
    /// An hourglass symmetric under x ↔ −x, z ↔ −z and x ↔ z: voxels breaking each symmetry,
    /// at the end, after `hourglass_steps`; the voxels of sand that drained into the lower chamber.
    pub hourglass_broken: [usize; 3],
    pub hourglass_steps: u32,
    pub hourglass_drained: f64,
    pub mass_exact: bool,
}

/// A small hourglass: chambers of radius 7 joined by a neck of radius 1.5, symmetric about the
/// grid's centre column; the first level of its upper chamber's funnel.
pub fn hourglass() -> AppResult<(State, u32)> {
    let mut s = State::new([17, 40, 17])?;
    s.add_rock(&Shape::Box { min: [0.0; 3], max: [16.0, 39.0, 16.0] })?;
    let chamber = |y: f32, h: f32| Shape::Cylinder { centre: [8.0, y, 8.0], radius: 7.0, height: h, wall: 0.0 };
    let funnel = |y: f32, bottom: f32, top: f32| Shape::Hopper { centre: [8.0, y, 8.0], bottom_radius: bottom, top_radius: top, height: 4.0, wall: 0.0 };
    for open in [chamber(2.0, 14.0), funnel(16.0, 7.0, 1.5), funnel(20.0, 1.5, 7.0), chamber(24.0, 13.0)] {
        s.clear_rock(&open)?;
    }
    s.fill(&funnel(20.0, 1.5, 7.0), 1.0)?;
    s.fill(&chamber(24.0, 8.0), 1.0)?;
    Ok((s, 20))
}

/// Runs the shelf (on the GPU: it checks that the shelf's bricks sleep) and the hourglass (`on`)
/// in the sand model.
pub fn rest_and_symmetry(gpu: &Gpu, on: Runner<'_>) -> AppResult<RestAndSymmetry> {
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
    let mut shelf = State::new([24, 32, 24])?;
    shelf.add_rock(&Shape::Box { min: [0.0, 8.0, 0.0], max: [23.0, 9.0, 23.0] })?;
    shelf.fill(&Shape::Box { min: [8.0, 14.0, 8.0], max: [15.0, 17.0, 15.0] }, 1.0)?;
    let shelf_steps = 420;
    let mut world = World::new(device, queue, gpu.pipelines.clone(), &shelf, SimParams::default())?;
    world.step(device, queue, shelf_steps);
    let end = world.read_state(device, queue)?;
    world.step(device, queue, 2);
    let shelf_active = world.active_bricks(device, queue)?.len();
    let shelf_moving = (0..end.len()).filter(|&i| end.mass[i] != 0 && end.velocity[i] != [0; 4]).count();
    let (glass, neck) = hourglass()?;
    let hourglass_steps = 300;
    let mut world = on.world(&glass, silo_params(9.81))?;
    world.step(hourglass_steps);
    let drained_state = world.state()?;
    let below: u64 = (0..drained_state.len()).filter(|&i| drained_state.position(i)[1] < neck - 2).map(|i| drained_state.mass[i] as u64).sum();
    Ok(RestAndSymmetry {
        shelf_moving,
        shelf_active,
        shelf_steps,
        hourglass_broken: loam_core::analysis::mirror_asymmetry(&drained_state),
        hourglass_steps,
        hourglass_drained: below as f64 / loam_core::units::MASS_ONE as f64,
        mass_exact: end.total_mass() == shelf.total_mass() && drained_state.total_mass() == glass.total_mass(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_beverloo_fit_finds_a_known_law() {
        let pts: Vec<(f64, f64)> = [4.0, 6.0, 8.0, 12.0, 16.0].iter().map(|&d: &f64| (d, 0.6 * (d - 1.4).powf(2.5))).collect();
        let (c, k, n, err) = beverloo_fit(&pts).unwrap();
        assert!((k - 1.4).abs() < 0.02 && (n - 2.5).abs() < 0.02 && (c - 0.6).abs() < 0.02 && err < 1e-2, "{c} {k} {n} {err}");
        assert!(beverloo_fit(&pts[..2]).is_none());
    }

    #[test]
    fn orifices_from_the_command_line_are_checked_and_keep_a_varied_one() {
        assert!(checked_orifices(&[]).is_err());
        for bad in [1.0, 65.0, f64::NAN, f64::INFINITY, -4.0] {
            assert!(checked_orifices(&[4.0, bad]).is_err(), "{bad}");
        }
        assert_eq!(checked_orifices(&[2.0, 64.0]).unwrap(), vec![2.0, 64.0]);
        let full = SiloPlan::new(false);
        assert_eq!(full.items(), 6 + 2);
        let kept = full.clone().with_orifices(vec![8.0, 16.0]);
        assert_eq!((kept.varied_orifice, kept.items()), (8.0, 2 + 2));
        // Without the plan's varied orifice among them, the first is varied: no extra discharge.
        let first = full.with_orifices(vec![6.0, 12.0]);
        assert_eq!((first.varied_orifice, first.items()), (6.0, 2 + 2));
    }

    #[test]
    fn the_hourglass_and_the_silo_are_symmetric() {
        let (glass, _) = hourglass().unwrap();
        assert_eq!(loam_core::analysis::mirror_asymmetry(&glass), [0; 3]);
        assert!(glass.total_mass() > 0 && glass.solid().count() > 0);
        let (silo, exchange, floor) = silo(6.0, 15.0, 22.5).unwrap();
        assert_eq!(loam_core::analysis::mirror_asymmetry(&silo), [0; 3]);
        assert!(exchange.strokes(silo.size(), silo.solid(), &SimParams::default()).is_ok());
        // The orifice: open voxels of the floor plate, about π (D/2)².
        let c = silo.size()[0] / 2;
        let open = (0..silo.size()[0]).flat_map(|x| (0..silo.size()[2]).map(move |z| [x, CATCH, z])).filter(|&p| !silo.solid().contains(silo.index(p))).count();
        assert!((20..=36).contains(&open), "orifice of {open} voxels");
        assert!(!silo.solid().contains(silo.index([c, CATCH, c])) && silo.mass[silo.index([c, floor, c])] > 0);
    }
}
