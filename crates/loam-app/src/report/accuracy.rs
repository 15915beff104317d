//! `loam report accuracy`: error against time per step for a fixed set of scenes over dt, K,
//! overflow passes, heuristics (and sequences of them) and grid resolution, with the Pareto
//! front of each scene and a recommendation.
//!
//! Scenes live in a 16 m cube; a grid of N voxels per edge has voxels of 16/N m, and gravity
//! (9.81 m/s²) and wind are converted to voxels/s² per grid, so every resolution simulates the
//! same physical scene for the same physical time.

use loam_core::{Heuristic, SimParams, State, World};

use super::plot::{pareto, render, Panel, Point};
use super::{check_out, csv_field, header, write_outputs, CommonArgs, Progress, StepClock};
use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

/// Edge of the scene cube in metres.
pub const DOMAIN: f32 = 16.0;
/// Gravity in m/s².
pub const GRAVITY: f32 = 9.81;

/// The scenes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// A 0.6-density sphere falling freely: centre of mass against the discrete ballistic path.
    FreeFall,
    /// A 0.9-density column collapsing on the floor.
    Column,
    /// A 0.9-density cone on the floor under a sideways wind.
    WindPile,
    /// A 0.9-density sphere dropped on a 1.0-density floor.
    Drop,
}

impl SceneKind {
    /// All scenes.
    pub const ALL: [SceneKind; 4] = [Self::FreeFall, Self::Column, Self::WindPile, Self::Drop];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::FreeFall => "free_fall",
            Self::Column => "column",
            Self::WindPile => "wind_pile",
            Self::Drop => "drop",
        }
    }

    /// What it is and how its error is measured.
    pub fn describe(self) -> &'static str {
        match self {
            Self::FreeFall => {
                "sphere r = 3 m, density 0.6, centre at (8, 11, 8) m, falling freely; error: RMS over all steps of the \
                 centre of mass's height minus the analytic discrete ballistic path y_n = y_0 - g dt² n(n-1)/2 (m)"
            }
            Self::Column => {
                "column 4 × 10 × 4 m (x, y, z) of density 0.9 standing on the floor at the centre; error: RMS \
                 difference of the final surface height per column to the reference run (m)"
            }
            Self::WindPile => {
                "cone of radius 6 m and height 5 m, density 0.9, on the floor, wind 15 m/s² along +x; error: RMS \
                 difference of final column heights to the reference run (m)"
            }
            Self::Drop => {
                "floor 2 m deep (density 1.0) and a sphere r = 3 m (density 0.9) centred 5.5 m up, 0.5 m above the \
                 floor, so it lands after about 0.3 s; error: RMS difference of the final surface height per column to \
                 the reference run (m)"
            }
        }
    }

    /// The initial state on an N³ grid, and the wind in m/s². Shapes are rasterised with 4×4×4
    /// samples per voxel (density × covered fraction), so every resolution holds nearly the same
    /// soil in nearly the same place.
    pub fn build(self, n: u32) -> AppResult<(State, [f32; 3])> {
        let sphere = |c: [f32; 3], r: f32| move |p: [f32; 3]| (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f32>() <= r * r;
        let boxed = |lo: [f32; 3], hi: [f32; 3]| move |p: [f32; 3]| (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]);
        let (density, wind) = match self {
            Self::FreeFall => (raster(n, |p| if sphere([8.0, 11.0, 8.0], 3.0)(p) { 0.6 } else { 0.0 }), [0.0; 3]),
            Self::Column => (raster(n, |p| if boxed([6.0, 0.0, 6.0], [10.0, 10.0, 10.0])(p) { 0.9 } else { 0.0 }), [0.0; 3]),
            Self::WindPile => (
                raster(n, |p| {
                    let r = ((p[0] - 8.0).powi(2) + (p[2] - 8.0).powi(2)).sqrt();
                    if p[1] <= 5.0 * (1.0 - r / 6.0) {
                        0.9
                    } else {
                        0.0
                    }
                }),
                [15.0, 0.0, 0.0],
            ),
            Self::Drop => (
                raster(n, |p| {
                    if boxed([0.0, 0.0, 0.0], [16.0, 2.0, 16.0])(p) {
                        1.0
                    } else if sphere([8.0, 5.5, 8.0], 3.0)(p) {
                        0.9
                    } else {
                        0.0
                    }
                }),
                [0.0; 3],
            ),
        };
        Ok((State::from_densities([n; 3], &density)?, wind))
    }
}

