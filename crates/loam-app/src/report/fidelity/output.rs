//! What `loam report fidelity` writes: fidelity.md (a section per experiment), fidelity.csv and
//! runout.png.

use loam_core::Model;

use super::super::plot::{log_grid, render, Curve, Panel, Point};
use super::runs::{Collapse, FreeFall, PouredHeap};
use super::{cone_runout, fit_short, fit_tall, lube_runout, Cost, Exactness};

/// The aspect ratio where Lube et al.'s law changes form (and jumps a little).
const LUBE_BREAK: f64 = 1.7;
/// The angle of repose of the quasi-static cone drawn and tabulated, degrees.
const CONE_REPOSE: f64 = 33.0;
/// The aspect ratios the runout plot's curves span.
const PLOT_ASPECTS: (f64, f64) = (0.4, 10.0);
/// Samples per curve of the runout plot.
const CURVE_SAMPLES: usize = 200;

pub(super) fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

/// fidelity.md.
#[allow(clippy::too_many_arguments)]
pub fn markdown(head: &[String], quick: bool, repose: &[(f32, Collapse)], runout: &[Collapse], sets: &[CollapseSet<'_>], falls: &[(Model, FreeFall)], exact: &[Exactness], costs: &[Cost]) -> String {
    let mut s = String::from("# Loam fidelity report: the sand model against granular physics\n\n");
    for h in head {
        s.push_str(&format!("- {h}\n"));
    }
    s.push_str(&format!("- mode: {}\n\n", if quick { "--quick (smaller columns, fewer aspect ratios)" } else { "full" }));
    s.push_str("Columns are cylinders of full sand (density 1) released at rest on the floor, run until the state is a fixed point (checked every 30 steps), dt = 1/60 s, g = 9.81 voxels/s², K = 1, heuristic 1, 4 passes. The deposit is measured on its height field (sum of densities per column), averaged in rings of one voxel about the vertical through its centre of mass: R∞ is where that profile falls below 0.25 voxel, R0 is the cylinder's from its floor area, and the flank angle is the least-squares slope of the profile between 20% and 80% of its peak.\n\n");
    s += &repose_section(repose);
    s += &runout_section(runout);
    s += &collapse_time_section(sets);
    s += &free_fall_section(falls);
    s += &exactness_section(exact);
    s += &cost_section(costs);
    s
}

fn repose_section(repose: &[(f32, Collapse)]) -> String {
    let mut s = String::from("## Angle of repose\n\nA column of aspect ratio 1; target: flank within ±2° of `--repose`.\n\n| --repose | R0 (voxels) | flank | error | steps to rest | mass exact |\n|---|---|---|---|---|---|\n");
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
    s
}

fn runout_section(runout: &[Collapse]) -> String {
    let mut s = String::from("\n## Column collapse: runout against aspect ratio\n\nRunout (R∞ − R0)/R0 against a = H0/R0, beside Lube et al. (2004): 1.24·a below a ≈ 1.7, 1.6·a^0.5 above; and beside the quasi-static cone, (3a / tan 33°)^(1/3) − 1, what a rule without momentum leaves. Plotted in runout.png.\n\n| a | R0 | H0 | R∞ | runout | Lube et al. | ratio | quasi-static cone | flank | steps | ms/step |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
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
            cone_runout(c.aspect, CONE_REPOSE),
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
    let off_cone = runout.iter().map(|c| (c.runout / cone_runout(c.aspect, CONE_REPOSE) - 1.0).abs()).fold(0.0, f64::max);
    s.push_str(&format!("\nWhat holds the runout back: the deposits lie within {:.0}% of the quasi-static cone's runout at every a measured.", 100.0 * off_cone));
    s.push_str(" Falling sand that lands on a slope does slide on with the tangential part of its speed (`loam.slope_apply`), but each time it meets sand it shares its momentum by the density-weighted mean of the seed's advection, and a part aimed at a full voxel comes back with zero velocity (the seed's locking), so the momentum that spreads a real collapse's base is lost within a few voxels. The exponent follows from the cone's geometry at these small R0; the prefactor needs momentum that survives contact.\n");
    s
}

/// The vertical spread a falling body may reach: 25% for a full block (issue 17), 1.5× below
/// capacity (issue 18).
fn free_fall_spread_target(density: f32) -> f64 {
    if density >= 1.0 {
        1.25
    } else {
        1.5
    }
}

fn free_fall_section(falls: &[(Model, FreeFall)]) -> String {
    let mut s = String::from("\n## Free fall\n\nA 6³ cube released 20 voxels above the floor, followed for the steps it takes to fall 18 voxels ballistically (before it lands). The ballistic box is the cube moved by g t²/2, grown by one voxel on every side. Targets in the sand model: at least 90% inside for both, the vertical spread within 25% of the start for a full block and within 1.5× for the 0.6-density cube (issue 18).\n\n| model | body | steps | ballistic drop | centre-of-mass drop | inside the box | vertical spread | peak density |\n|---|---|---|---|---|---|---|---|\n");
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
    let verdict = |full: bool| {
        falls.iter().find(|(m, f)| *m == Model::Sand && (f.density >= 1.0) == full).map(|(_, f)| {
            let met = f.in_box >= 0.9 && f.spread <= free_fall_spread_target(f.density);
            format!("{:.1}% inside, spread {:.2}×: target {}", 100.0 * f.in_box, f.spread, if met { "met" } else { "**not met**" })
        })
    };
    if let (Some(full), Some(partial)) = (verdict(true), verdict(false)) {
        s.push_str(&format!(
            "\nThe sand model's full block: {full}; its 0.6-density cube: {partial}. In the sand model a full voxel falls by whole voxels (the fraction carried in its velocity's w), and so does sand below capacity that falls over nothing or over sand below capacity that falls so too (contact.wgsl, `moving_mass`); a full voxel that moves all of itself away is not locked against what arrives in its place, and sand rests only on full sand that reaches the floor (within 8 voxels): so a body released in the air falls as one piece. Sand below capacity that falls onto sand that does not keeps the seed's fractional motion, which is what lets slopes settle at the angle of repose. The seed's locking peels a block from below in both rows of the seed model.\n"
        ));
    }
    s
}

fn exactness_section(exact: &[Exactness]) -> String {
    let mut s = String::from("\n## Exactness in the sand model\n\nThe GPU's state after 40 steps against the CPU reference's, on a small collapsing column with a ball of density 0.8 (20×14×18).\n\n| configuration | GPU = CPU | mass exact |\n|---|---|---|\n");
    for e in exact {
        s.push_str(&format!("| {} | {} | {} |\n", e.what, if e.identical { "yes" } else { "**no**" }, if e.mass_exact { "yes" } else { "**no**" }));
    }
    s
}

fn cost_section(costs: &[Cost]) -> String {
    let mut s = String::from("\n## Cost of the sand model\n\nThe fastest of 5 steps after 3 warm-up steps, each model on the same scene in this run; flow is the sand model with `--flow` (target: at most 2× a seed step).\n\n| scene | seed (ms/step) | sand (ms/step) | sand / seed | flow (ms/step) | flow / seed | times |\n|---|---|---|---|---|---|---|\n");
    for c in costs {
        s.push_str(&format!("| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} |\n", c.scene, c.seed_ms, c.sand_ms, c.sand_ms / c.seed_ms, c.flow_ms, c.flow_ms / c.seed_ms, c.source));
    }
    s
}

/// The angle of repose on heaps poured from a source: the sand model's and with flow.
pub fn heap_section(heaps: &[PouredHeap]) -> String {
    let mut s = format!("\n### Heaps poured from a source\n\nSand poured from a 4 × 1 × 4 source 17 voxels above the floor (the sources of `World::set_exchange`) at {} voxels/s, {} voxels/s down, then run to rest; steps count the pour and the rest; the flank as above. Target: within ±2° of `--repose`.\n\n| --repose | flow | poured (voxels) | flank | error | within ±2° | top | foot | steps | poured mass all there | at rest, every speed 0 |\n|---|---|---|---|---|---|---|---|---|---|---|\n", super::runs::HEAP_RATE, super::runs::HEAP_POUR_SPEED);
    for h in heaps {
        let err = h.flank.map(|f| f - h.repose as f64);
        s.push_str(&format!(
            "| {}° | {} | {:.0} | {}° | {}{}° | {} | {:.2} | {:.2} | {}{} | {} | {} |\n",
            h.repose,
            if h.flow { "yes" } else { "no" },
            h.voxels,
            opt(h.flank, 2),
            if err.unwrap_or(0.0) >= 0.0 { "+" } else { "" },
            opt(err, 2),
            yes_no(err.is_some_and(|e| e.abs() <= 2.0)),
            h.top,
            h.foot,
            h.steps,
            if h.settled { "" } else { " (cap)" },
            yes_no(h.books_exact),
            yes_no(h.settled && h.still),
        ));
    }
    s
}

/// fidelity.csv's rows of the poured heaps.
pub fn heap_csv(heaps: &[PouredHeap]) -> String {
    heaps.iter().map(|h| format!("poured_heap_flank_deg{},repose,{},{},{},{}\n", if h.flow { "_flow" } else { "" }, h.repose, opt(h.flank, 4), h.repose, h.steps)).collect()
}

/// The reference of the deposit's height: Lajeunesse et al. (2004), axisymmetric, as
/// ../shared/notes/references.md gives it: H∞/R0 follows a for small a and saturates near 0.74.
pub fn lajeunesse_height(a: f64) -> f64 {
    a.min(0.74)
}

/// Targets of the collapse in time and space: runout within ±30% of Lube et al. with the front
/// as R∞, the front at 95% by 4.5 τ, at rest by 10 τ.
pub const RUNOUT_TOLERANCE: f64 = 0.3;
pub const FRONT_BY_TAU: f64 = 4.5;
pub const REST_BY_TAU: f64 = 10.0;

fn yes_no(ok: bool) -> &'static str {
    if ok {
        "yes"
    } else {
        "**no**"
    }
}

/// The collapse measured as the flow-with-inertia targets ask: in space with the front, the
/// 99% radius and the deposit's height, in time with τ = sqrt(H0 / g); the front against time
/// for the collapses nearest a = 2 and a = 8; and the runout at a = 2 for several R0.
pub fn collapse_time_section(sets: &[CollapseSet<'_>]) -> String {
    let mut s = String::from("\n## Column collapse in time and space\n\nThe front is the outer edge of the outermost one-voxel ring, about the deposit's centre of mass, whose mean height exceeds 0.25 voxel (sand that ran out past a thinner ring counts); the runout here takes it as R∞. R99 is the radius holding 99% of the mass. τ = √(H0/g). Targets: runout within ±30% of Lube et al. (2004) at each a; the front at 95% of its way by 4.5 τ; at rest by 10 τ (the first check, every 30 steps, whose state the next check sees again with every speed 0 and one step more leaves as it is). H∞/R0 is beside Lajeunesse et al. (2004, axisymmetric): H∞/R0 follows a for small a and saturates near 0.74. Each set is run twice: the sand model as it is by default, and with flow (`--flow`: gravity's pull down the gradient of the depth of the sand, Coulomb friction).\n");
    for set in sets {
        s += &collapse_time_set(set);
    }
    s
}

/// One set of collapses of [`collapse_time_section`]: its name, the collapses over a, and those
/// of the resolution study at a = 2.
pub struct CollapseSet<'a> {
    pub name: &'static str,
    pub runout: &'a [Collapse],
    pub resolution: &'a [Collapse],
}

fn collapse_time_set(set: &CollapseSet<'_>) -> String {
    let (runout, resolution) = (set.runout, set.resolution);
    let mut s = format!("\n### {}\n\n| a | R0 | front | runout | Lube et al. | ratio | within ±30% | R99 | H∞/R0 | Lajeunesse et al. | front at 95% | by 4.5 τ | at rest by | by 10 τ | flank |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n", set.name);
    for c in runout {
        let lube = lube_runout(c.aspect);
        let ratio = c.front_runout() / lube;
        s.push_str(&format!(
            "| {:.2} | {:.2} | {:.2} | {:.3} | {:.3} | {:.2} | {} | {:.2} | {:.2} | {:.2} | {} τ | {} | {} τ | {} | {} |\n",
            c.aspect,
            c.r0,
            c.front,
            c.front_runout(),
            lube,
            ratio,
            yes_no((ratio - 1.0).abs() <= RUNOUT_TOLERANCE),
            c.r99,
            c.h_inf_over_r0,
            lajeunesse_height(c.aspect),
            opt(c.t95_tau, 2),
            yes_no(c.t95_tau.is_some_and(|t| t <= FRONT_BY_TAU)),
            c.rest_tau.map_or("not at rest".into(), |t| format!("{t:.2}")),
            yes_no(c.rest_tau.is_some_and(|t| t <= REST_BY_TAU)),
            c.flank.map_or("—".into(), |f| format!("{f:.1}°")),
        ));
    }
    for target in [2.0, 8.0] {
        let Some(c) = runout.iter().min_by(|x, y| (x.aspect - target).abs().total_cmp(&(y.aspect - target).abs())) else { continue };
        if (c.aspect - target).abs() > 1.0 {
            continue;
        }
        s.push_str(&format!("\nThe front against time at a = {:.2} (R0 = {:.2}, τ = {:.3} s), every {} steps:\n\n| t / τ | front | (front − R0) / R0 |\n|---|---|---|\n", c.aspect, c.r0, c.tau, super::runs::CHECK_EVERY));
        let every = c.fronts.len().div_ceil(16).max(1);
        for (t, f) in c.fronts.iter().step_by(every) {
            s.push_str(&format!("| {t:.2} | {f:.2} | {:.3} |\n", (f - c.r0) / c.r0));
        }
    }
    if resolution.len() > 1 {
        s.push_str("\nResolution at a = 2 (the runout should converge within 10%):\n\n| R0 | H0 | front | runout | Lube et al. | ratio |\n|---|---|---|---|---|---|\n");
        for c in resolution {
            s.push_str(&format!("| {:.2} | {} | {:.2} | {:.3} | {:.3} | {:.2} |\n", c.r0, c.h0, c.front, c.front_runout(), lube_runout(c.aspect), c.front_runout() / lube_runout(c.aspect)));
        }
        let r: Vec<f64> = resolution.iter().map(|c| c.front_runout()).collect();
        let (lo, hi) = (r.iter().copied().fold(f64::INFINITY, f64::min), r.iter().copied().fold(0.0, f64::max));
        s.push_str(&format!("\nSpread of the runout over these R0: {:.1}% of the smallest (target 10%: {}).\n", 100.0 * (hi / lo - 1.0), yes_no(hi / lo - 1.0 <= 0.1)));
    }
    s
}

/// fidelity.csv's rows of the collapse in time: the runout with the front, the front against
/// t / τ, the resolution study; `_flow` after the experiment's name for the runs with flow.
pub fn collapse_time_csv(sets: &[CollapseSet<'_>]) -> String {
    let mut s = String::new();
    for (i, set) in sets.iter().enumerate() {
        let tag = if i == 0 { "" } else { "_flow" };
        for c in set.runout {
            s.push_str(&format!("collapse_front{tag},aspect,{:.4},{:.4},{:.4},{}\n", c.aspect, c.front_runout(), lube_runout(c.aspect), c.steps));
            for (t, f) in &c.fronts {
                s.push_str(&format!("collapse_front_in_time{tag},aspect {:.4} t/tau,{t:.4},{f:.4},{:.4},\n", c.aspect, c.r0));
            }
        }
        for c in set.resolution {
            s.push_str(&format!("collapse_resolution{tag},r0,{:.4},{:.4},{:.4},{}\n", c.r0, c.front_runout(), lube_runout(c.aspect), c.steps));
        }
    }
    s
}

/// fidelity.csv.
pub fn csv(repose: &[(f32, Collapse)], runout: &[Collapse], falls: &[(Model, FreeFall)]) -> String {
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
        s.push_str(&format!("free_fall_spread,{m}/{body},{},{:.4},{},{}\n", f.density, f.spread, free_fall_spread_target(f.density), f.steps));
        s.push_str(&format!("free_fall_drop,{m}/{body},{},{:.4},{:.4},{}\n", f.density, f.drop, f.ballistic_drop, f.steps));
    }
    s
}

/// The runout plot's panel: the measured (aspect ratio, runout) `collapses` as labelled dots,
/// Lube et al.'s law (two pieces, either side of its break) and the quasi-static cone as lines.
fn runout_panel(collapses: &[(f64, f64)]) -> Panel {
    let points = collapses.iter().map(|&(a, r)| Point { x: a, y: r, front: false, series: "Loam, sand model".into(), tag: format!("a={a:.1}") }).collect();
    let (lo, hi) = PLOT_ASPECTS;
    let grid = log_grid(lo, hi, CURVE_SAMPLES);
    let law = |keep: &dyn Fn(f64) -> bool, at: &dyn Fn(f64) -> f64| Curve { series: "Lube et al. 2004".into(), samples: grid.iter().copied().filter(|&a| keep(a)).map(|a| (a, at(a))).collect() };
    let mut curves = vec![
        // The short columns' piece runs to the break itself, the tall columns' from it.
        law(&|a| a < LUBE_BREAK, &lube_runout),
        law(&|a| a >= LUBE_BREAK, &lube_runout),
        Curve { series: "quasi-static cone".into(), samples: grid.iter().map(|&a| (a, cone_runout(a, CONE_REPOSE))).collect() },
    ];
    curves[0].samples.push((LUBE_BREAK, 1.24 * LUBE_BREAK));
    curves[1].samples.insert(0, (LUBE_BREAK, lube_runout(LUBE_BREAK)));
    Panel { title: "Column collapse: runout against aspect ratio".into(), x_label: "a = H0 / R0".into(), y_label: "(R∞ − R0) / R0".into(), points, curves }
}

/// runout.png, from the measured (aspect ratio, runout) of each collapse.
pub fn runout_plot(collapses: &[(f64, f64)]) -> Result<Vec<u8>, String> {
    render(&[runout_panel(collapses)], 1, 900, 560, "Axisymmetric collapses of full sand columns (repose 33°), against Lube et al. (2004)")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plot::{colour, legend_entries, LEGEND_W};

    /// The collapses of docs/fidelity.md (a, runout).
    const MEASURED: [(f64, f64); 8] = [(0.49, 0.303), (0.98, 0.603), (1.47, 0.835), (1.97, 0.976), (2.95, 1.266), (3.93, 1.511), (5.90, 1.884), (7.87, 2.214)];

    #[test]
    fn the_runout_legend_lists_what_is_drawn_and_the_laws_are_lines() {
        let panel = runout_panel(&MEASURED);
        let (entries, front) = legend_entries(std::slice::from_ref(&panel));
        assert!(!front, "no Pareto front is drawn, so none is listed");
        let drawn: Vec<(&str, bool, bool)> = entries.iter().map(|e| (e.series.as_str(), e.dots, e.line)).collect();
        assert_eq!(drawn, [("Loam, sand model", true, false), ("Lube et al. 2004", false, true), ("quasi-static cone", false, true)]);
        // The law's two pieces meet the break, each on its own formula.
        let (short, tall) = (&panel.curves[0].samples, &panel.curves[1].samples);
        assert_eq!(short.last(), Some(&(LUBE_BREAK, 1.24 * LUBE_BREAK)));
        assert_eq!(tall.first(), Some(&(LUBE_BREAK, 1.6 * LUBE_BREAK.sqrt())));
        assert!(short.iter().chain(tall).all(|&(a, r)| a == LUBE_BREAK || r == lube_runout(a)));
        assert!(short.len() + tall.len() > 100);
    }

    #[test]
    fn the_runout_plot_draws_the_law_as_an_unbroken_line() {
        let bytes = runout_plot(&MEASURED).unwrap();
        // Left for a look: the temp folder's loam-runout-test.png.
        let _ = std::fs::write(std::env::temp_dir().join("loam-runout-test.png"), &bytes);
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let (w, h) = (reader.info().width as usize, reader.info().height as usize);
        let mut px = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut px).unwrap();
        let (series, _) = legend_entries(&[runout_panel(&MEASURED)]);
        let names: Vec<String> = series.into_iter().map(|e| e.series).collect();
        let law = colour(&names, "Lube et al. 2004");
        // The panel's columns, left of the legend (which draws a sample of the line).
        let columns: Vec<usize> = (0..w - LEGEND_W as usize).filter(|&x| (0..h).any(|y| px[3 * (y * w + x)..][..3] == [law.0, law.1, law.2])).collect();
        // Every pixel column between the curve's first and last holds it (dots 12% apart
        // would leave gaps), over most of the plot's width.
        let (first, last) = (columns[0], *columns.last().unwrap());
        assert_eq!(columns.len(), last - first + 1, "the law's line has gaps");
        assert!(last - first > w / 2, "the law spans {first}..{last} of {w} pixels");
    }
}
