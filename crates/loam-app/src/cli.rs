//! The command line: `loam simulate`, `render`, `mesh`, `report`, `bench` and `sandbox` (what
//! `loam` alone opens). Not in the browser build.

use crate::{bench, mesh, render, report, sandbox, simulate};

use clap::{Parser, Subcommand};

use crate::error::AppError;

/// Loam: real-time sand and soil on a voxel grid (wgpu compute).
#[derive(Debug, Parser)]
#[command(name = "loam", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a simulation from a .npy density or a scene; write fields and statistics.
    Simulate(simulate::SimulateArgs),
    /// Draw one frame of the soil surface headlessly as PNG: a --density as given, a scene after its steps.
    Render(render::RenderArgs),
    /// The soil surface of a .npy density by marching cubes, as OBJ or PLY.
    Mesh(mesh::MeshArgs),
    /// Reproducible reports: thesis tables, accuracy against cost, stability under extreme input.
    Report(report::ReportArgs),
    /// Per-kernel time and fraction of copy bandwidth on the current adapter.
    Bench(bench::BenchArgs),
    /// The desktop sandbox (what `loam` alone opens), with options.
    Sandbox(sandbox::SandboxArgs),
}

/// Parses the command line and runs the command; exits with its status.
pub fn main() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", "/tmp");
    }
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("error,wgpu_hal::gles::egl=off")).init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                std::process::exit(0);
            }
            // One line: clap's first line, without the usage block.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ");
            eprintln!("error: {first}");
            std::process::exit(2);
        }
    };
    let result: Result<(), AppError> = match cli.command {
        Some(Command::Simulate(args)) => simulate::run(args),
        Some(Command::Render(args)) => render::run(args),
        Some(Command::Mesh(args)) => mesh::run(args),
        Some(Command::Report(args)) => report::run(args),
        Some(Command::Bench(args)) => bench::run(args),
        Some(Command::Sandbox(args)) => sandbox::run(args),
        None => sandbox::run(sandbox::SandboxArgs::default()),
    };
    if let Err(e) = result {
        eprintln!("error: {}", e.one_line());
        std::process::exit(e.exit_code());
    }
}
