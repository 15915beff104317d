//! `loam mesh`: the soil surface of a `.npy` density by marching cubes, written as OBJ or PLY.

use std::path::{Path, PathBuf};

use loam_core::npy;
use loam_core::surface::{cpu, Mesh, Surface, SurfacePipelines, DEFAULT_ISO, WELD_TOLERANCE};
use loam_core::{SimParams, State, World};

use crate::error::{AppError, AppResult};
use crate::sim::{Backend, Gpu};
use crate::simulate::check_writable;

/// Arguments of `loam mesh`.
#[derive(Debug, clap::Args)]
pub struct MeshArgs {
    /// Density, float32/float64 .npy of shape (X, Y, Z), fractions of capacity, y up.
    #[arg(long)]
    pub density: PathBuf,
    /// Iso value: the surface where the density crosses it (inside iff density > iso).
    #[arg(long, default_value_t = DEFAULT_ISO, allow_negative_numbers = true)]
    pub iso: f32,
    /// Output mesh: .obj (text) or .ply (binary little endian), voxel units along the array's axes.
    #[arg(long)]
    pub out: PathBuf,
    /// Where to run marching cubes.
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
}

fn format_of(path: &Path) -> AppResult<Format> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("obj") => Ok(Format::Obj),
        Some("ply") => Ok(Format::Ply),
        _ => Err(AppError::input(format!("--out {}: unknown mesh format; use a .obj or .ply file name", path.display()))),
    }
}

/// Runs `loam mesh`.
pub fn run(args: MeshArgs) -> AppResult<()> {
    check_writable("out", &args.out)?;
    let format = format_of(&args.out)?;
    if !args.iso.is_finite() {
        return Err(AppError::input(format!("--iso {} is not finite", args.iso)));
    }
    let path = &args.density;
    let a = crate::files::read_npy(path)?;
    let (size, density) = npy::density_from_npy(path, &a)?;
    // The GPU reads mass in fixed point: both backends mesh the same rounded densities.
    let state = State::from_densities(size, &density).map_err(|e| AppError::core_at(path.display(), e))?;
    let rounded = state.densities();
    let max = rounded.iter().copied().fold(0.0f32, f32::max);
    if max <= 0.0 {
        return Err(AppError::input(format!("{}: the density is 0 everywhere: there is no surface", path.display())));
    }
    if !(args.iso > 0.0 && args.iso < max) {
        return Err(AppError::input(format!("--iso {} must lie in (0, {max}), between 0 and the largest density", args.iso)));
    }

    let (mesh, active, adapter) = match args.backend {
        Backend::Gpu => {
            let gpu = Gpu::open()?;
            let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);
            let world = World::new(device, queue, gpu.pipelines.clone(), &state, SimParams::default())?;
            let pipelines = SurfacePipelines::new(device, world.texture_layout());
            let mut surface = Surface::new(device, size, 1 << 16)?;
            let counts = loam_core::gpu::device::validated(device, || {
                surface.extract_checked(&pipelines, device, queue, world.mass_view(), args.iso)
            })??;
            let mesh = surface.read_mesh(device, queue)?;
            (mesh, counts.active_cells as usize, gpu.ctx.adapter_line())
        }
        Backend::Cpu => {
            let active = cpu::classify(&rounded, size, args.iso).len();
            (cpu::marching_cubes(&rounded, size, args.iso), active, "cpu reference (loam-core::surface::cpu)".to_string())
        }
    };
    write(&mesh, format, &args.out)?;
    let cells: u64 = size.iter().map(|&d| d as u64 + 1).product();
    eprintln!(
        "loam mesh: {} triangles | area {:.3} voxels^2 | volume {:.3} voxels^3 | {active} of {cells} cells active | iso {} | {adapter}",
        mesh.triangle_count(),
        mesh.area(),
        mesh.volume(),
        args.iso
    );
    Ok(())
}

fn write(mesh: &Mesh, format: Format, out: &Path) -> AppResult<()> {
    let welded = mesh.weld(WELD_TOLERANCE);
    let bytes = match format {
        Format::Obj => welded.encode_obj(),
        Format::Ply => welded.encode_ply(),
    };
    crate::files::write_atomic(out, &bytes)
}
