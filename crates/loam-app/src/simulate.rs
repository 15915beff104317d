//! `loam simulate`: runs a simulation from a `.npy` density (and velocity) or a scene, writes
//! the final fields and per-step statistics.

use std::path::PathBuf;

use loam_core::npy;
use loam_core::{SimParams, State};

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
    #[arg(long, conflicts_with = "scene")]
    pub density: Option<PathBuf>,
    /// Initial velocity, .npy of shape (X, Y, Z, 3), voxels per second.
    #[arg(long, requires = "density")]
    pub velocity: Option<PathBuf>,
    /// Rock, .npy of shape (X, Y, Z) like the density: bool, uint8 or float32, non-zero is rock.
    /// The density must be 0 wherever it is rock.
    #[arg(long, requires = "density")]
    pub solid: Option<PathBuf>,
    /// A built-in scene (drop, column, dunes, blob, hourglass, silo, terrain) or a scene .toml file.
    #[arg(long)]
    pub scene: Option<String>,
    /// Steps to run (default: the scene's; with --density, 100 for simulate and 0 for render).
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
    /// Per-step statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

/// A starting point: state, parameters, steps and the scene's name (when from a scene).
pub struct Initial {
    /// The initial state.
    pub state: State,
    /// Parameters, the flags applied.
    pub params: SimParams,
    /// Steps to run.
    pub steps: u32,
    /// The scene's name, when from a scene.
    pub scene: Option<String>,
    /// Sources and sinks (a scene's).
    pub exchange: loam_core::Exchange,
    /// Bodies (a scene's).
    pub bodies: Vec<loam_core::Body>,
}

/// The initial state, parameters and steps; `density_steps` is the step count for a `.npy`
/// density without `--steps`.
pub fn initial(input: &InputArgs, flags: &ParamArgs, density_steps: u32) -> AppResult<Initial> {
    let (state, mut params, default_steps, scene, exchange, bodies) = match (&input.density, &input.scene) {
        (Some(path), _) => {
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
            (state, SimParams::default(), density_steps, None, loam_core::Exchange::default(), Vec::new())
        }
        (None, Some(name)) => {
            let s = scene::load(name)?;
            (s.state, s.params, s.steps, Some(s.name), s.exchange, s.bodies)
        }
        (None, None) => return Err(AppError::input("give --density IN.npy or --scene NAME|FILE")),
    };
    flags.apply(&mut params)?;
    // The sources' units a step follow dt: checked again under the flags' parameters.
    exchange.strokes(state.size(), state.solid(), &params)?;
    Ok(Initial { state, params, steps: input.steps.unwrap_or(default_steps), scene, exchange, bodies })
}

/// Called after each step with the step number and the simulation.
type EachStep<'a> = &'a mut dyn FnMut(u32, &Sim) -> AppResult<()>;

/// Runs `steps` steps, one chunk at a time under a progress bar when the run is long and stderr
/// is a terminal; `each` (when given) runs after every single step.
fn run_steps(sim: &mut Sim, steps: u32, mut each: Option<EachStep>) -> AppResult<()> {
    let bar = crate::progress::bar(u64::from(steps), "steps", steps >= 500 || (each.is_some() && steps >= 50));
    let chunk = if each.is_some() { 1 } else { (steps / 100).max(1) };
    let mut done = 0;
    while done < steps {
        let n = chunk.min(steps - done);
        sim.step(n);
        done += n;
        if let Some(f) = each.as_deref_mut() {
            f(done, sim)?;
        } else if !bar.is_hidden() {
            sim.wait()?;
        }
        bar.set_position(u64::from(done));
    }
    bar.finish_and_clear();
    Ok(())
}

/// Runs `loam simulate`.
pub fn run(args: SimulateArgs) -> AppResult<()> {
    for (flag, path) in [("out-density", &args.out_density), ("out-velocity", &args.out_velocity), ("out-solid", &args.out_solid), ("stats", &args.stats)] {
        if let Some(p) = path {
            check_writable(flag, p)?;
        }
    }
    let Initial { state, params, steps, scene: scene_name, exchange, bodies } = initial(&args.input, &args.params, 100)?;
    let gpu = match args.backend {
        Backend::Gpu => Some(Gpu::open()?),
        Backend::Cpu => None,
    };
    let mut sim = Sim::new(gpu.as_ref(), &state, params)?;
    sim.set_exchange(exchange)?;
    sim.set_bodies(&bodies)?;
    let with_bodies = !bodies.is_empty();
    let mut rows = Vec::new();
    let mut record = |step: u32, sim: &Sim| -> AppResult<()> {
        let s = sim.state()?.stats();
        let ex = sim.exchanged()?;
        let mut row = serde_json::json!({
            "step": step,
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
    run_steps(&mut sim, steps, if args.stats.is_some() { Some(&mut record) } else { None })?;
    let last = sim.state()?;
    let size = last.size();
    let dims = [size[0] as usize, size[1] as usize, size[2] as usize];
    // Encode everything first, then write: an error leaves no partial set of outputs.
    let mut outputs: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(p) = &args.out_density {
        let d: Vec<[f32; 1]> = last.densities().into_iter().map(|v| [v]).collect();
        outputs.push((p.clone(), npy::encode_npy(&dims, &npy::field_to_npy(size, &d))));
    }
    if let Some(p) = &args.out_velocity {
        outputs.push((p.clone(), npy::encode_npy(&[dims[0], dims[1], dims[2], 3], &npy::field_to_npy(size, &last.velocities()))));
    }
    if let Some(p) = &args.out_solid {
        let flags: Vec<[f32; 1]> = last.solid().flags().into_iter().map(|f| [f as u8 as f32]).collect();
        let bytes: Vec<u8> = npy::field_to_npy(size, &flags).into_iter().map(|v| v as u8).collect();
        outputs.push((p.clone(), npy::encode_npy_u8(&dims, &bytes)));
    }
    if let Some(p) = &args.stats {
        let doc = serde_json::json!({
            "adapter": sim.adapter(),
            "backend": sim.backend_name(),
            "scene": scene_name,
            "mass_units_per_voxel": loam_core::units::MASS_ONE,
            "initial_mass_units": state.total_mass(),
            "rock_voxels": state.solid().count(),
            "steps": rows,
        });
        outputs.push((p.clone(), serde_json::to_vec_pretty(&doc)?));
    }
    for (p, bytes) in outputs {
        files::write_atomic(&p, &bytes)?;
    }
    let s = last.stats();
    let ex = sim.exchanged()?;
    let books = if ex == loam_core::Exchanged::default() { String::new() } else { format!(", poured {}, drained {}", ex.poured, ex.drained) };
    eprintln!(
        "loam: {steps} steps on {} | mass {:.4} voxels ({} units, start {}{books}) | overflowed {} | max density {:.3} | max speed {:.2} voxels/s",
        sim.adapter(),
        s.mass,
        s.mass_units,
        state.total_mass(),
        s.overflowed_voxels,
        s.max_density,
        s.max_speed
    );
    Ok(())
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
