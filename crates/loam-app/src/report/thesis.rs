//! `loam report thesis`: Tables 4.1-4.6 of the seed (Jennings 2018, chapter 4) re-measured on
//! the current adapter as milliseconds per step and steps per second, beside the thesis's own
//! frame rates.

use loam_core::{Heuristic, SimParams, State, World};

use super::{check_out, csv_field, header, write_outputs, CommonArgs, Progress, StepClock};
use crate::error::AppResult;
use crate::sim::Gpu;

/// Table 4.1: (K, sphere radius, fps).
pub const TABLE_4_1: [(u32, u32, f64); 9] =
    [(1, 8, 60.06), (1, 16, 60.03), (1, 32, 60.02), (2, 8, 44.28), (2, 16, 44.24), (2, 32, 42.29), (3, 8, 24.95), (3, 16, 24.82), (3, 32, 22.72)];
/// Passes of Tables 4.2-4.5.
pub const PASSES: [u32; 5] = [1, 5, 9, 13, 17];
/// Tables 4.2-4.5: fps per heuristic (1..4) and pass count of [`PASSES`].
pub const TABLES_4_2_TO_4_5: [[f64; 5]; 4] = [
    [60.04, 60.03, 60.03, 60.02, 59.50],
    [60.03, 60.01, 59.80, 56.52, 53.31],
    [60.03, 60.02, 58.41, 54.84, 51.71],
    [60.04, 60.02, 60.00, 59.23, 58.42],
];
/// Table 4.6: (grid edge, fps).
pub const TABLE_4_6: [(u32, f64); 8] = [(16, 60.04), (32, 60.04), (64, 60.03), (80, 60.02), (84, 53.91), (88, 47.37), (100, 32.30), (128, 15.50)];

/// One measured row.
#[derive(Clone, Debug)]
pub struct Row {
    /// "4.1" .. "4.6".
    pub table: &'static str,
    /// Neighbourhood size.
    pub k: u32,
    /// Thesis's sphere radius (Table 4.1; else empty).
    pub thesis_radius: Option<u32>,
    /// Radius used here, voxels.
    pub radius: f32,
    /// Heuristic number.
    pub heuristic: u32,
    /// Overflow passes per step.
    pub passes: u32,
    /// Grid edge.
    pub grid: u32,
    /// Fastest ms per step.
    pub ms: f64,
    /// The thesis's frames per second.
    pub thesis_fps: f64,
}

/// The plan of a run: grid of Tables 4.1-4.5, radius scale, grids of 4.6, warm-up and timed steps.
pub struct Plan {
    /// Grid edge of Tables 4.1-4.5.
    pub grid: u32,
    /// Our radius over the thesis's.
    pub radius_scale: f32,
    /// Grid edges of Table 4.6.
    pub grids: Vec<u32>,
    /// Untimed steps before timing.
    pub warm: u32,
    /// Timed steps per round (the fastest over all rounds is reported).
    pub timed: u32,
    /// Passes over all rows.
    pub rounds: u32,
}

impl Plan {
    /// The full or `--quick` plan.
    pub fn new(quick: bool) -> Self {
        if quick {
            Plan { grid: 32, radius_scale: 0.5, grids: TABLE_4_6.iter().map(|t| t.0).filter(|&g| g <= 64).collect(), warm: 1, timed: 2, rounds: 2 }
        } else {
            Plan { grid: 64, radius_scale: 1.0, grids: TABLE_4_6.iter().map(|t| t.0).collect(), warm: 1, timed: 3, rounds: 2 }
        }
    }

    /// Measurements this plan makes (rows × rounds).
    pub fn count(&self) -> usize {
        (TABLE_4_1.len() + 4 * PASSES.len() + self.grids.len()) * self.rounds as usize
    }
}

/// The initial state: a sand sphere of `radius` (density 1.0) at the centre of an N³ grid.
pub fn sphere(n: u32, radius: f32) -> AppResult<State> {
    let mut s = State::new([n; 3])?;
    let c = (n as f32 - 1.0) / 2.0;
    s.add_sphere([c, c, c], radius, 1.0)?;
    Ok(s)
}