/// Densities of an N³ grid over the domain from a density at a point (metres), averaged over
/// 4×4×4 samples per voxel.
pub fn raster(n: u32, f: impl Fn([f32; 3]) -> f32) -> Vec<f32> {
    const S: u32 = 4;
    let h = DOMAIN / n as f32;
    let mut out = Vec::with_capacity((n * n * n) as usize);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let mut acc = 0.0;
                for sz in 0..S {
                    for sy in 0..S {
                        for sx in 0..S {
                            let at = |i: u32, si: u32| (i as f32 + (si as f32 + 0.5) / S as f32) * h;
                            acc += f([at(x, sx), at(y, sy), at(z, sz)]);
                        }
                    }
                }
                out.push(acc / (S * S * S) as f32);
            }
        }
    }
    out
}

/// One configuration of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Which parameter this row varies (`base`, `dt`, `K`, `K at dt=1/8`, `passes`, `heuristic`, `grid`, `reference`).
    pub group: &'static str,
    /// Time step, s.
    pub dt: f32,
    /// Neighbourhood.
    pub k: u32,
    /// Overflow passes.
    pub passes: u32,
    /// Heuristic sequence, e.g. "1" or "2,1,2,1".
    pub heuristic: String,
    /// Grid edge.
    pub grid: u32,
}

impl Config {
    /// A label such as `dt=1/60 K=1 p=4 h=1 N=16`.
    pub fn label(&self) -> String {
        let inv = 1.0 / self.dt as f64;
        let dt = if (inv - inv.round()).abs() < 1e-3 { format!("1/{}", inv.round()) } else { format!("{}", self.dt) };
        format!("dt={dt} K={} p={} h={} N={}", self.k, self.passes, self.heuristic, self.grid)
    }

    /// The value this configuration varies, for the plot: `dt=1/30`, `K=2`, `p=8`, `h=2,1`,
    /// `N=12`, or its group (`base`, `reference`).
    pub fn tag(&self) -> String {
        let label = self.label();
        let key = match self.group {
            "dt" => "dt=",
            "K" | "K at dt=1/8" => "K=",
            "passes" => "p=",
            "heuristic" => "h=",
            "grid" => "N=",
            _ => return self.group.to_string(),
        };
        label.split(' ').find(|t| t.starts_with(key)).unwrap_or(self.group).to_string()
    }

    /// Simulation parameters for this configuration (gravity and wind in voxels/s²).
    pub fn params(&self, wind_m: [f32; 3]) -> AppResult<SimParams> {
        let per_m = self.grid as f32 / DOMAIN;
        let p = SimParams {
            dt: self.dt,
            gravity: GRAVITY * per_m,
            k: loam_core::Reach::new(self.k).expect("the accuracy grid uses K = 1..=3"),
            heuristics: Heuristic::parse_sequence(&self.heuristic)?,
            passes: self.passes,
            wind: wind_m.map(|w| w * per_m),
        };
        p.validate()?;
        Ok(p)
    }
}

/// The sweep: base grid, grids, simulated time.
pub struct Plan {
    /// Simulated seconds per run.
    pub duration: f32,
    /// The configurations (the reference last).
    pub configs: Vec<Config>,
}

impl Plan {
    /// The full or `--quick` sweep. Quick: a 16³ base grid (the finest), grids 12 and 16, 0.5 s
    /// simulated; full: a 24³ base grid, grids 16, 24 and 32 (the finest), 1.0 s simulated.
    pub fn new(quick: bool) -> Self {
        let (base_n, grids, duration) = if quick { (16, vec![12], 0.5) } else { (24, vec![16, 32], 1.0) };
        let base = Config { group: "base", dt: 1.0 / 60.0, k: 1, passes: 4, heuristic: "1".into(), grid: base_n };
        let mut c = vec![base.clone()];
        for dt in [1.0 / 30.0, 1.0 / 120.0] {
            c.push(Config { group: "dt", dt, ..base.clone() });
        }
        for k in [2, 3] {
            c.push(Config { group: "K", k, ..base.clone() });
        }
        for k in [1, 2, 3] {
            c.push(Config { group: "K at dt=1/8", k, dt: 0.125, ..base.clone() });
        }
        for passes in [1, 8, 17] {
            c.push(Config { group: "passes", passes, ..base.clone() });
        }
        for h in ["2", "3", "4", "2,1,2,1", "4,1"] {
            c.push(Config { group: "heuristic", heuristic: h.into(), ..base.clone() });
        }
        for &grid in &grids {
            c.push(Config { group: "grid", grid, ..base.clone() });
        }
        let finest = grids.iter().copied().chain([base_n]).max().unwrap_or(base_n);
        c.push(Config { group: "reference", dt: 1.0 / 120.0, k: 3, passes: 17, heuristic: "2".into(), grid: finest });
        Plan { duration, configs: c }
    }

