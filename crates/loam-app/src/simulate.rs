//! `loam simulate`: runs a simulation from a `.npy` density (and velocity) or a scene, writes
//! the final fields and per-step statistics.

use std::path::PathBuf;

use loam_core::npy;
use loam_core::{SimParams, State};

use crate::error::{AppError, AppResult};
use crate::scene;
use crate::sim::{Backend, Gpu, Sim};

/// Arguments of `loam simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Initial density, float32/float64 .npy of shape (X, Y, Z), fractions of capacity.
    #[arg(long, conflicts_with = "scene")]
    pub density: Option<PathBuf>,
    /// Initial velocity, .npy of shape (X, Y, Z, 3), voxels per second.
    #[arg(long, requires = "density")]
    pub velocity: Option<PathBuf>,
    /// A built-in scene (drop, column, dunes, blob) or a scene .toml file.
    #[arg(long)]
    pub scene: Option<String>,
    /// Steps to run (default: the scene's, or 100).
    #[arg(long)]
    pub steps: Option<u32>,
    /// Time step in seconds [default 1/60, or the scene's].
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f32>,
    /// Gravity in voxels/s^2 along -y [default 9.81, or the scene's].
    #[arg(long, allow_negative_numbers = true)]
    pub gravity: Option<f32>,
    /// Neighbourhood size K: 1, 2 or 3 [default 1].
    #[arg(long)]
    pub k: Option<u32>,
    /// Overflow heuristic 1..4, or a per-pass sequence such as 2,1,2,1 [default 1].
    #[arg(long)]
    pub heuristic: Option<String>,
    /// Overflow passes per step [default 4].
    #[arg(long)]
    pub passes: Option<u32>,
    /// Wind acceleration X,Y,Z in voxels/s^2 [default 0,0,0].
    #[arg(long, allow_negative_numbers = true)]
    pub wind: Option<String>,
    /// Where to run.
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
    /// Final density as .npy (X, Y, Z).
    #[arg(long)]
    pub out_density: Option<PathBuf>,
    /// Final velocity as .npy (X, Y, Z, 3).
    #[arg(long)]
    pub out_velocity: Option<PathBuf>,
    /// Per-step statistics as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

/// Parses "X,Y,Z" into three finite numbers.
pub fn parse_vec3(flag: &str, text: &str) -> AppResult<[f32; 3]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(AppError::input(format!("--{flag} '{text}' must be three numbers X,Y,Z")));
    }
    let mut out = [0f32; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p.parse().map_err(|_| AppError::input(format!("--{flag}: '{p}' is not a number")))?;
        if !o.is_finite() {
            return Err(AppError::input(format!("--{flag}: '{p}' is not finite")));
        }
    }
    Ok(out)
}

/// The initial state, parameters, steps and scene name (when from a scene) from the arguments.
pub fn initial(args: &SimulateArgs) -> AppResult<(State, SimParams, u32, Option<String>)> {
    let (state, mut params, default_steps, scene_name) = match (&args.density, &args.scene) {
        (Some(path), _) => {
            let a = npy::read_npy(path)?;
            let (size, density) = npy::density_from_npy(path, &a)?;
            let mut state = State::from_densities(size, &density).map_err(|e| AppError::input(format!("{}: {e}", path.display())))?;
            if let Some(vpath) = &args.velocity {
                let v = npy::read_npy(vpath)?;
                let vel = npy::velocity_from_npy(vpath, &v, size)?;
                state.set_velocities(&vel).map_err(|e| AppError::input(format!("{}: {e}", vpath.display())))?;
            }
            (state, SimParams::default(), 100, None)
        }
        (None, Some(name)) => {
            let s = scene::load(name)?;
            (s.state, s.params, s.steps, Some(s.name))
        }
        (None, None) => return Err(AppError::input("give --density IN.npy or --scene NAME|FILE")),
    };
    let wind = args.wind.as_deref().map(|w| parse_vec3("wind", w)).transpose()?;
    let overrides = scene::ParamOverrides {
        dt: args.dt,
        gravity: args.gravity,
        k: args.k,
        heuristic: args.heuristic.clone(),
        passes: args.passes,
        wind,
    };
    overrides.apply(&mut params)?;
    Ok((state, params, args.steps.unwrap_or(default_steps), scene_name))
}

/// Runs `loam simulate`.
pub fn run(args: SimulateArgs) -> AppResult<()> {
    for (flag, path) in [("out-density", &args.out_density), ("out-velocity", &args.out_velocity), ("stats", &args.stats)] {
        if let Some(p) = path {
            check_writable(flag, p)?;
        }
    }
    let (state, params, steps, scene_name) = initial(&args)?;
    let gpu = match args.backend {
        Backend::Gpu => Some(Gpu::open()?),
        Backend::Cpu => None,
    };
    let mut sim = Sim::new(gpu.as_ref(), &state, params)?;
    let mut rows = Vec::new();
    if args.stats.is_some() {
        for step in 1..=steps {
            sim.step(1);
            let s = sim.state()?.stats();
            rows.push(serde_json::json!({
                "step": step,
                "mass": s.mass,
                "mass_units": s.mass_units,
                "overflowed_voxels": s.overflowed_voxels,
                "max_density": s.max_density,
                "max_speed": s.max_speed,
            }));
        }
    } else {
        sim.step(steps);
    }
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
    if let Some(p) = &args.stats {
        let doc = serde_json::json!({
            "adapter": sim.adapter(),
            "backend": sim.backend_name(),
            "scene": scene_name,
            "mass_units_per_voxel": loam_core::units::MASS_ONE,
            "initial_mass_units": state.total_mass(),
            "steps": rows,
        });
        outputs.push((p.clone(), serde_json::to_vec_pretty(&doc).map_err(AppError::run)?));
    }
    for (p, bytes) in outputs {
        npy::write_atomic(&p, &bytes).map_err(AppError::run)?;
    }
    let s = last.stats();
    eprintln!(
        "loam: {steps} steps on {} | mass {:.4} voxels ({} units, start {}) | overflowed {} | max density {:.3} | max speed {:.2} voxels/s",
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
