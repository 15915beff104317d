//! Welding a [`Mesh`] into an [`IndexedMesh`] (shared vertices), its edge checks
//! (watertightness, Euler characteristic) and its OBJ and PLY encodings.

use std::collections::HashMap;
use std::path::Path;

use super::{area_of, bounds_of, centre, volume_of, Mesh, SurfaceVertex};

impl Mesh {
    /// Merges vertices closer than `tolerance` (exact matches when `tolerance` is 0) into an
    /// indexed mesh, dropping triangles that collapse (two corners merged).
    pub fn weld(&self, tolerance: f32) -> IndexedMesh {
        let tol = tolerance.max(0.0);
        let mut out = IndexedMesh::default();
        let key = |p: [f32; 3]| -> [i64; 3] {
            if tol > 0.0 {
                p.map(|v| (v / tol).floor() as i64)
            } else {
                // Exact: the bits, with -0 folded onto +0.
                p.map(|v| (v + 0.0).to_bits() as i64)
            }
        };
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut index_of = |v: &SurfaceVertex, out: &mut IndexedMesh| -> u32 {
            let p = v.xyz();
            let k = key(p);
            if tol > 0.0 {
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                                for &i in list {
                                    let q = out.positions[i as usize];
                                    if (0..3).all(|a| (q[a] - p[a]).abs() <= tol) {
                                        return i;
                                    }
                                }
                            }
                        }
                    }
                }
            } else if let Some(list) = grid.get(&k) {
                return list[0];
            }
            let i = out.positions.len() as u32;
            out.positions.push(p);
            out.normals.push(v.normal_xyz());
            grid.entry(k).or_default().push(i);
            i
        };
        for t in self.vertices.chunks_exact(3) {
            let tri = [index_of(&t[0], &mut out), index_of(&t[1], &mut out), index_of(&t[2], &mut out)];
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                out.collapsed += 1;
            } else {
                out.triangles.push(tri);
            }
        }
        out
    }
}

/// Edge statistics of an indexed mesh.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct EdgeReport {
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges in exactly one triangle (holes).
    pub boundary: usize,
    /// Edges in more than two triangles.
    pub non_manifold: usize,
    /// Edges in two triangles that traverse it the same way (inconsistent winding).
    pub misoriented: usize,
}

/// A welded mesh: shared vertices and index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IndexedMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (of the first merged vertex).
    pub normals: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Triangles dropped by welding because two of their corners merged.
    pub collapsed: usize,
}