    /// Simulated seconds of `scene`: free fall runs 1 s in both modes (long enough for the
    /// speed limit K/dt to bite at dt = 1/8), the others the plan's duration.
    pub fn duration_for(&self, scene: SceneKind) -> f32 {
        if scene == SceneKind::FreeFall {
            1.0
        } else {
            self.duration
        }
    }

    /// The reference configuration.
    pub fn reference(&self) -> &Config {
        self.configs.last().expect("the plan has a reference")
    }

    /// The coarsest grid, on which height fields are compared.
    pub fn common_grid(&self) -> u32 {
        self.configs.iter().map(|c| c.grid).min().unwrap_or(16)
    }
}

/// Result of one run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Scene.
    pub scene: SceneKind,
    /// Configuration.
    pub config: Config,
    /// Steps run.
    pub steps: u32,
    /// Fastest ms per step of the run (other work on a shared machine only adds time).
    pub ms: f64,
    /// Final column heights (m), N×N, x fastest.
    pub heights: Vec<f64>,
    /// Free fall only: RMS deviation from the discrete ballistic path (m).
    pub ballistic_error: Option<f64>,
    /// Final minus initial mass, in units (must be 0).
    pub mass_error: i64,
    /// The error of the report (set after the reference is known).
    pub error: f64,
}

/// Surface height of each column in metres: where the density, read from the top down, first
/// reaches 0.5 (the marching-cubes iso value), interpolated linearly between voxel centres;
/// 0 for a column without soil at or above 0.5. N×N, x fastest.
pub fn column_heights(s: &State) -> Vec<f64> {
    let [nx, ny, nz] = s.size();
    let h = DOMAIN as f64 / ny as f64;
    let d = s.densities();
    let mut out = vec![0.0; (nx * nz) as usize];
    for z in 0..nz {
        for x in 0..nx {
            let at = |y: u32| d[s.index([x, y, z])] as f64;
            if let Some(y) = (0..ny).rev().find(|&y| at(y) >= 0.5) {
                let above = if y + 1 < ny { at(y + 1) } else { 0.0 };
                let dy = at(y);
                // Crossing between centre y (density dy >= 0.5) and centre y + 1 (above < 0.5).
                let t = if dy > above { ((dy - 0.5) / (dy - above)).clamp(0.0, 1.0) } else { 0.0 };
                out[(x + nx * z) as usize] = (y as f64 + 0.5 + t) * h;
            }
        }
    }
    out
}

/// Area-weighted resampling of an n×n field over the domain to m×m (exact interval overlaps),
/// which keeps the mean (the soil volume).
pub fn resample(field: &[f64], n: u32, m: u32) -> Vec<f64> {
    // weights[j][i]: overlap of fine cell i with coarse cell j, over the coarse cell's width.
    let w: Vec<Vec<(usize, f64)>> = (0..m)
        .map(|j| {
            let (a, b) = (j as f64 / m as f64, (j + 1) as f64 / m as f64);
            (0..n)
                .filter_map(|i| {
                    let (c, d) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    let o = (b.min(d) - a.max(c)).max(0.0);
                    (o > 0.0).then_some((i as usize, o * m as f64))
                })
                .collect()
        })
        .collect();
    let mut out = vec![0.0; (m * m) as usize];
    for jz in 0..m as usize {
        for jx in 0..m as usize {
            let mut acc = 0.0;
            for &(iz, wz) in &w[jz] {
                for &(ix, wx) in &w[jx] {
                    acc += wx * wz * field[ix + n as usize * iz];
                }
            }
            out[jx + m as usize * jz] = acc;
        }
    }
    out
}

/// RMS difference of two m×m fields.
pub fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt()
}

