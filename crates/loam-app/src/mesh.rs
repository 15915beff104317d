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
    /// Rock, .npy of shape (X, Y, Z) like the density (bool, uint8 or float32; non-zero is
    /// rock): its surface is written as its own object, group `rock` of the .obj (the sand's is
    /// `sand`) or a second .ply file, OUT's name with `-rock` (sand.ply → sand-rock.ply).
    #[arg(long)]
    pub solid: Option<PathBuf>,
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
    let mut state = State::from_densities(size, &density).map_err(|e| AppError::core_at(path.display(), e))?;
    if let Some(spath) = &args.solid {
        let a = crate::files::read_npy(spath)?;
        let flags = npy::solid_from_npy(spath, &a, size)?;
        let solid = loam_core::Solid::from_flags(size, &flags).map_err(|e| AppError::core_at(spath.display(), e))?;
        state.set_solid(solid).map_err(|e| AppError::core_at(spath.display(), e))?;
    }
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
    let rock = loam_core::surface::rock_mesh(state.solid());
    write(&mesh, (!state.solid().is_empty()).then_some(&rock), format, &args.out)?;
    let cells: u64 = size.iter().map(|&d| d as u64 + 1).product();
    eprintln!(
        "loam mesh: {} triangles | area {:.3} voxels^2 | volume {:.3} voxels^3 | {active} of {cells} cells active | iso {} | {adapter}",
        mesh.triangle_count(),
        mesh.area(),
        mesh.volume(),
        args.iso
    );
    if !state.solid().is_empty() {
        let (n, area, volume, voxels) = (rock.triangle_count(), rock.area(), rock.volume(), state.solid().count());
        eprintln!("loam mesh: rock: {n} triangles | area {area:.3} voxels^2 | volume {volume:.3} voxels^3 | {voxels} rock voxels");
    }
    Ok(())
}

/// Writes the sand's mesh, and the rock's when given: a second group of the OBJ, or a second
/// PLY file (`rock_ply_path`). Everything is encoded before anything is written.
fn write(mesh: &Mesh, rock: Option<&Mesh>, format: Format, out: &Path) -> AppResult<()> {
    let welded = mesh.weld(WELD_TOLERANCE);
    let rock = rock.map(|r| r.weld(WELD_TOLERANCE));
    let files = match (format, &rock) {
        (Format::Obj, None) => vec![(out.to_path_buf(), welded.encode_obj())],
        (Format::Obj, Some(r)) => vec![(out.to_path_buf(), loam_core::surface::IndexedMesh::encode_obj_groups(&[("sand", &welded), ("rock", r)]))],
        (Format::Ply, None) => vec![(out.to_path_buf(), welded.encode_ply())],
        (Format::Ply, Some(r)) => vec![(out.to_path_buf(), welded.encode_ply()), (rock_ply_path(out), r.encode_ply())],
    };
    for (path, bytes) in files {
        crate::files::write_atomic(&path, &bytes)?;
    }
    Ok(())
}

/// Where `loam mesh` writes the rock's PLY beside OUT: OUT's stem with `-rock`. (OUT passed
/// `format_of`, so it has a stem; the default only keeps a bare `.ply` from panicking.)
pub fn rock_ply_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    out.with_file_name(format!("{stem}-rock.ply"))
}