impl IndexedMesh {
    fn tris(&self) -> impl Iterator<Item = [[f32; 3]; 3]> + '_ {
        self.triangles.iter().map(|t| t.map(|i| self.positions[i as usize]))
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        area_of(self.tris())
    }

    /// Enclosed volume (divergence theorem).
    pub fn volume(&self) -> f64 {
        volume_of(self.tris(), centre(bounds_of(self.positions.iter().copied())))
    }

    /// Counts boundary, non-manifold and misoriented edges.
    pub fn edge_report(&self) -> EdgeReport {
        // (low, high) -> (uses, uses going low -> high)
        let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = edges.entry((a.min(b), a.max(b))).or_default();
                e.0 += 1;
                e.1 += (a < b) as u32;
            }
        }
        let mut r = EdgeReport { edges: edges.len(), ..Default::default() };
        for &(uses, forward) in edges.values() {
            match uses {
                1 => r.boundary += 1,
                2 if forward != 1 => r.misoriented += 1,
                2 => {}
                _ => r.non_manifold += 1,
            }
        }
        r
    }

    /// Every edge in exactly two triangles, traversed once each way.
    pub fn is_watertight(&self) -> bool {
        let r = self.edge_report();
        r.boundary == 0 && r.non_manifold == 0 && r.misoriented == 0
    }

    /// V - E + F over the vertices that triangles use (2 per sphere-like component, 0 per torus).
    pub fn euler_characteristic(&self) -> i64 {
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let v = used.iter().filter(|&&u| u).count() as i64;
        v - self.edge_report().edges as i64 + self.triangles.len() as i64
    }

    /// Wavefront OBJ text: `v`, `vn` and `f a//a b//b c//c` lines, voxel units.
    pub fn encode_obj(&self) -> Vec<u8> {
        use std::fmt::Write;
        let mut s = String::with_capacity(self.positions.len() * 60 + self.triangles.len() * 30);
        let _ = writeln!(s, "# loam surface: {} vertices, {} triangles, voxel units", self.positions.len(), self.triangles.len());
        for p in &self.positions {
            let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
        }
        for n in &self.normals {
            let _ = writeln!(s, "vn {} {} {}", n[0], n[1], n[2]);
        }
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| i + 1);
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
        }
        s.into_bytes()
    }

    /// Wavefront OBJ of several meshes, each its own named object and group (`o name`, `g
    /// name`), in one file: the sand's surface and the rock's, say.
    pub fn encode_obj_groups(groups: &[(&str, &IndexedMesh)]) -> Vec<u8> {
        use std::fmt::Write;
        let mut s = String::new();
        let names: Vec<&str> = groups.iter().map(|g| g.0).collect();
        let _ = writeln!(s, "# loam surfaces: {}, voxel units", names.join(", "));
        let mut base = 0;
        for (name, mesh) in groups {
            let _ = writeln!(s, "o {name}\ng {name}");
            for p in &mesh.positions {
                let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
            }
            for n in &mesh.normals {
                let _ = writeln!(s, "vn {} {} {}", n[0], n[1], n[2]);
            }
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|i| i + 1 + base);
                let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
            }
            base += mesh.positions.len() as u32;
        }
        s.into_bytes()
    }

    /// Binary little-endian PLY: float x y z nx ny nz per vertex, a uchar-counted int list per face.
    pub fn encode_ply(&self) -> Vec<u8> {
        let header = format!(
            "ply\nformat binary_little_endian 1.0\ncomment loam surface, voxel units\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
             element face {}\nproperty list uchar int vertex_indices\nend_header\n",
            self.positions.len(),
            self.triangles.len()
        );
        let mut out = Vec::with_capacity(header.len() + self.positions.len() * 24 + self.triangles.len() * 13);
        out.extend_from_slice(header.as_bytes());
        for (p, n) in self.positions.iter().zip(&self.normals) {
            for v in p.iter().chain(n) {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        for t in &self.triangles {
            out.push(3);
            for &i in t {
                out.extend_from_slice(&(i as i32).to_le_bytes());
            }
        }
        out
    }

    /// Writes [`IndexedMesh::encode_obj`] atomically.
    pub fn write_obj(&self, path: &Path) -> crate::Result<()> {
        crate::npy::write_atomic(path, &self.encode_obj())
    }

    /// Writes [`IndexedMesh::encode_ply`] atomically.
    pub fn write_ply(&self, path: &Path) -> crate::Result<()> {
        crate::npy::write_atomic(path, &self.encode_ply())
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::cube;

    #[test]
    fn cube_metrics() {
        let m = cube();
        assert!((m.area() - 6.0).abs() < 1e-12);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        let w = m.weld(0.0);
        assert_eq!(w.positions.len(), 8);
        assert!(w.is_watertight(), "{:?}", w.edge_report());
        assert_eq!(w.euler_characteristic(), 2);
        assert!((w.volume() - 1.0).abs() < 1e-12);
        // Tolerant welding merges a slightly moved copy too.
        let mut moved = m.clone();
        moved.vertices[0].position[0] += 1e-7;
        assert!(moved.weld(1e-5).is_watertight());
        // Dropping a triangle opens three edges; flipping one misorients three.
        let mut open = m.clone();
        open.vertices.truncate(33);
        assert_eq!(open.weld(0.0).edge_report().boundary, 3);
        let mut flipped = m.clone();
        flipped.vertices.swap(0, 1);
        assert_eq!(flipped.weld(0.0).edge_report().misoriented, 3);
    }

    #[test]
    fn obj_and_ply_encodings() {
        let w = cube().weld(0.0);
        let obj = String::from_utf8(w.encode_obj()).unwrap();
        assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 8);
        assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 12);
        let ply = w.encode_ply();
        let end = b"end_header\n";
        let at = ply.windows(end.len()).position(|x| x == end).unwrap() + end.len();
        assert_eq!(ply.len() - at, 8 * 24 + 12 * 13);
    }
}
