//! `loam simulate`: runs a simulation from a `.npy` density (and velocity) or a scene, writes
//! the final fields and per-step statistics.

use std::path::{Path, PathBuf};

use loam_core::npy;
use loam_core::{SimParams, State, WorldFile};

use crate::error::{AppError, AppResult};
use crate::files;
use crate::params::ParamArgs;
use crate::scene;
use crate::sim::{Backend, Gpu, Sim};

/// Where a simulation starts: a `.npy` density (and velocity) or a scene, and how many steps.
/// Shared by `simulate` and `render`.
#[derive(Debug, clap::Args)]
pub struct InputArgs {
    /// Initial density, float32/float64 .npy of shape (X, Y, Z), fractions of capacity.
    #[arg(long, conflicts_with_all = ["scene", "world"])]
    pub density: Option<PathBuf>,
    /// Initial velocity, .npy of shape (X, Y, Z, 3), voxels per second.
    #[arg(long, requires = "density")]
    pub velocity: Option<PathBuf>,
    /// Rock, .npy of shape (X, Y, Z) like the density: bool, uint8 or float32, non-zero is rock.
    /// The density must be 0 wherever it is rock.
    #[arg(long, requires = "density")]
    pub solid: Option<PathBuf>,
    /// A built-in scene (drop, column, dunes, blob, hourglass, silo, terrain) or a scene .toml file.
    #[arg(long, conflicts_with = "world")]
    pub scene: Option<String>,
    /// A world file (.loam, from --out-world or the sandbox's Save): it goes on from where it
    /// was saved, with its own parameters unless flags override them.
    #[arg(long)]
    pub world: Option<PathBuf>,
    /// Steps to run (default: the scene's; with --density or --world, 100 for simulate and 0 for render).
    #[arg(long)]
    pub steps: Option<u32>,
}

/// Arguments of `loam simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The initial state and step count.
    #[command(flatten)]
    pub input: InputArgs,
    /// Simulation parameters (override the scene's).
    #[command(flatten)]
    pub params: ParamArgs,
    /// Where to run.
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
    /// Final density as .npy (X, Y, Z).
    #[arg(long)]
    pub out_density: Option<PathBuf>,
    /// Final velocity as .npy (X, Y, Z, 3).
    #[arg(long)]
    pub out_velocity: Option<PathBuf>,
    /// The rock as .npy (X, Y, Z), uint8 1 where rock, 0 elsewhere.
    #[arg(long)]
    pub out_solid: Option<PathBuf>,
    /// The final world as a world file (.loam): state, rock, bodies, sources, sinks,
    /// parameters and step count; `--world` goes on from it.
    #[arg(long)]
    pub out_world: Option<PathBuf>,
    /// VTK ImageData (.vti: density, velocity, rock at the voxel centres) into this folder, with
    /// a loam.pvd collection that ParaView opens as a time series (created if missing).
    #[arg(long)]
    pub out_vtk: Option<PathBuf>,
    /// Write the outputs every N steps (and at the start and the end), as numbered files
    /// (d.npy becomes d.000050.npy); the plain names hold the last.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: Option<u32>,
    /// Per-step statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

/// A starting point: the world (a scene's, a .npy's or a world file's, the flags applied),
/// the steps to run and the scene's name (when from a scene).
pub struct Initial {
    /// The world to start from.
    pub world: WorldFile,
    /// Steps to run.
    pub steps: u32,
    /// The scene's name, when from a scene.
    pub scene: Option<String>,
}

/// The initial world and steps; `density_steps` is the step count for a `.npy` density or a
/// world file without `--steps`.
pub fn initial(input: &InputArgs, flags: &ParamArgs, density_steps: u32) -> AppResult<Initial> {
    let (mut world, default_steps, scene) = match (&input.density, &input.scene, &input.world) {
        (Some(path), _, _) => {
            let a = files::read_npy(path)?;
            let (size, density) = npy::density_from_npy(path, &a)?;
            let mut state = State::from_densities(size, &density).map_err(|e| AppError::core_at(path.display(), e))?;
            if let Some(vpath) = &input.velocity {
                let v = files::read_npy(vpath)?;
                let vel = npy::velocity_from_npy(vpath, &v, size)?;
                state.set_velocities(&vel).map_err(|e| AppError::core_at(vpath.display(), e))?;
            }
            if let Some(spath) = &input.solid {
                let a = files::read_npy(spath)?;
                let flags = npy::solid_from_npy(spath, &a, size)?;
                let solid = loam_core::Solid::from_flags(size, &flags).map_err(|e| AppError::core_at(spath.display(), e))?;
                state.set_solid(solid).map_err(|e| AppError::core_at(spath.display(), e))?;
            }
            (fresh(state, SimParams::default()), density_steps, None)
        }
        (None, Some(name), _) => {
            let s = scene::load(name)?;
            let world = WorldFile { exchange: s.exchange, bodies: s.bodies, ..fresh(s.state, s.params) };
            (world, s.steps, Some(s.name))
        }
        (None, None, Some(path)) => (WorldFile::read(path)?, density_steps, None),
        (None, None, None) => return Err(AppError::input("give --density IN.npy, --scene NAME|FILE or --world FILE.loam")),
    };
    flags.apply(&mut world.params)?;
    // The sources' units a step follow dt: checked again under the flags' parameters.
    world.exchange.strokes(world.state.size(), world.state.solid(), &world.params)?;
    Ok(Initial { world, steps: input.steps.unwrap_or(default_steps), scene })
}

