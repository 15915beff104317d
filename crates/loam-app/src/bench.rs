//! `loam bench`: per-kernel time and effective bandwidth as a fraction of a plain copy over the
//! same storage, on the current adapter (the table of `loam_bench::measure_kernels`).

use std::path::PathBuf;

use loam_bench::KernelReport;

use crate::error::{AppError, AppResult};
use crate::report::{build_profile, Progress};
use crate::sim::Gpu;
use crate::simulate::check_writable;

/// Arguments of `loam bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Grid edge N (an N x N x N grid).
    #[arg(long, default_value_t = 64)]
    pub size: u32,
    /// Timed repetitions per kernel (the median is reported), after one warm-up run.
    #[arg(long, default_value_t = 5)]
    pub reps: u32,
    /// Also write the table as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The table as text.
pub fn table(report: &KernelReport, adapter: &str) -> String {
    let [x, y, z] = report.size;
    let mut s = format!(
        "loam bench: {x}x{y}x{z} grid on {adapter}, {} build\ntimes: {}, median of {} runs\n\n",
        build_profile(),
        report.source.describe(),
        report.reps
    );
    s.push_str(&format!("{:<22} {:>10} {:>8} {:>8} {:>9} {:>8}  {}\n", "kernel", "ms", "B/voxel", "GB/s", "of copy", "x copy", "note"));
    for r in &report.rows {
        s.push_str(&format!(
            "{:<22} {:>10.3} {:>8.1} {:>8.3} {:>9.3} {:>8.2}  {}\n",
            r.name, r.ms, r.bytes_per_voxel, r.gb_per_s, r.fraction_of_copy, r.copies, r.note
        ));
    }
    s.push_str(&byte_model_note());
    s
}

/// The closing note on the byte model, with the numbers from `loam_bench::bytes`.
fn byte_model_note() -> String {
    use loam_bench::Stage;
    let bpv = loam_bench::bytes_per_voxel;
    let vertex = std::mem::size_of::<loam_core::surface::SurfaceVertex>();
    format!(
        "\nbytes/voxel: the least a kernel must read + write per voxel (copy {}, advect {}; wind {}; overflow {} per pass;\n\
         marching cubes {} + what it wrote: 8 per active cell, {} per triangle; a step the sum). \"of copy\": effective bandwidth over the copy's.\n",
        loam_bench::copy_bytes_per_voxel(),
        bpv(Stage::Advect { k: loam_core::Reach::ONE }),
        bpv(Stage::Wind),
        bpv(Stage::Overflow(loam_core::Heuristic::PushUp)),
        loam_bench::bytes::mass_bytes(),
        3 * vertex,
    )
}

/// The table as JSON.
pub fn json(report: &KernelReport, adapter: &str) -> serde_json::Value {
    serde_json::json!({
        "adapter": adapter,
        "build": build_profile(),
        "size": report.size,
        "time_source": report.source.short(),
        "reps": report.reps,
        "kernels": report.rows.iter().map(|r| serde_json::json!({
            "name": r.name,
            "ms": r.ms,
            "bytes_per_voxel": r.bytes_per_voxel,
            "gb_per_s": r.gb_per_s,
            "fraction_of_copy": r.fraction_of_copy,
            "multiple_of_copy": r.copies,
            "note": r.note,
        })).collect::<Vec<_>>(),
    })
}

/// Runs `loam bench`.
pub fn run(args: BenchArgs) -> AppResult<()> {
    if !(1..=1024).contains(&args.size) {
        return Err(AppError::input(format!("--size {} must be in 1..=1024", args.size)));
    }
    if !(1..=1000).contains(&args.reps) {
        return Err(AppError::input(format!("--reps {} must be in 1..=1000", args.reps)));
    }
    if let Some(p) = &args.json {
        check_writable("json", p)?;
    }
    let gpu = Gpu::open()?;
    let adapter = gpu.ctx.adapter_line();
    let progress = Progress::new("bench", 1);
    progress.note(&format!("timing copy, advection, wind, overflow, a step and marching cubes at {}^3 on {adapter}", args.size));
    let n = args.size;
    let report = loam_bench::measure_kernels(&gpu.ctx.device, &gpu.ctx.queue, &gpu.pipelines, [n, n, n], args.reps)?;
    progress.finish();
    print!("{}", table(&report, &adapter));
    if let Some(p) = &args.json {
        let bytes = serde_json::to_vec_pretty(&json(&report, &adapter)).map_err(AppError::run)?;
        loam_core::npy::write_atomic(p, &bytes).map_err(AppError::run)?;
    }
    Ok(())
}
