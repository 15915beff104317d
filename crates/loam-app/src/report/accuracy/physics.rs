//! The accuracy report against physics rather than against a finer run: for each configuration
//! (dt, K, passes, heuristic, model), the angle-of-repose error of a collapsed column (a = 1)
//! and the runout error of a tall one (a = 4) against Lube et al. (2004), with the time per step
//! they took, the Pareto front of each and a recommendation.

use loam_core::{Heuristic, Model, Reach, SimParams};

use super::super::fidelity::lube_runout;
use super::super::fidelity::runs::collapse;
use super::super::plot::{pareto, Panel, Point};
use super::super::Progress;
use crate::error::AppResult;
use crate::sim::{Gpu, Runner};

/// The angle the sweep asks for.
const REPOSE: f32 = 33.0;
/// The aspect ratio of the runout column.
const TALL: f64 = 4.0;

/// One configuration and what it measured.
#[derive(Clone, Debug)]
pub struct PhysicsRun {
    /// What it varies from the base (`base`, `dt`, `K`, `passes`, `heuristic`, `model`).
    pub group: &'static str,
    /// Its parameters.
    pub params: SimParams,
    /// |flank − 33°| of the a = 1 column; None where it does not collapse into a cone.
    pub repose_error: Option<f64>,
    /// |runout − Lube| / Lube of the a = 4 column.
    pub runout_error: f64,
    /// Wall milliseconds per step, averaged over both runs (readbacks every 30 steps included).
    pub ms: f64,
}

impl PhysicsRun {
    /// `dt=1/60 K=1 p=4 h=1 sand`.
    pub fn label(&self) -> String {
        let p = &self.params;
        let h: Vec<String> = p.heuristics.iter().map(|h| h.number().to_string()).collect();
        format!("dt=1/{:.0} K={} p={} h={} {}", 1.0 / p.dt as f64, p.k, p.passes, h.join(","), p.model)
    }
}

fn configs(quick: bool) -> AppResult<Vec<(&'static str, SimParams)>> {
    let base = SimParams { repose: REPOSE, ..SimParams::default() };
    let mut v = vec![("base", base.clone()), ("dt", SimParams { dt: 1.0 / 30.0, ..base.clone() }), ("K", SimParams { k: Reach::new(2)?, ..base.clone() })];
    if !quick {
        v.push(("dt", SimParams { dt: 1.0 / 120.0, ..base.clone() }));
        v.push(("K", SimParams { k: Reach::new(3)?, ..base.clone() }));
        v.push(("passes", SimParams { passes: 1, ..base.clone() }));
        v.push(("passes", SimParams { passes: 8, ..base.clone() }));
        v.push(("heuristic", SimParams { heuristics: vec![Heuristic::Spread], ..base.clone() }));
        v.push(("heuristic", SimParams { heuristics: Heuristic::parse_sequence("2,1")?, ..base.clone() }));
    }
    v.push(("model", SimParams { model: Model::Seed, ..base }));
    Ok(v)
}

/// Runs the sweep.
pub fn measure(gpu: &Gpu, quick: bool, progress: &Progress) -> AppResult<Vec<PhysicsRun>> {
    let r0 = if quick { 5.0 } else { 6.0 };
    let cap = if quick { 1800 } else { 3600 };
    let mut out = Vec::new();
    for (group, params) in configs(quick)? {
        progress.note(&format!("against physics: {group} ({:?})", params.model));
        // The seed's columns never come to rest: a short run shows they stand.
        let cap = if params.model == Model::Seed { 120 } else { cap };
        let flat = collapse(Runner::Gpu(gpu), 1.0, r0, &params, cap)?;
        let tall = collapse(Runner::Gpu(gpu), TALL, 4.0, &params, cap)?;
        let collapsed = flat.r_inf > flat.r0 + 1.0;
        out.push(PhysicsRun {
            group,
            params,
            repose_error: flat.flank.filter(|_| collapsed).map(|f| (f - REPOSE as f64).abs()),
            runout_error: (tall.runout - lube_runout(tall.aspect)).abs() / lube_runout(tall.aspect),
            ms: (flat.ms_per_step * flat.steps as f64 + tall.ms_per_step * tall.steps as f64) / (flat.steps + tall.steps) as f64,
        });
        progress.tick(&format!("against physics: {group}"));
    }
    Ok(out)
}