/// What was poured and drained since `before` (a world file's counters): the run's own books,
/// so that the start's mass + poured − drained is the mass now.
fn since(now: loam_core::Exchanged, before: loam_core::Exchanged) -> loam_core::Exchanged {
    loam_core::Exchanged { poured: now.poured - before.poured, drained: now.drained - before.drained }
}

/// A world of `state` at step 0, with no bodies, sources or sinks.
fn fresh(state: State, params: SimParams) -> WorldFile {
    WorldFile { state, params, steps: 0, bodies: Vec::new(), exchange: Default::default(), exchanged: Default::default() }
}

/// Called after each step with the step number and the simulation.
type EachStep<'a> = &'a mut dyn FnMut(u32, &Sim) -> AppResult<()>;

/// Runs `steps` steps, one chunk at a time under a progress bar when the run is long and stderr
/// is a terminal; `each` (when given) runs after every single step, `at` after every `every`
/// steps (the chunks end there).
fn run_steps(sim: &mut Sim, steps: u32, mut each: Option<EachStep>, every: Option<(u32, EachStep)>) -> AppResult<()> {
    let bar = crate::progress::bar(u64::from(steps), "steps", steps >= 500 || (each.is_some() && steps >= 50));
    let chunk = if each.is_some() { 1 } else { (steps / 100).max(1) };
    let (every, mut at) = match every {
        Some((n, f)) => (n, Some(f)),
        None => (u32::MAX, None),
    };
    let mut done = 0;
    while done < steps {
        let to_output = every - done % every;
        let n = chunk.min(steps - done).min(to_output);
        sim.step(n);
        done += n;
        if let Some(f) = each.as_deref_mut() {
            f(done, sim)?;
        } else if !bar.is_hidden() {
            sim.wait()?;
        }
        if let Some(f) = at.as_deref_mut().filter(|_| done % every == 0 || done == steps) {
            f(done, sim)?;
        }
        bar.set_position(u64::from(done));
    }
    bar.finish_and_clear();
    Ok(())
}

/// The path of output `path` at `step` of a time series: `d.npy` becomes `d.000050.npy`.
pub fn numbered(path: &Path, step: u64) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.{step:06}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{step:06}"),
    };
    path.with_file_name(name)
}

/// The field outputs of `state` that `args` asks for, encoded, at `step` of a time series
/// (numbered) or at the end (`None`).
fn field_outputs(args: &SimulateArgs, sim: &Sim, state: &State, step: Option<u64>) -> AppResult<Vec<(PathBuf, Vec<u8>)>> {
    let size = state.size();
    let dims = [size[0] as usize, size[1] as usize, size[2] as usize];
    let name = |p: &PathBuf| step.map_or_else(|| p.clone(), |s| numbered(p, s));
    let mut outputs: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(p) = &args.out_density {
        let d: Vec<[f32; 1]> = state.densities().into_iter().map(|v| [v]).collect();
        outputs.push((name(p), npy::encode_npy(&dims, &npy::field_to_npy(size, &d))));
    }
    if let Some(p) = &args.out_velocity {
        outputs.push((name(p), npy::encode_npy(&[dims[0], dims[1], dims[2], 3], &npy::field_to_npy(size, &state.velocities()))));
    }
    if let Some(p) = &args.out_solid {
        let flags: Vec<[f32; 1]> = state.solid().flags().into_iter().map(|f| [f as u8 as f32]).collect();
        let bytes: Vec<u8> = npy::field_to_npy(size, &flags).into_iter().map(|v| v as u8).collect();
        outputs.push((name(p), npy::encode_npy_u8(&dims, &bytes)));
    }
    if let Some(p) = &args.out_world {
        outputs.push((name(p), sim.world_file_of(state)?.to_bytes()));
    }
    Ok(outputs)
}