/// Measures every row of the plan: `plan.rounds` passes over all rows (each with a fresh world,
/// a warm-up and the timed steps), keeping each row's fastest step, so a burst of other work
/// on the machine lands on one round of a row rather than on the whole row.
pub fn measure(gpu: &Gpu, plan: &Plan, progress: &Progress) -> AppResult<(Vec<Row>, StepClock)> {
    let mut clock = StepClock::new(gpu);
    let mut todo: Vec<(Row, SimParams)> = Vec::new();
    for (k, r, fps) in TABLE_4_1 {
        let radius = r as f32 * plan.radius_scale;
        let row = Row { table: "4.1", k, thesis_radius: Some(r), radius, heuristic: 1, passes: 4, grid: plan.grid, ms: f64::INFINITY, thesis_fps: fps };
        todo.push((row, SimParams { k: loam_core::Reach::new(k)?, ..SimParams::seed() }));
    }
    let radius = plan.grid as f32 / 4.0;
    for (hi, h) in Heuristic::ALL.into_iter().enumerate() {
        for (pi, &passes) in PASSES.iter().enumerate() {
            let table = ["4.2", "4.3", "4.4", "4.5"][hi];
            let row = Row { table, k: 1, thesis_radius: None, radius, heuristic: h.number(), passes, grid: plan.grid, ms: f64::INFINITY, thesis_fps: TABLES_4_2_TO_4_5[hi][pi] };
            todo.push((row, SimParams { heuristics: vec![h], passes, ..SimParams::seed() }));
        }
    }
    for &n in &plan.grids {
        let fps = TABLE_4_6.iter().find(|t| t.0 == n).map(|t| t.1).unwrap_or(f64::NAN);
        let row = Row { table: "4.6", k: 1, thesis_radius: None, radius: n as f32 / 4.0, heuristic: 1, passes: 4, grid: n, ms: f64::INFINITY, thesis_fps: fps };
        todo.push((row, SimParams::seed()));
    }
    for round in 1..=plan.rounds {
        for (row, params) in todo.iter_mut() {
            progress.note(&format!("round {round}/{}: table {} K={} h{} x{} {}^3 ...", plan.rounds, row.table, row.k, row.heuristic, row.passes, row.grid));
            let state = sphere(row.grid, row.radius)?;
            let mut w = World::new(&gpu.ctx.device, &gpu.ctx.queue, gpu.pipelines.clone(), &state, params.clone())?;
            let ms = clock.fastest_step(gpu, &mut w, plan.warm, plan.timed)?;
            row.ms = row.ms.min(ms);
            progress.tick(&format!(
                "round {round}/{}: table {} K={} h{} x{} r={} {}^3: {ms:.2} ms",
                plan.rounds, row.table, row.k, row.heuristic, row.passes, row.radius, row.grid
            ));
        }
    }
    Ok((todo.into_iter().map(|(r, _)| r).collect(), clock))
}

/// CSV: one row per measurement.
pub fn csv(rows: &[Row], adapter: &str, source: &str) -> String {
    let mut s = String::from("table,k,thesis_radius,radius,heuristic,passes,grid,ms_per_step,steps_per_s,thesis_fps,time_source,adapter,build\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{:.4},{:.3},{},{},{},{}\n",
            r.table,
            r.k,
            r.thesis_radius.map(|v| v.to_string()).unwrap_or_default(),
            r.radius,
            r.heuristic,
            r.passes,
            r.grid,
            r.ms,
            1e3 / r.ms,
            r.thesis_fps,
            source,
            csv_field(adapter),
            super::build_profile()
        ));
    }
    s
}