/// Runs one scene with one configuration for `duration` simulated seconds.
/// Long runs show their step count on the progress line every few seconds.
pub fn run_one(gpu: &Gpu, clock: &mut StepClock, scene: SceneKind, config: &Config, duration: f32, progress: &Progress) -> AppResult<Run> {
    let (state, wind) = scene.build(config.grid)?;
    let params = config.params(wind)?;
    let steps = (duration / config.dt).round().max(1.0) as u32;
    let mut world = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params.clone())?;
    let h = DOMAIN as f64 / config.grid as f64;
    let y0 = state.centre_of_mass().map(|c| c[1]).unwrap_or(0.0);
    let mut times = Vec::with_capacity(steps as usize);
    let mut sq = 0.0;
    let mut shown = std::time::Instant::now();
    for n in 1..=steps {
        times.push(clock.step(gpu, &mut world)?);
        if shown.elapsed().as_secs_f64() > 3.0 {
            progress.note(&format!("{} {}: step {n}/{steps}", scene.name(), config.label()));
            shown = std::time::Instant::now();
        }
        if scene == SceneKind::FreeFall {
            let s = world.read_state(&gpu.ctx.device, &gpu.ctx.queue)?;
            let (g, dt) = (params.gravity as f64, params.dt as f64);
            let analytic = y0 - g * dt * dt * n as f64 * (n as f64 - 1.0) / 2.0;
            let com = s.centre_of_mass().map(|c| c[1]).unwrap_or(f64::NAN);
            sq += ((com - analytic) * h).powi(2);
        }
    }
    let fastest = times.iter().copied().fold(f64::INFINITY, f64::min);
    let last = world.read_state(&gpu.ctx.device, &gpu.ctx.queue)?;
    let mass_error = last.total_mass() as i64 - state.total_mass() as i64;
    Ok(Run {
        scene,
        config: config.clone(),
        steps,
        ms: fastest,
        heights: column_heights(&last),
        ballistic_error: (scene == SceneKind::FreeFall).then(|| (sq / steps as f64).sqrt()),
        mass_error,
        error: f64::NAN,
    })
}

/// Runs the whole sweep and fills in each run's error.
pub fn measure(gpu: &Gpu, plan: &Plan, progress: &Progress) -> AppResult<(Vec<Run>, StepClock)> {
    let mut clock = StepClock::new(gpu);
    let mut runs = Vec::new();
    let m = plan.common_grid();
    for scene in SceneKind::ALL {
        let mut scene_runs = Vec::new();
        // The reference first, so a progress line can show each run's error as it goes.
        let reference = run_one(gpu, &mut clock, scene, plan.reference(), plan.duration_for(scene), progress)?;
        let ref_heights = resample(&reference.heights, reference.config.grid, m);
        progress.tick(&format!("{} reference: {:.2} ms/step", scene.name(), reference.ms));
        for config in &plan.configs[..plan.configs.len() - 1] {
            let mut r = run_one(gpu, &mut clock, scene, config, plan.duration_for(scene), progress)?;
            r.error = r.ballistic_error.unwrap_or_else(|| rms(&resample(&r.heights, config.grid, m), &ref_heights));
            progress.tick(&format!("{} {}: error {:.4} m, {:.2} ms/step", scene.name(), config.label(), r.error, r.ms));
            scene_runs.push(r);
        }
        let mut reference = reference;
        reference.error = reference.ballistic_error.unwrap_or(0.0);
        scene_runs.push(reference);
        runs.extend(scene_runs);
    }
    let bad: Vec<String> = runs.iter().filter(|r| r.mass_error != 0).map(|r| format!("{} {} ({:+} units)", r.scene.name(), r.config.label(), r.mass_error)).collect();
    if !bad.is_empty() {
        return Err(AppError::run(format!("mass was not conserved exactly: {}", bad.join("; "))));
    }
    Ok((runs, clock))
}

/// Runs of `scene` that take part in its Pareto front (height-field scenes exclude the
/// reference, whose error is zero by definition), with their front flags.
pub fn scene_front(runs: &[Run], scene: SceneKind) -> Vec<(&Run, bool)> {
    let rs: Vec<&Run> = runs.iter().filter(|r| r.scene == scene && (r.config.group != "reference" || scene == SceneKind::FreeFall)).collect();
    let pts: Vec<(f64, f64)> = rs.iter().map(|r| (r.ms, r.error)).collect();
    rs.into_iter().zip(pareto(&pts)).collect()
}

/// Errors below this (0.1 mm) count as this in ratios: a floor that keeps an exact match with
/// the reference from dividing by zero.
pub const ERROR_FLOOR: f64 = 1e-4;

