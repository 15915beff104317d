//! The report's outputs: accuracy.csv and accuracy.md.

use super::super::csv_field;
use super::super::plot::pareto;
use super::{aggregate, scene_front, Config, Plan, Run, SceneKind, DOMAIN, GRAVITY};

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
            super::super::build_profile()
        ));
    }
    s
}

/// The summary.
pub fn markdown(head: &[String], plan: &Plan, quick: bool, runs: &[Run], seconds: f64) -> String {
    let mut s = String::from("# Loam accuracy report: error against time per step\n\n");
    intro(&mut s, head, plan, quick, seconds);
    scene_fronts(&mut s, runs);
    let agg = aggregate(runs, plan);
    // The recommendation weighs cost per simulated second (ms per step / dt): what a real-time
    // host pays, since a smaller dt needs more steps per frame.
    let pts: Vec<(f64, f64)> = agg.iter().map(|a| (a.2, a.3)).collect();
    let front = pareto(&pts);
    aggregate_table(&mut s, &agg, &front);
    recommendation(&mut s, &agg, &front);
    reading_notes(&mut s);
    s
}

/// The header lines, the mode, the base and reference configurations and the table of scenes.
fn intro(s: &mut String, head: &[String], plan: &Plan, quick: bool, seconds: f64) {
    let r = plan.reference();
    let base = &plan.configs[0];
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
}

/// The Pareto front of each scene, time per step ascending (with the plot above them).
fn scene_fronts(s: &mut String, runs: &[Run]) {
    s.push_str("\n![error against ms per step](accuracy.png)\n\n## Pareto fronts (per scene; time per step ascending)\n\n");
    for sc in SceneKind::ALL {
        let mut f: Vec<&Run> = scene_front(runs, sc).into_iter().filter(|(_, on)| *on).map(|(r, _)| r).collect();
        f.sort_by(|a, b| a.ms.total_cmp(&b.ms));
        s.push_str(&format!("**{}**: ", sc.name()));
        s.push_str(&f.iter().map(|r| format!("`{}` ({:.3} ms, {:.4} m)", r.config.label(), r.ms, r.error)).collect::<Vec<_>>().join(" → "));
        s.push_str("\n\n");
    }
}

/// The table of the height-field scenes together, cheapest per simulated second first.
fn aggregate_table(s: &mut String, agg: &[(Config, f64, f64, f64)], front: &[bool]) {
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
}

/// The recommended, most accurate and cheapest configurations on the aggregate front.
fn recommendation(s: &mut String, agg: &[(Config, f64, f64, f64)], front: &[bool]) {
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
}

/// How to read the numbers.
fn reading_notes(s: &mut String) {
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
}
