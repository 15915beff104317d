//! `loam report accuracy`: error against time per step for a fixed set of scenes over dt, K,
//! overflow passes, heuristics (and sequences of them) and grid resolution, with the Pareto
//! front of each scene and a recommendation.
//!
//! Scenes live in a 16 m cube; a grid of N voxels per edge has voxels of 16/N m, and gravity
//! (9.81 m/s²) and wind are converted to voxels/s² per grid, so every resolution simulates the
//! same physical scene for the same physical time.

mod heights;
pub mod physics;
mod scenes;
mod summary;
mod sweep;

use loam_core::{Heuristic, SimParams};

use super::plot::{render, Panel, Point};
use super::{check_out, header, write_outputs, CommonArgs, Progress};
use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

pub use heights::{column_heights, resample, rms};
pub use scenes::SceneKind;
pub use summary::{csv, markdown};
pub use sweep::{aggregate, measure, scene_front, Run};

/// Edge of the scene cube in metres.
pub const DOMAIN: f32 = 16.0;
/// Gravity in m/s².
pub const GRAVITY: f32 = 9.81;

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
            model: loam_core::Model::Seed,
            repose: loam_core::params::DEFAULT_REPOSE,
            flow: false,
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

/// Runs `loam report accuracy`.
pub fn run(args: &CommonArgs) -> AppResult<()> {
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let plan = Plan::new(args.quick);
    let progress = Progress::new("report accuracy", SceneKind::ALL.len() * plan.configs.len() + if args.quick { 4 } else { 10 });
    let (runs, clock) = measure(&gpu, &plan, &progress)?;
    let against_physics = physics::measure(&gpu, args.quick, &progress)?;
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
            curves: Vec::new(),
        });
    }
    let png = render(&panels, 2, 640, 420, "loam accuracy: error against ms per step, log axes; colour: the parameter varied from base; ringed and joined: pareto front; zero error sits on the bottom axis")
        .map_err(AppError::Plot)?;
    let csv = csv(&runs, &fronts, clock.source().short(), &adapter);
    let mut md = markdown(&head, &plan, args.quick, &runs, elapsed);
    md.push_str(&physics::markdown(&against_physics));
    let physics_png = render(&physics::panels(&against_physics), 2, 640, 420, "loam accuracy against physics: error against ms per step, log axes; ringed and joined: pareto front")
        .map_err(AppError::Plot)?;
    write_outputs(
        &args.out,
        &[
            ("accuracy.csv", csv.into_bytes()),
            ("accuracy.png", png),
            ("accuracy.md", md.into_bytes()),
            ("accuracy_physics.csv", physics::csv(&against_physics).into_bytes()),
            ("accuracy_physics.png", physics_png),
        ],
    )?;
    eprintln!("loam report accuracy: wrote accuracy.md, accuracy.csv, accuracy.png and accuracy_physics.csv/.png to {}", args.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