/// Per configuration (the reference excluded), over the three height-field scenes (free fall
/// is measured against the scheme's own discrete path, not a converged run, so it stays out of
/// the aggregate): (config, geometric-mean ms per step,
/// geometric-mean ms per simulated second, geometric mean over the scenes of the error relative
/// to the base configuration's, each error held to at least [`ERROR_FLOOR`]).
pub fn aggregate(runs: &[Run], plan: &Plan) -> Vec<(Config, f64, f64, f64)> {
    let base = &plan.configs[0];
    plan.configs[..plan.configs.len() - 1]
        .iter()
        .map(|c| {
            let (mut lt, mut ls, mut le, mut n) = (0.0, 0.0, 0.0, 0.0);
            for scene in SceneKind::ALL.into_iter().filter(|s| *s != SceneKind::FreeFall) {
                let find = |cfg: &Config| runs.iter().find(|r| r.scene == scene && r.config == *cfg);
                if let (Some(r), Some(b)) = (find(c), find(base)) {
                    lt += r.ms.max(1e-9).ln();
                    ls += (r.ms / r.config.dt as f64).max(1e-9).ln();
                    le += (r.error.max(ERROR_FLOOR) / b.error.max(ERROR_FLOOR)).ln();
                    n += 1.0;
                }
            }
            (c.clone(), (lt / n).exp(), (ls / n).exp(), (le / n).exp())
        })
        .collect()
}

/// CSV: one row per scene × configuration.
pub fn csv(runs: &[Run], fronts: &[(SceneKind, Vec<String>)], source: &str, adapter: &str) -> String {
    let mut s = String::from(
        "scene,group,config,dt,k,passes,heuristic,grid,steps,ms_per_step,ms_per_sim_second,error_m,error_metric,mass_error_units,pareto,time_source,adapter,build\n",
    );
    for r in runs {
        let on_front = fronts.iter().any(|(sc, labels)| *sc == r.scene && labels.contains(&r.config.label()));
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:.4},{:.2},{:.6},{},{},{},{},{},{}\n",
            r.scene.name(),
            csv_field(r.config.group),
            csv_field(&r.config.label()),
            r.config.dt,
            r.config.k,
            r.config.passes,
            csv_field(&r.config.heuristic),
            r.config.grid,
            r.steps,
            r.ms,
            r.ms / r.config.dt as f64,
            r.error,
            if r.scene == SceneKind::FreeFall { "ballistic_rms" } else if r.config.group == "reference" { "reference" } else { "height_rms_vs_reference" },
            r.mass_error,
            on_front,
            source,
            csv_field(adapter),
            super::build_profile()
        ));
    }
    s
}

/// Runs `loam report accuracy`.
pub fn run(args: &CommonArgs) -> AppResult<()> {
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let plan = Plan::new(args.quick);
    let progress = Progress::new("report accuracy", SceneKind::ALL.len() * plan.configs.len());
    let (runs, clock) = measure(&gpu, &plan, &progress)?;
    progress.finish();
    let elapsed = progress.elapsed();
    let adapter = gpu.ctx.adapter_line();
    let head = header(Some(&gpu), Some(clock.source()));

    let mut fronts = Vec::new();
    let mut panels = Vec::new();
    for scene in SceneKind::ALL {
        let f = scene_front(&runs, scene);
        fronts.push((scene, f.iter().filter(|(_, on)| *on).map(|(r, _)| r.config.label()).collect::<Vec<_>>()));
        panels.push(Panel {
            title: scene.name().replace('_', " "),
            x_label: "ms per step".into(),
            y_label: if scene == SceneKind::FreeFall { "com error vs ballistic (m)".into() } else { "height rms vs reference (m)".into() },
            points: f.iter().map(|(r, on)| Point { x: r.ms, y: r.error, front: *on, series: r.config.group.to_string(), tag: r.config.tag() }).collect(),
        });
    }
    let png = render(&panels, 2, 640, 420, "loam accuracy: error against ms per step, log axes; colour: the parameter varied from base; ringed and joined: pareto front; zero error sits on the bottom axis")
        .map_err(AppError::Plot)?;
    let csv = csv(&runs, &fronts, clock.source().short(), &adapter);
    let md = markdown(&head, &plan, args.quick, &runs, elapsed);
    write_outputs(&args.out, &[("accuracy.csv", csv.into_bytes()), ("accuracy.png", png), ("accuracy.md", md.into_bytes())])?;
    eprintln!("loam report accuracy: wrote accuracy.md, accuracy.csv and accuracy.png to {}", args.out.display());
    Ok(())
}

