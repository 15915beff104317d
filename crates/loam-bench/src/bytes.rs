//! The byte model: bytes a kernel must minimally read + write per voxel, with every texel read
//! once and written once (neighbour reads served from cache). Texel sizes come from the
//! simulation's texture formats, so the model follows the storage.
//!
//! | kernel | reads | writes | bytes/voxel |
//! |---|---|---|---|
//! | `loam.copy` | mass 4 + velocity 16 | mass 4 + velocity 16 | 40 |
//! | `loam.advect.kN` | mass 4 + velocity 16 | mass 4 + velocity 16 | 40 |
//! | `loam.wind` | mass 4 + velocity 16 | velocity 16 | 36 |
//! | `loam.overflow.hN` | mass 4 | mass 4 | 8 |
//! | a step | the sum of its kernels' | | |
//! | marching cubes (4 passes) | mass 4 | 8 per active cell + 3 × 32 per triangle + 16, over the voxels | 4 + written / voxels |
//!
//! A kernel's *fraction of copy* is its effective bandwidth (bytes/voxel × voxels / time)
//! divided by the copy's on the same grid and adapter: 1.0 means it moves its minimal bytes as
//! fast as a copy does.

use loam_core::gpu::pipelines::{MASS_FORMAT, VELOCITY_FORMAT};
use loam_core::plan::{step_plan, Stage};
use loam_core::surface::{SurfaceCounts, SurfaceVertex};
use loam_core::SimParams;

/// Bytes of one texel of `format` (the simulation's formats are all uncompressed).
fn texel_bytes(format: wgpu::TextureFormat) -> u64 {
    format.block_copy_size(None).expect("an uncompressed colour format") as u64
}

/// Bytes of one mass texel.
pub fn mass_bytes() -> u64 {
    texel_bytes(MASS_FORMAT)
}

/// Bytes of one velocity texel.
pub fn velocity_bytes() -> u64 {
    texel_bytes(VELOCITY_FORMAT)
}

/// Bytes the copy kernel reads and writes per voxel: mass and velocity, both ways.
pub fn copy_bytes_per_voxel() -> u64 {
    2 * (mass_bytes() + velocity_bytes())
}

/// Bytes `stage` must minimally read + write per voxel.
pub fn bytes_per_voxel(stage: Stage) -> u64 {
    let (m, v) = (mass_bytes(), velocity_bytes());
    match stage {
        Stage::Advect { .. } => 2 * (m + v),
        Stage::Wind => m + 2 * v,
        // Flux: mass and velocity in, the flux texel out; apply: those and the flux in, mass
        // and velocity out.
        Stage::Slope => (m + v + texel_bytes(loam_core::gpu::pipelines::FLUX_FORMAT)) * 2 + m + v,
        Stage::Overflow(_) => 2 * m,
    }
}

/// Bytes a whole step with `params` must minimally move per voxel.
pub fn step_bytes_per_voxel(params: &SimParams) -> u64 {
    step_plan(params).into_iter().map(bytes_per_voxel).sum()
}

/// Bytes per voxel that a marching-cubes extraction must minimally move: the mass read once
/// plus what it wrote — 8 per active cell, 3 vertices of `size_of::<SurfaceVertex>()` per
/// triangle and the 16-byte indirect arguments — over the voxels.
pub fn extract_bytes_per_voxel(counts: &SurfaceCounts, voxels: f64) -> f64 {
    let vertex = std::mem::size_of::<SurfaceVertex>() as f64;
    mass_bytes() as f64 + (8.0 * counts.active_cells as f64 + 3.0 * vertex * counts.triangles as f64 + 16.0) / voxels
}

#[cfg(test)]
mod tests {
    use super::*;
    use loam_core::Heuristic;

    #[test]
    fn texel_sizes_match_the_host_state() {
        let s = loam_core::State::new([1, 1, 1]).unwrap();
        assert_eq!(mass_bytes() as usize, std::mem::size_of_val(&s.mass[0]));
        assert_eq!(velocity_bytes() as usize, std::mem::size_of_val(&s.velocity[0]));
        assert_eq!(copy_bytes_per_voxel(), 40);
    }

    #[test]
    fn byte_model_sums_the_plan() {
        assert_eq!(step_bytes_per_voxel(&SimParams::seed()), 40 + 4 * 8);
        let p = SimParams { wind: [1.0, 0.0, 0.0], passes: 2, ..SimParams::seed() };
        assert_eq!(step_bytes_per_voxel(&p), 40 + 36 + 2 * 8);
        // The sand model's slope: flux (20 in, 16 out) and apply (20 + 16 in, 20 out).
        assert_eq!(step_bytes_per_voxel(&SimParams::default()), 40 + 92 + 4 * 8);
        assert_eq!(bytes_per_voxel(Stage::Overflow(Heuristic::Spread)), 8);
    }
}
