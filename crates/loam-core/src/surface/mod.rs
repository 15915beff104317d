//! The soil surface: marching cubes over the density field (Lorensen & Cline 1987), on the GPU
//! ([`gpu::Surface`], straight into a vertex buffer and an indirect draw) and on the CPU
//! ([`cpu::marching_cubes`], the reference), sharing one case table ([`tables`]).
//!
//! Conventions, the same on both sides:
//! - The density sample of voxel (i, j, k) sits at (i, j, k); positions are in voxel units.
//! - Cells run from -1 to `size - 1` along each axis and samples outside the grid are 0, so a
//!   pile touching the walls is closed (at half a voxel outside the outermost samples).
//! - A sample is inside the soil iff `density > iso` (ties are outside, in every cell).
//! - Vertices are linearly interpolated on cell edges, always from the edge's lower corner, so
//!   both cells sharing an edge compute the same bits; normals are the central-difference
//!   density gradient, interpolated along the edge, negated and normalised (pointing out of
//!   the soil). Where that gradient vanishes the normal is the edge's direction out of the soil.
//! - Output: a non-indexed triangle list of [`SurfaceVertex`], counter-clockwise seen from
//!   outside the soil.
//!
//! ```no_run
//! # fn main() -> loam_core::Result<()> {
//! use loam_core::surface::{Surface, SurfacePipelines};
//! # let gpu = loam_core::create_device_from_env()?;
//! # let pipelines = std::sync::Arc::new(loam_core::SimPipelines::new(&gpu.device));
//! # let state = loam_core::State::new([32, 32, 32])?;
//! # let world = loam_core::World::new(&gpu.device, &gpu.queue, pipelines, &state, Default::default())?;
//! let mc = SurfacePipelines::new(&gpu.device, world.texture_layout()); // once per device
//! let mut surface = Surface::new(&gpu.device, world.size(), 1 << 16)?;  // once per world
//! // Each frame, into the renderer's encoder; draw with draw_indirect(surface.indirect_buffer(), 0).
//! let mut encoder = gpu.device.create_command_encoder(&Default::default());
//! surface.encode_extract(&mc, &gpu.device, &mut encoder, world.mass_view(), 0.5);
//! gpu.queue.submit([encoder.finish()]);
//! // Now and then: has the buffer been big enough? Grows it when not (see Surface docs).
//! surface.ensure_capacity(&gpu.device, &gpu.queue)?;
//! # Ok(()) }
//! ```

use std::path::Path;

pub mod cpu;
pub mod gpu;
pub mod tables;
mod welded;

pub use gpu::{Surface, SurfaceCounts, SurfacePipelines, SurfaceUniforms};
pub use welded::{EdgeReport, IndexedMesh};

/// The iso value used when none is given: half a voxel's capacity.
pub const DEFAULT_ISO: f32 = 0.5;

/// Distance under which [`Mesh::write_obj`] and [`Mesh::write_ply`] merge vertices.
pub const WELD_TOLERANCE: f32 = 1e-5;

/// The surface of the rock: marching cubes at [`DEFAULT_ISO`] over its flags (1 in rock, 0
/// elsewhere), on the CPU. Rock is static, so a host meshes it once, when it is set, and draws
/// it beside the sand's surface in a colour of its own. Empty without rock.
pub fn rock_mesh(solid: &crate::Solid) -> Mesh {
    if solid.is_empty() {
        return Mesh::default();
    }
    let density: Vec<f32> = solid.flags().into_iter().map(|f| if f { 1.0 } else { 0.0 }).collect();
    cpu::marching_cubes(&density, solid.size(), DEFAULT_ISO)
}

/// The surface of a body's voxels (the voxels whose centre lies inside it), as [`rock_mesh`]
/// meshes rock: marching cubes over a box around the body, in grid coordinates. Bodies move, so
/// a host meshes them each frame it draws (a few thousand voxels each).
pub fn body_mesh(body: &crate::Body) -> Mesh {
    let r = body.shape.bound_radius() + 1.0;
    let lo = body.centre.map(|c| (c - r).floor());
    let size = [0, 1, 2].map(|a| ((body.centre[a] + r).ceil() - lo[a]) as u32 + 1);
    let mut density = Vec::with_capacity(size.iter().map(|&s| s as usize).product());
    for z in 0..size[2] {
        for y in 0..size[1] {
            for x in 0..size[0] {
                let p = [lo[0] + x as f32 + 0.5, lo[1] + y as f32 + 0.5, lo[2] + z as f32 + 0.5];
                density.push(if body.contains(p) { 1.0 } else { 0.0 });
            }
        }
    }
    let mut mesh = cpu::marching_cubes(&density, size, DEFAULT_ISO);
    for v in &mut mesh.vertices {
        for (p, o) in v.position.iter_mut().zip(lo) {
            *p += o;
        }
    }
    mesh
}

/// One vertex of the surface, as the GPU writes it (32 bytes).
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SurfaceVertex {
    /// Position in voxel units (voxel (i, j, k)'s sample at (i, j, k)); w = 1.
    pub position: [f32; 4],
    /// Unit normal pointing out of the soil (toward lower density); w = 0.
    pub normal: [f32; 4],
}

impl SurfaceVertex {
    /// The position's x, y, z.
    pub fn xyz(&self) -> [f32; 3] {
        [self.position[0], self.position[1], self.position[2]]
    }

    /// The normal's x, y, z.
    pub fn normal_xyz(&self) -> [f32; 3] {
        [self.normal[0], self.normal[1], self.normal[2]]
    }
}

/// A triangle soup: three vertices per triangle, counter-clockwise seen from outside the soil.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertices, three per triangle.
    pub vertices: Vec<SurfaceVertex>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn f64x3(p: [f32; 3]) -> [f64; 3] {
    p.map(|v| v as f64)
}

