//! `loam report thesis|accuracy|stability`: reproducible reports written into a folder, each
//! naming the adapter, backend and build profile. Outputs are written only once everything has
//! been computed, so a failure leaves no partial set of files.

pub mod accuracy;
pub mod fidelity;
pub mod plot;
pub mod stability;
pub mod thesis;

use std::path::{Path, PathBuf};
use std::time::Instant;

use loam_bench::{Stopwatch, TimeSource};
use loam_core::World;

use crate::error::{AppError, AppResult};
use crate::sim::Gpu;

/// Arguments of `loam report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Which report.
    #[command(subcommand)]
    pub which: Which,
}

/// The reports.
#[derive(Debug, clap::Subcommand)]
pub enum Which {
    /// Tables 4.1-4.6 of the seed (frame rate against K, sphere radius, heuristic and passes,
    /// grid size) as time per step on this adapter, beside the thesis's frame rates.
    Thesis(CommonArgs),
    /// Error against time per step over dt, K, passes, heuristics and grid resolution, with
    /// the Pareto front (accuracy.csv, accuracy.png, accuracy.md).
    Accuracy(CommonArgs),
    /// Extreme inputs: NaN/Inf, negative density, exact mass and bounded speed (stability.md).
    Stability(CommonArgs),
    /// The sand model against granular physics: angle of repose, column-collapse runout
    /// against Lube et al. (2004), free fall (fidelity.md, fidelity.csv, plots).
    Fidelity(fidelity::FidelityArgs),
    /// Silo discharge alone, the fidelity report's silos: the rate W against the orifice's
    /// diameter D = 4 to 16 (Beverloo 1961), with 3× the fill and at g / 4 (silo.md, silo.csv).
    Silo(fidelity::silo::SiloArgs),
}

/// Flags every report takes.
#[derive(Debug, clap::Args)]
pub struct CommonArgs {
    /// A smaller, faster run (each report says what it changes).
    #[arg(long)]
    pub quick: bool,
    /// Output folder (created if missing; its parent must exist).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `loam report`.
pub fn run(args: ReportArgs) -> AppResult<()> {
    match args.which {
        Which::Thesis(a) => thesis::run(&a),
        Which::Accuracy(a) => accuracy::run(&a),
        Which::Stability(a) => stability::run(&a),
        Which::Fidelity(a) => fidelity::run(&a),
        Which::Silo(a) => fidelity::silo::run(&a),
    }
}

/// "release" or "debug" (from `cfg!(debug_assertions)`).
pub fn build_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

/// Checks the output folder before any work: an existing file is bad input, a missing folder
/// whose parent exists is fine (created when writing).
pub fn check_out(out: &Path) -> AppResult<()> {
    if out.exists() && !out.is_dir() {
        return Err(AppError::input(format!("--out {} exists and is not a folder", out.display())));
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !out.exists() && !parent.is_dir() {
        return Err(AppError::input(format!("--out: folder {} does not exist", parent.display())));
    }
    Ok(())
}

/// Writes every (file name, bytes) into `out`, creating it; each file atomically.
pub fn write_outputs(out: &Path, files: &[(&str, Vec<u8>)]) -> AppResult<()> {
    std::fs::create_dir_all(out).map_err(|source| AppError::Write { path: out.into(), source })?;
    for (name, bytes) in files {
        crate::files::write_atomic(&out.join(name), bytes)?;
    }
    Ok(())
}

/// The header lines every report starts with.
pub fn header(gpu: Option<&Gpu>, source: Option<TimeSource>) -> Vec<String> {
    let mut v = Vec::new();
    match gpu {
        Some(g) => {
            let info = g.ctx.adapter.get_info();
            v.push(format!("adapter: {}", g.ctx.adapter_line()));
            v.push(format!("backend: {:?}, texture layout {:?}", info.backend, g.pipelines.layout()));
        }
        None => v.push("adapter: cpu reference (loam-core::cpu)".into()),
    }
    v.push(format!("build: {} (loam {})", build_profile(), env!("CARGO_PKG_VERSION")));
    if let Some(s) = source {
        v.push(format!("times: {}", s.describe()));
    }
    v
}

/// A report's progress: an `indicatif` bar `loam report NAME [i/n] what` on stderr when it is
/// a terminal, nothing in pipes and logs; `finish` prints one summary line either way.
pub struct Progress {
    name: &'static str,
    bar: indicatif::ProgressBar,
    start: Instant,
}

impl Progress {
    /// A progress bar for `total` items.
    pub fn new(name: &'static str, total: usize) -> Self {
        let bar = crate::progress::bar(total as u64, "", true);
        bar.set_prefix(format!("loam {name} "));
        Self { name, bar, start: Instant::now() }
    }

    /// Marks one item done and shows `what`; without a terminal (a log, CI) it prints a line
    /// with the time instead, so that a long report in a log says where its time goes.
    pub fn tick(&self, what: &str) {
        self.bar.inc(1);
        self.note(what);
        if !crate::progress::drawn() {
            eprintln!("loam {}: {}/{} at {:.1} s: {what}", self.name, self.bar.position(), self.bar.length().unwrap_or(0), self.elapsed());
        }
    }

    /// Shows `what` without counting.
    pub fn note(&self, what: &str) {
        self.bar.set_message(what.to_string());
    }

    /// Seconds since the start.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Clears the bar and prints how long the report took.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
        eprintln!("loam {}: done in {:.1} s", self.name, self.elapsed());
    }
}

/// Times steps of a world: GPU time of the step's passes from timestamps when the adapter has
/// them, wall time until the queue is idle otherwise.
pub struct StepClock {
    watch: Stopwatch,
}

impl StepClock {
    /// A clock on `gpu`.
    pub fn new(gpu: &Gpu) -> Self {
        Self { watch: Stopwatch::new(&gpu.ctx.device, &gpu.ctx.queue, 64) }
    }

    /// Where the times come from.
    pub fn source(&self) -> TimeSource {
        self.watch.source()
    }

    /// Runs one step and returns its milliseconds.
    pub fn step(&mut self, gpu: &Gpu, world: &mut World) -> AppResult<f64> {
        let gpu_time = self.source() == TimeSource::GpuTimestamps;
        let s = self.watch.run(&gpu.ctx.device, &gpu.ctx.queue, |r| world.encode_step_timed(r.encoder, r.timer.as_deref_mut()))?;
        Ok(if gpu_time { s.gpu_ms("loam.") } else { s.wall_ms })
    }

    /// Runs `warm` untimed steps, then `timed` steps, and returns the fastest one's milliseconds
    /// (other work on a shared machine only ever adds time, so the minimum is the steadiest
    /// estimate of the step's own cost).
    pub fn fastest_step(&mut self, gpu: &Gpu, world: &mut World, warm: u32, timed: u32) -> AppResult<f64> {
        if warm > 0 {
            world.step(&gpu.ctx.device, &gpu.ctx.queue, warm);
        }
        let mut v = Vec::new();
        for _ in 0..timed.max(1) {
            v.push(self.step(gpu, world)?);
        }
        Ok(v.into_iter().fold(f64::INFINITY, f64::min))
    }
}

/// Writes a CSV field, quoted when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
