//! Meshes in the surface contract's format: a non-indexed triangle list of [`Vertex`] in a
//! vertex buffer, with its vertex count in a `wgpu::util::DrawIndirectArgs` indirect buffer.
//!
//! The GPU surface extraction (`loam_core::surface`) writes both buffers on the GPU. This module
//! also builds such a mesh on the CPU ([`cpu_surface`], marching tetrahedra over a density field)
//! and uploads it ([`GpuMesh`]), so the renderer can be used, tested and compared without it.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One vertex of the soil surface: the layout of `loam_core::surface::SurfaceVertex`.
/// Position in voxel units (voxel (i, j, k) centred at (i, j, k)), `w = 1`; outward unit normal,
/// `w = 0`. Triangles are counter-clockwise seen from outside.
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position (x, y, z, 1), voxels.
    pub position: [f32; 4],
    /// Outward unit normal (x, y, z, 0).
    pub normal: [f32; 4],
}

impl Vertex {
    /// The vertex buffer layout the renderer's surface pipeline reads.
    pub const LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
    };
}

/// The two buffers of a mesh, wherever they came from: a vertex buffer (`VERTEX` usage) holding a
/// triangle list of [`Vertex`], and an indirect buffer (`INDIRECT` usage) holding
/// `wgpu::util::DrawIndirectArgs` at `indirect_offset`.
#[derive(Copy, Clone, Debug)]
pub struct MeshBuffers<'a> {
    /// Vertices.
    pub vertices: &'a wgpu::Buffer,
    /// Draw arguments.
    pub indirect: &'a wgpu::Buffer,
    /// Byte offset of the draw arguments in `indirect` (a multiple of 4).
    pub indirect_offset: u64,
}

/// A mesh made on the host and uploaded in the contract format. The buffers grow as needed and
/// are reused between uploads.
#[derive(Debug)]
pub struct GpuMesh {
    vertices: wgpu::Buffer,
    indirect: wgpu::Buffer,
    capacity: u64,
    count: u32,
}

impl GpuMesh {
    /// An empty mesh with room for `capacity` vertices.
    pub fn new(device: &wgpu::Device, capacity: u64) -> Self {
        let capacity = capacity.max(3);
        let indirect = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.render.mesh.indirect"),
            size: std::mem::size_of::<wgpu::util::DrawIndirectArgs>() as u64,
            usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { vertices: Self::vertex_buffer(device, capacity), indirect, capacity, count: 0 }
    }

    fn vertex_buffer(device: &wgpu::Device, capacity: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("loam.render.mesh.vertices"),
            size: capacity * std::mem::size_of::<Vertex>() as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A mesh holding `vertices`.
    pub fn from_vertices(device: &wgpu::Device, queue: &wgpu::Queue, vertices: &[Vertex]) -> Self {
        let mut mesh = Self::new(device, vertices.len() as u64);
        mesh.upload(device, queue, vertices);
        mesh
    }

    /// The rock's surface (`loam_core::surface::rock_mesh`, marching cubes of its flags on the
    /// host) uploaded for drawing with [`crate::Renderer::render`]; `None`, with nothing meshed
    /// or allocated, when there is no rock. Rock is static: make it when the rock is set.
    pub fn rock(device: &wgpu::Device, queue: &wgpu::Queue, solid: &loam_core::Solid) -> Option<Self> {
        if solid.is_empty() {
            return None;
        }
        let mesh = loam_core::surface::rock_mesh(solid);
        Some(Self::from_vertices(device, queue, bytemuck::cast_slice(&mesh.vertices)))
    }

    /// Replaces the vertices (a whole number of triangles), growing the buffer if needed.
    pub fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, vertices: &[Vertex]) {
        let n = (vertices.len() / 3 * 3) as u64;
        if n > self.capacity {
            self.capacity = n.next_power_of_two();
            self.vertices = Self::vertex_buffer(device, self.capacity);
        }
        if n > 0 {
            queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&vertices[..n as usize]));
        }
        self.count = n as u32;
        let args = wgpu::util::DrawIndirectArgs { vertex_count: self.count, instance_count: 1, first_vertex: 0, first_instance: 0 };
        queue.write_buffer(&self.indirect, 0, args.as_bytes());
    }

    /// Vertices in the mesh (three per triangle).
    pub fn vertex_count(&self) -> u32 {
        self.count
    }

    /// The buffers, for [`crate::Renderer::render`].
    pub fn buffers(&self) -> MeshBuffers<'_> {
        MeshBuffers { vertices: &self.vertices, indirect: &self.indirect, indirect_offset: 0 }
    }
}