/// Area of triangles given by corner positions.
fn area_of<'a>(tris: impl Iterator<Item = [[f32; 3]; 3]> + 'a) -> f64 {
    tris.map(|[a, b, c]| {
        let (a, b, c) = (f64x3(a), f64x3(b), f64x3(c));
        let n = cross(sub(b, a), sub(c, a));
        0.5 * dot(n, n).sqrt()
    })
    .sum()
}

/// Signed enclosed volume (divergence theorem) relative to `origin`.
fn volume_of<'a>(tris: impl Iterator<Item = [[f32; 3]; 3]> + 'a, origin: [f64; 3]) -> f64 {
    tris.map(|[a, b, c]| {
        let (a, b, c) = (sub(f64x3(a), origin), sub(f64x3(b), origin), sub(f64x3(c), origin));
        dot(a, cross(b, c)) / 6.0
    })
    .sum()
}

fn bounds_of(points: impl Iterator<Item = [f32; 3]>) -> Option<([f32; 3], [f32; 3])> {
    points.fold(None, |acc, p| {
        Some(match acc {
            None => (p, p),
            Some((lo, hi)) => ([0, 1, 2].map(|a| lo[a].min(p[a])), [0, 1, 2].map(|a| hi[a].max(p[a]))),
        })
    })
}

fn centre(b: Option<([f32; 3], [f32; 3])>) -> [f64; 3] {
    b.map(|(lo, hi)| [0, 1, 2].map(|a| (lo[a] as f64 + hi[a] as f64) / 2.0)).unwrap_or([0.0; 3])
}

fn cmp3(a: &[f32; 3], b: &[f32; 3]) -> std::cmp::Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])).then(a[2].total_cmp(&b[2]))
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.vertices.len() / 3
    }

    /// Corner positions of each triangle.
    pub fn triangles(&self) -> impl Iterator<Item = [[f32; 3]; 3]> + '_ {
        self.vertices.chunks_exact(3).map(|t| [t[0].xyz(), t[1].xyz(), t[2].xyz()])
    }

    /// Total area in square voxels.
    pub fn area(&self) -> f64 {
        area_of(self.triangles())
    }

    /// Enclosed volume in cubic voxels by the divergence theorem (positive for a closed surface
    /// oriented counter-clockwise from outside).
    pub fn volume(&self) -> f64 {
        volume_of(self.triangles(), centre(self.bounds()))
    }

    /// Smallest and largest corner of the positions, `None` when empty.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        bounds_of(self.vertices.iter().map(SurfaceVertex::xyz))
    }

    /// Vertices with a NaN or infinite component, or a normal that is not unit length (1e-3), or
    /// a w other than 1 (position) or 0 (normal).
    pub fn invalid_vertices(&self) -> usize {
        self.vertices
            .iter()
            .filter(|v| {
                let finite = v.position.iter().chain(&v.normal).all(|c| c.is_finite());
                let n = f64x3(v.normal_xyz());
                !finite || (dot(n, n).sqrt() - 1.0).abs() > 1e-3 || v.position[3] != 1.0 || v.normal[3] != 0.0
            })
            .count()
    }

    /// The same triangles in a canonical order, to compare meshes whose triangles came out in
    /// different orders (the GPU appends with atomics): each triangle is rotated (keeping its
    /// winding) so that its smallest position comes first, then triangles are sorted.
    pub fn canonical(&self) -> Mesh {
        let mut tris: Vec<[SurfaceVertex; 3]> = self
            .vertices
            .chunks_exact(3)
            .map(|t| {
                let first = (0..3).min_by(|&i, &j| cmp3(&t[i].xyz(), &t[j].xyz())).unwrap_or(0);
                [t[first], t[(first + 1) % 3], t[(first + 2) % 3]]
            })
            .collect();
        tris.sort_by(|a, b| {
            cmp3(&a[0].xyz(), &b[0].xyz()).then(cmp3(&a[1].xyz(), &b[1].xyz())).then(cmp3(&a[2].xyz(), &b[2].xyz()))
        });
        Mesh { vertices: tris.into_iter().flatten().collect() }
    }

    /// Writes the mesh as Wavefront OBJ text (welded at [`WELD_TOLERANCE`], with normals),
    /// atomically.
    pub fn write_obj(&self, path: &Path) -> crate::Result<()> {
        self.weld(WELD_TOLERANCE).write_obj(path)
    }

    /// Writes the mesh as binary little-endian PLY (welded at [`WELD_TOLERANCE`], with
    /// normals), atomically.
    pub fn write_ply(&self, path: &Path) -> crate::Result<()> {
        self.weld(WELD_TOLERANCE).write_ply(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(p: [f32; 3]) -> SurfaceVertex {
        SurfaceVertex { position: [p[0], p[1], p[2], 1.0], normal: [0.0, 0.0, 1.0, 0.0] }
    }

    /// A unit cube [0,1]^3 as 12 triangles, counter-clockwise from outside.
    pub(super) fn cube() -> Mesh {
        let c = |i: usize| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32];
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut vertices = Vec::new();
        for q in quads {
            for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                vertices.extend(t.map(|i| v(c(i))));
            }
        }
        Mesh { vertices }
    }

    #[test]
    fn canonical_ignores_order_and_rotation() {
        let m = cube();
        let mut shuffled = m.clone();
        shuffled.vertices.reverse();
        // Reversal flips winding; rotate each triangle back to its original winding.
        for t in shuffled.vertices.chunks_exact_mut(3) {
            t.swap(0, 2);
            t.rotate_left(1);
        }
        assert_eq!(m.canonical(), shuffled.canonical());
    }
}