/// The summary.
pub fn markdown(head: &[String], plan: &Plan, quick: bool, runs: &[Run], seconds: f64) -> String {
    let r = plan.reference();
    let base = &plan.configs[0];
    let mut s = String::from("# Loam accuracy report: error against time per step\n\n");
    for h in head {
        s.push_str(&format!("- {h}\n"));
    }
    s.push_str(&format!(
        "- mode: {} — base grid {}³, grids {}, {} s simulated per run (free fall: 1 s); the sweep took {:.0} s\n\n",
        if quick { "--quick" } else { "full" },
        base.grid,
        {
            let mut g: Vec<u32> = plan.configs.iter().map(|c| c.grid).collect();
            g.sort();
            g.dedup();
            g.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ")
        },
        plan.duration,
        seconds
    ));
    s.push_str(&format!(
        "Scenes sit in a {DOMAIN} m cube; a grid of N voxels per edge has voxels of {DOMAIN}/N m, with gravity {GRAVITY} m/s² \
         and the wind converted per grid. The base configuration is `{}`; each other row changes one thing \
         (dt, K, K at dt = 1/8 s where the speed limit K/dt can matter, passes, heuristic or heuristic sequence, grid).\n\n",
        base.label()
    ));
    s.push_str(&format!(
        "**Reference** (the converged run for the height-field scenes): `{}` — the smallest dt, largest K and most passes \
         of the sweep on its finest grid, with heuristic 2 (the isotropic spread; the heuristics do not converge to one \
         another, so the heuristic rows measure the distance to this choice). Height fields (the surface height of each \
         column where the density crosses 0.5, in m) are resampled by exact area overlap to the coarsest grid ({}²) before the RMS difference. Free \
         fall is measured against the analytic discrete ballistic path instead. **Mass**: every run's final mass equals \
         its initial mass to the unit (checked; the report fails otherwise).\n\n",
        r.label(),
        plan.common_grid()
    ));
    s.push_str("| scene | what and error metric |\n|---|---|\n");
    for sc in SceneKind::ALL {
        s.push_str(&format!("| {} | {} |\n", sc.name(), sc.describe()));
    }
    s.push_str("\n![error against ms per step](accuracy.png)\n\n## Pareto fronts (per scene; time per step ascending)\n\n");
    for sc in SceneKind::ALL {
        let mut f: Vec<&Run> = scene_front(runs, sc).into_iter().filter(|(_, on)| *on).map(|(r, _)| r).collect();
        f.sort_by(|a, b| a.ms.total_cmp(&b.ms));
        s.push_str(&format!("**{}**: ", sc.name()));
        s.push_str(&f.iter().map(|r| format!("`{}` ({:.3} ms, {:.4} m)", r.config.label(), r.ms, r.error)).collect::<Vec<_>>().join(" → "));
        s.push_str("\n\n");
    }
    let agg = aggregate(runs, plan);
    // The recommendation weighs cost per simulated second (ms per step / dt): what a real-time
    // host pays, since a smaller dt needs more steps per frame.
    let pts: Vec<(f64, f64)> = agg.iter().map(|a| (a.2, a.3)).collect();
    let front = pareto(&pts);
    s.push_str(
        "## The height-field scenes together\n\nPer configuration: geometric mean over the three height-field scenes (column, \
         wind pile, drop; free fall measures the scheme against its own discrete path, so it is left to its own front \
         above) of ms per step and of ms per \
         simulated second (ms per step / dt, the real-time cost), and the geometric mean over the scenes of the error \
         relative to the base configuration's (1.0 = as accurate as the base; lower is better; errors under 0.1 mm \
         count as 0.1 mm). The front here is taken on ms per \
         simulated second against relative error.\n\n\
         | configuration | varies | ms per step | ms per simulated s | relative error | on the front |\n|---|---|---|---|---|---|\n",
    );
    let mut order: Vec<usize> = (0..agg.len()).collect();
    order.sort_by(|&a, &b| agg[a].2.total_cmp(&agg[b].2));
    for &i in &order {
        let (c, t, ts, e) = &agg[i];
        s.push_str(&format!("| `{}` | {} | {:.3} | {:.1} | {:.3} | {} |\n", c.label(), c.group, t, ts, e, if front[i] { "yes" } else { "" }));
    }
    // Recommendations on that front: the most accurate, the cheapest that is at least as
    // accurate as the base configuration, and the cheapest of all.
    let on: Vec<usize> = (0..agg.len()).filter(|&i| front[i] && agg[i].3.is_finite()).collect();
    let best = on.iter().copied().min_by(|&a, &b| agg[a].3.total_cmp(&agg[b].3));
    let knee = on
        .iter()
        .copied()
        .filter(|&i| agg[i].3 <= 1.0 + 1e-9)
        .min_by(|&a, &b| agg[a].2.total_cmp(&agg[b].2))
        .or(best);
    let fastest = on.iter().copied().min_by(|&a, &b| agg[a].2.total_cmp(&agg[b].2));
    s.push_str("\n## Recommendation\n\n");
    if let (Some(b), Some(k), Some(f)) = (best, knee, fastest) {
        let line = |what: &str, i: usize| {
            format!(
                "- **{what}**: `{}` — {:.3} ms per step, {:.1} ms per simulated second, relative error {:.3}.\n",
                agg[i].0.label(),
                agg[i].1,
                agg[i].2,
                agg[i].3
            )
        };
        s.push_str(&line("Recommended (the cheapest on the front that is at least as accurate as the base)", k));
        s.push_str(&line("Most accurate on the front", b));
        s.push_str(&line("Cheapest on the front", f));
        s.push('\n');
    }
    s.push_str(
        "Reading notes: a run's time per step is its fastest step (other work on a shared machine only adds time). The plot's time axis is time per step and each scene's front above is taken on it; a smaller dt \
         costs the same per step but needs more steps per simulated second (column `ms_per_sim_second` of \
         accuracy.csv), which is why the recommendation uses the cost per simulated second. On a software adapter \
         the times move with whatever else shares the CPU (up to about 2× between runs on a busy machine; the fastest \
         step damps it, ratios within one run hold better); the errors are exact and reproducible. K only changes the result once \
         speeds approach K/dt voxels per second (the `K at dt=1/8` rows); below that it costs time for nothing. These \
         numbers are from one adapter and one build; the ranking of errors does not depend on the adapter (the \
         simulation is bit-identical everywhere), the times do.\n",
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_keeps_the_mean_and_is_identity_at_equal_size() {
        let f: Vec<f64> = (0..24 * 24).map(|i| (i % 7) as f64 + 0.25 * (i / 24) as f64).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        for m in [12, 16, 24] {
            let r = resample(&f, 24, m);
            assert!((mean(&r) - mean(&f)).abs() < 1e-9, "m = {m}");
        }
        assert!(rms(&resample(&f, 24, 24), &f) < 1e-12);
    }

    #[test]
    fn scenes_hold_the_same_soil_at_every_resolution() {
        for scene in SceneKind::ALL {
            let vol = |n: u32| {
                let (s, _) = scene.build(n).unwrap();
                s.total_mass() as f64 / loam_core::units::MASS_ONE as f64 * (DOMAIN as f64 / n as f64).powi(3)
            };
            let (a, b, c) = (vol(12), vol(16), vol(48));
            assert!(a > 0.0 && (a - c).abs() / c < 0.03 && (b - c).abs() / c < 0.03, "{scene:?}: {a}, {b} vs {c} m³");
        }
    }

    #[test]
    fn surface_height_interpolates_the_half_density_crossing() {
        let mut st = State::new([1, 16, 1]).unwrap();
        for y in 0..4 {
            st.mass[y] = loam_core::units::MASS_ONE;
        }
        // Full up to centre 3, empty at 4: the 0.5 crossing is half-way, at y = 3.5 (+ 0.5 to the
        // voxel's lower face) -> 4.0 voxels = 4 m on a 16 m column of 16 voxels.
        assert!((column_heights(&st)[0] - 4.0).abs() < 1e-9);
        assert_eq!(column_heights(&State::new([2, 16, 2]).unwrap()), vec![0.0; 4]);
    }

    #[test]
    fn plan_ends_with_the_reference_on_the_finest_grid() {
        for quick in [true, false] {
            let p = Plan::new(quick);
            let r = p.reference();
            assert_eq!(r.group, "reference");
            assert!(p.configs.iter().all(|c| c.grid <= r.grid && c.dt >= r.dt && c.k <= r.k && c.passes <= r.passes));
            assert_eq!(p.configs.iter().filter(|c| c.group == "base").count(), 1);
        }
    }
}