/// Corner `c` of a cell: bit 0 is +x, bit 1 is +y, bit 2 is +z.
const CORNER: [[i32; 3]; 8] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]];
/// Six tetrahedra around the diagonal 0-7: the same split in every cell, so neighbours share
/// their faces' diagonals and the surface has no cracks.
const TETS: [[usize; 4]; 6] = [[0, 1, 3, 7], [0, 3, 2, 7], [0, 2, 6, 7], [0, 6, 4, 7], [0, 4, 5, 7], [0, 5, 1, 7]];

/// The iso-surface `density = iso` of a density field (fractions of capacity, x fastest, as
/// `loam_core::State::densities`) by marching tetrahedra, in the surface contract's format.
/// Outside the grid the density is taken as 0, so the surface is closed at the domain's walls.
/// Normals are the negated, normalised density gradient (central differences), interpolated.
///
/// This is the renderer's host-side mesher: for tests, for frames without the GPU extraction,
/// and as a reference to compare it with.
pub fn cpu_surface(size: [u32; 3], density: &[f32], iso: f32) -> Vec<Vertex> {
    let [sx, sy, sz] = size.map(|d| d as i32);
    assert_eq!(density.len(), (sx * sy * sz) as usize, "density length does not match the grid");
    let d = |x: i32, y: i32, z: i32| -> f32 {
        if x < 0 || y < 0 || z < 0 || x >= sx || y >= sy || z >= sz {
            0.0
        } else {
            density[(x + sx * (y + sy * z)) as usize]
        }
    };
    let grad = |x: i32, y: i32, z: i32| -> Vec3 {
        Vec3::new(d(x + 1, y, z) - d(x - 1, y, z), d(x, y + 1, z) - d(x, y - 1, z), d(x, y, z + 1) - d(x, y, z - 1)) * 0.5
    };
    let mut out = Vec::new();
    let mut values = [0f32; 8];
    for z in -1..sz {
        for y in -1..sy {
            for x in -1..sx {
                let mut inside = 0u32;
                for (c, o) in CORNER.iter().enumerate() {
                    values[c] = d(x + o[0], y + o[1], z + o[2]);
                    inside += (values[c] > iso) as u32;
                }
                if inside == 0 || inside == 8 {
                    continue;
                }
                let point = |c: usize| Vec3::new((x + CORNER[c][0]) as f32, (y + CORNER[c][1]) as f32, (z + CORNER[c][2]) as f32);
                let normal = |c: usize| -grad(x + CORNER[c][0], y + CORNER[c][1], z + CORNER[c][2]);
                // The crossing on edge a-b (a inside, b outside).
                let cross = |a: usize, b: usize| -> (Vec3, Vec3) {
                    let t = ((iso - values[a]) / (values[b] - values[a])).clamp(0.0, 1.0);
                    (point(a).lerp(point(b), t), normal(a).lerp(normal(b), t))
                };
                for tet in TETS {
                    let (ins, outs): (Vec<usize>, Vec<usize>) = tet.iter().partition(|&&c| values[c] > iso);
                    match (ins.len(), outs.len()) {
                        (1, 3) => emit(&mut out, &[cross(ins[0], outs[0]), cross(ins[0], outs[1]), cross(ins[0], outs[2])]),
                        (3, 1) => emit(&mut out, &[cross(ins[0], outs[0]), cross(ins[1], outs[0]), cross(ins[2], outs[0])]),
                        (2, 2) => {
                            let q = [cross(ins[0], outs[0]), cross(ins[0], outs[1]), cross(ins[1], outs[1]), cross(ins[1], outs[0])];
                            emit(&mut out, &[q[0], q[1], q[2]]);
                            emit(&mut out, &[q[0], q[2], q[3]]);
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    out
}

/// Appends one triangle, wound counter-clockwise around its outward normal.
fn emit(out: &mut Vec<Vertex>, tri: &[(Vec3, Vec3); 3]) {
    let face = (tri[1].0 - tri[0].0).cross(tri[2].0 - tri[0].0);
    if face.length_squared() < 1e-12 {
        return;
    }
    let mean_normal = tri[0].1 + tri[1].1 + tri[2].1;
    let order = if face.dot(mean_normal) >= 0.0 { [0, 1, 2] } else { [0, 2, 1] };
    let face_n = face.normalize();
    for i in order {
        let (p, n) = tri[i];
        let n = if n.length_squared() > 1e-12 { n.normalize() } else { face_n };
        out.push(Vertex { position: [p.x, p.y, p.z, 1.0], normal: [n.x, n.y, n.z, 0.0] });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_matches_the_surface_contract() {
        assert_eq!(std::mem::size_of::<Vertex>(), 32);
        assert_eq!(std::mem::offset_of!(Vertex, normal), 16);
        use loam_core::surface::SurfaceVertex;
        assert_eq!(std::mem::size_of::<SurfaceVertex>(), std::mem::size_of::<Vertex>());
        assert_eq!(std::mem::offset_of!(SurfaceVertex, position), std::mem::offset_of!(Vertex, position));
        assert_eq!(std::mem::offset_of!(SurfaceVertex, normal), std::mem::offset_of!(Vertex, normal));
    }

    #[test]
    fn one_full_voxel_gives_a_closed_outward_surface_around_it() {
        let tris = cpu_surface([1, 1, 1], &[1.0], 0.5);
        assert!(!tris.is_empty() && tris.len().is_multiple_of(3));
        let centre = Vec3::ZERO;
        let mut signed_volume = 0.0;
        for t in tris.chunks_exact(3) {
            let p: [Vec3; 3] = std::array::from_fn(|i| Vec3::from_slice(&t[i].position[..3]));
            for v in &p {
                assert!(v.abs().max_element() <= 0.5 + 1e-5, "vertex {v} outside the half-voxel");
            }
            let face = (p[1] - p[0]).cross(p[2] - p[0]);
            // Counter-clockwise from outside: the face normal points away from the centre.
            assert!(face.dot((p[0] + p[1] + p[2]) / 3.0 - centre) > 0.0);
            for v in t {
                let n = Vec3::from_slice(&v.normal[..3]);
                assert!((n.length() - 1.0).abs() < 1e-5);
                assert_eq!((v.position[3], v.normal[3]), (1.0, 0.0));
            }
            signed_volume += p[0].dot(p[1].cross(p[2])) / 6.0;
        }
        // An octahedron-like blob of half-width 0.5: volume between 1/6 and 1.
        assert!(signed_volume > 1.0 / 6.0 - 1e-4 && signed_volume < 1.0, "volume {signed_volume}");
    }

    #[test]
    fn a_full_slab_tops_out_at_the_iso_height() {
        // 4 x 4 x 4 grid, the bottom two layers full: the top face lies at y = 1.5 for iso 0.5.
        let size = [4u32, 4, 4];
        let density: Vec<f32> = (0..64).map(|i| if (i / 4) % 4 < 2 { 1.0 } else { 0.0 }).collect();
        let tris = cpu_surface(size, &density, 0.5);
        let top = tris.iter().map(|v| v.position[1]).fold(f32::MIN, f32::max);
        let bottom = tris.iter().map(|v| v.position[1]).fold(f32::MAX, f32::min);
        assert!((top - 1.5).abs() < 1e-5, "top {top}");
        assert!((bottom + 0.5).abs() < 1e-5, "bottom {bottom}");
        assert!(cpu_surface(size, &[0.0; 64], 0.5).is_empty());
    }
}