/// Runs `loam simulate`.
pub fn run(args: SimulateArgs) -> AppResult<()> {
    for (flag, path) in [("out-density", &args.out_density), ("out-velocity", &args.out_velocity), ("out-solid", &args.out_solid), ("out-world", &args.out_world), ("stats", &args.stats)] {
        if let Some(p) = path {
            check_writable(flag, p)?;
        }
    }
    let vtk_dir = args.out_vtk.as_deref().map(crate::vtk::prepare_dir).transpose()?;
    let Initial { world: start, steps, scene: scene_name } = initial(&args.input, &args.params, 100)?;
    let gpu = match args.backend {
        Backend::Gpu => Some(Gpu::open()?),
        Backend::Cpu => None,
    };
    let mut sim = Sim::from_file(gpu.as_ref(), &start)?;
    let first_step = start.steps;
    let with_bodies = !start.bodies.is_empty();
    let mut rows = Vec::new();
    let mut record = |step: u32, sim: &Sim| -> AppResult<()> {
        let s = sim.state()?.stats();
        let ex = since(sim.exchanged()?, start.exchanged);
        let mut row = serde_json::json!({
            "step": first_step + u64::from(step),
            "mass": s.mass,
            "mass_units": s.mass_units,
            "poured_units": ex.poured,
            "drained_units": ex.drained,
            "overflowed_voxels": s.overflowed_voxels,
            "max_density": s.max_density,
            "max_speed": s.max_speed,
        });
        if with_bodies {
            let forces = sim.body_forces()?;
            row["bodies"] = forces.bodies.iter().map(|f| serde_json::json!({"force": f.force, "torque": f.torque})).collect();
        }
        rows.push(row);
        Ok(())
    };
    // A time series: numbered outputs at the start, every N steps and at the end, and the VTK
    // collection that lists them.
    let mut series: Vec<(u64, f64, String)> = Vec::new();
    let dt = start.params.dt as f64;
    let mut output_at = |step: u32, sim: &Sim| -> AppResult<()> {
        let state = sim.state()?;
        let at = first_step + u64::from(step);
        let mut outputs = if args.every.is_some() { field_outputs(&args, sim, &state, Some(at))? } else { Vec::new() };
        if let Some(dir) = &vtk_dir {
            let file = format!("loam.{at:06}.vti");
            outputs.push((dir.join(&file), crate::vtk::image_data(&state)));
            series.push((at, at as f64 * dt, file));
            outputs.push((dir.join("loam.pvd"), crate::vtk::collection(&series)));
        }
        for (p, bytes) in outputs {
            files::write_atomic(&p, &bytes)?;
        }
        Ok(())
    };
    let series_due = args.every.is_some() || vtk_dir.is_some();
    if series_due {
        output_at(0, &sim)?;
    }
    // Without --every, the VTK series is the start and the end.
    let every = series_due.then_some(args.every.unwrap_or(steps.max(1)));
    run_steps(
        &mut sim,
        steps,
        if args.stats.is_some() { Some(&mut record) } else { None },
        every.map(|n| (n, &mut output_at as EachStep)),
    )?;
    let last = sim.state()?;
    // Encode everything first, then write: an error leaves no partial set of outputs.
    let mut outputs = field_outputs(&args, &sim, &last, None)?;
    if let Some(p) = &args.stats {
        let doc = serde_json::json!({
            "adapter": sim.adapter(),
            "backend": sim.backend_name(),
            "scene": scene_name,
            "mass_units_per_voxel": loam_core::units::MASS_ONE,
            "initial_mass_units": start.state.total_mass(),
            "initial_step": first_step,
            "rock_voxels": start.state.solid().count(),
            "steps": rows,
        });
        outputs.push((p.clone(), serde_json::to_vec_pretty(&doc)?));
    }
    for (p, bytes) in outputs {
        files::write_atomic(&p, &bytes)?;
    }
    let s = last.stats();
    let ex = since(sim.exchanged()?, start.exchanged);
    let books = if ex == loam_core::Exchanged::default() { String::new() } else { format!(", poured {}, drained {}", ex.poured, ex.drained) };
    let from = if first_step > 0 { format!(" from step {first_step}") } else { String::new() };
    eprintln!(
        "loam: {steps} steps{from} on {} | mass {:.4} voxels ({} units, start {}{books}) | overflowed {} | max density {:.3} | max speed {:.2} voxels/s",
        sim.adapter(),
        s.mass,
        s.mass_units,
        start.state.total_mass(),
        s.overflowed_voxels,
        s.max_density,
        s.max_speed
    );
    if let Some(note) = shortfall(&start, steps, ex.poured) {
        eprintln!("{note}");
    }
    Ok(())
}

/// A line when the sources poured less than `steps` of their rates ask for: a source fills its
/// voxels only up to capacity, so it pours only as fast as its sand leaves them.
fn shortfall(start: &WorldFile, steps: u32, poured: u64) -> Option<String> {
    let per_step: u64 = start.exchange.sources.iter().map(|s| loam_core::exchange::units_per_step(s.rate, start.params.dt)).sum();
    let asked = per_step.saturating_mul(u64::from(steps));
    (poured < asked).then(|| {
        format!(
            "loam: the sources poured {:.1}% of what their rates ask for ({poured} of {asked} units): a source fills its voxels only up to capacity, so it pours only as fast as its sand leaves them, about the stream's cross-section in voxels × the speed it leaves at (give it a wider region or more speed)",
            100.0 * poured as f64 / asked as f64
        )
    })
}

/// Fails early when an output's folder does not exist, before any work is done.
pub fn check_writable(flag: &str, path: &std::path::Path) -> AppResult<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(AppError::input(format!("--{flag}: folder {} does not exist", dir.display())));
    }
    if path.is_dir() {
        return Err(AppError::input(format!("--{flag}: {} is a folder", path.display())));
    }
    Ok(())
}
