//! Running the sweep: one run per scene × configuration, each run's error, the Pareto front
//! of each scene and the aggregate over the height-field scenes.

use loam_core::World;

use super::super::plot::pareto;
use super::super::{Progress, StepClock};
use super::{column_heights, resample, rms, Config, Plan, SceneKind, DOMAIN};
use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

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