/// The two panels (repose error, runout error against ms per step) with their fronts.
pub fn panels(runs: &[PhysicsRun]) -> Vec<Panel> {
    let repose: Vec<&PhysicsRun> = runs.iter().filter(|r| r.repose_error.is_some()).collect();
    let front = pareto(&repose.iter().map(|r| (r.ms, r.repose_error.unwrap_or(0.0))).collect::<Vec<_>>());
    let runout_front = pareto(&runs.iter().map(|r| (r.ms, r.runout_error)).collect::<Vec<_>>());
    let point = |r: &PhysicsRun, y: f64, front: bool| Point { x: r.ms, y, front, series: r.group.to_string(), tag: if r.group == "model" { r.params.model.to_string() } else { r.label().split(' ').find(|t| r.group != "base" && t.starts_with(&r.group[..1])).unwrap_or(r.group).to_string() } };
    vec![
        Panel {
            title: "angle of repose: |flank − 33°| (a = 1)".into(),
            x_label: "ms per step".into(),
            y_label: "degrees".into(),
            points: repose.iter().zip(&front).map(|(r, &f)| point(r, r.repose_error.unwrap_or(0.0), f)).collect(),
            curves: Vec::new(),
        },
        Panel {
            title: "collapse runout vs Lube et al. (a = 4)".into(),
            x_label: "ms per step".into(),
            y_label: "relative error".into(),
            points: runs.iter().zip(&runout_front).map(|(r, &f)| point(r, r.runout_error, f)).collect(),
            curves: Vec::new(),
        },
    ]
}

/// The Markdown section: table, fronts, recommendation.
pub fn markdown(runs: &[PhysicsRun]) -> String {
    let mut s = String::from("\n## Against physics: angle of repose and collapse runout\n\n");
    s.push_str(&format!("Per configuration: a cylinder of aspect ratio 1 collapsed with `--repose {REPOSE}` (error: |flank − {REPOSE}°|) and one of aspect ratio {TALL} (error: |runout − Lube et al.| / Lube et al., Lube's 1.6·a^0.5 = {:.2}), each run to rest on this adapter, in voxel units (g = 9.81 voxels/s²). ms per step is wall time, readbacks every 30 steps included. Plotted in accuracy_physics.png.\n\n", lube_runout(TALL)));
    s.push_str("| configuration | varies | repose error | runout error | ms per step |\n|---|---|---|---|---|\n");
    for r in runs {
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.1} |\n",
            r.label(),
            r.group,
            r.repose_error.map_or("does not collapse".into(), |e| format!("{e:.2}°")),
            r.runout_error,
            r.ms
        ));
    }
    let ok: Vec<&PhysicsRun> = runs.iter().filter(|r| r.repose_error.is_some_and(|e| e <= 2.0)).collect();
    let cheapest = ok.iter().min_by(|a, b| (a.ms * a.params.dt.recip() as f64).total_cmp(&(b.ms * b.params.dt.recip() as f64)));
    let best_runout = runs.iter().min_by(|a, b| a.runout_error.total_cmp(&b.runout_error));
    s.push_str("\n**Recommendation (against physics).** ");
    match cheapest {
        Some(c) => s.push_str(&format!(
            "Of the configurations whose pile lies within 2° of the angle asked for, the cheapest per simulated second is `{}` ({:.2}°, {:.1} ms per step). ",
            c.label(),
            c.repose_error.unwrap_or(0.0),
            c.ms
        )),
        None => s.push_str("No configuration put its pile within 2° of the angle asked for. "),
    }
    if let Some(b) = best_runout {
        s.push_str(&format!(
            "The closest runout is `{}`'s ({:.0}% from Lube et al.); no setting reaches the law's prefactor, which needs momentum the advection's locking and averaging lose (docs/fidelity.md). The seed model's columns stand, so it has no angle of repose at all.\n",
            b.label(),
            100.0 * b.runout_error
        ));
    }
    s
}

/// The CSV: one row per configuration.
pub fn csv(runs: &[PhysicsRun]) -> String {
    let mut s = String::from("configuration,group,dt,k,passes,heuristic,model,repose_error_deg,runout_error,ms_per_step\n");
    for r in runs {
        let p = &r.params;
        let h: Vec<String> = p.heuristics.iter().map(|h| h.number().to_string()).collect();
        s.push_str(&format!(
            "{},{},{},{},{},\"{}\",{},{},{:.4},{:.3}\n",
            r.label(),
            r.group,
            p.dt,
            p.k,
            p.passes,
            h.join(","),
            p.model,
            r.repose_error.map_or(String::new(), |e| format!("{e:.4}")),
            r.runout_error,
            r.ms
        ));
    }
    s
}