fn ratio_note(rows: &[&Row]) -> String {
    // Relative cost against the table's first row, ours and the thesis's (fps ratio inverted).
    let Some(first) = rows.first() else { return String::new() };
    rows.iter()
        .map(|r| format!("{:.2}× / {:.2}×", r.ms / first.ms, first.thesis_fps / r.thesis_fps))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Markdown with the six tables.
pub fn markdown(head: &[String], plan: &Plan, quick: bool, rows: &[Row]) -> String {
    let mut s = String::from("# Thesis tables 4.1–4.6 on this adapter\n\n");
    for h in head {
        s.push_str(&format!("- {h}\n"));
    }
    s.push_str(&format!(
        "- mode: {}: Tables 4.1–4.5 on a {g}³ grid{}, a sand sphere (density 1.0) at the centre; Table 4.6 on grids {}; \
         {} rounds over all rows, each with a fresh world, {} untimed warm-up step(s) and {} timed steps; a row reports its fastest timed step (other work on a shared machine only adds time)\n\n",
        if quick { "--quick" } else { "full" },
        if quick { " with the thesis's radii halved (8, 16, 32 → 4, 8, 16) to fit it" } else { " with the thesis's radii 8, 16, 32" },
        plan.grids.iter().map(|g| g.to_string()).collect::<Vec<_>>().join(", "),
        plan.rounds,
        plan.warm,
        plan.timed,
        g = plan.grid
    ));
    s.push_str(
        "The thesis does not state the grid of Tables 4.1–4.5; a radius-32 sphere needs at least 64³, so the full run uses \
         64³. Its frames per second include marching cubes and rendering and are **vsync-capped at 60**: 60.0 means \
         \"at least 60\", so only the rows below 60 carry a cost signal. Our numbers are simulation steps only \
         (advection with gravity, then the overflow passes; no extraction, no drawing) at default dt = 1/60 s, \
         K = 1 and four passes of heuristic 1 unless the row says otherwise. Compare ratios within a table \
         (\"relative cost\": ours / the thesis's, each against the table's first row), not absolute times: a \
         software adapter (lavapipe) is orders of magnitude slower than the thesis's GPU.\n\n",
    );
    let table = |s: &mut String, title: &str, cols: &str, rows: Vec<&Row>, cell: &dyn Fn(&Row) -> String| {
        s.push_str(&format!("## {title}\n\n| {cols} | ms per step | steps per second | thesis fps |\n|{}\n", "---|".repeat(cols.split('|').count() + 3)));
        for r in &rows {
            s.push_str(&format!("| {} | {:.3} | {:.2} | {:.2} |\n", cell(r), r.ms, 1e3 / r.ms, r.thesis_fps));
        }
        s.push_str(&format!("\nRelative cost (ours / thesis): {}\n\n", ratio_note(&rows)));
    };
    table(
        &mut s,
        "Table 4.1: neighbourhood size K and radius of the initial sand sphere",
        "K | thesis radius | radius here",
        rows.iter().filter(|r| r.table == "4.1").collect(),
        &|r| format!("{} | {} | {}", r.k, r.thesis_radius.unwrap_or(0), r.radius),
    );
    for (i, t) in ["4.2", "4.3", "4.4", "4.5"].iter().enumerate() {
        table(
            &mut s,
            &format!("Table {t}: heuristic {} — overflow passes per step (K = 1, radius {})", i + 1, plan.grid / 4),
            "passes",
            rows.iter().filter(|r| r.table == *t).collect(),
            &|r| r.passes.to_string(),
        );
    }
    table(
        &mut s,
        "Table 4.6: grid size N×N×N (K = 1, 4 passes of heuristic 1, sphere radius N/4)",
        "N",
        rows.iter().filter(|r| r.table == "4.6").collect(),
        &|r| r.grid.to_string(),
    );
    s
}

/// Runs `loam report thesis`.
pub fn run(args: &CommonArgs) -> AppResult<()> {
    check_out(&args.out)?;
    let gpu = Gpu::open()?;
    let plan = Plan::new(args.quick);
    let progress = Progress::new("report thesis", plan.count());
    let (rows, clock) = measure(&gpu, &plan, &progress)?;
    progress.finish();
    let head = header(Some(&gpu), Some(clock.source()));
    let md = markdown(&head, &plan, args.quick, &rows);
    let csv = csv(&rows, &gpu.ctx.adapter_line(), clock.source().short());
    write_outputs(&args.out, &[("thesis.md", md.into_bytes()), ("thesis.csv", csv.into_bytes())])?;
    eprintln!("loam report thesis: wrote {} and thesis.csv", args.out.join("thesis.md").display());
    Ok(())
}
