//! CPU reference of `shaders/marching_cubes.wgsl`, shaped like the GPU kernel: `classify` over
//! every cell, then `generate` over the active ones, with the same table, the same edge
//! interpolation and the same tie rule (inside iff `density > iso`).

use super::tables::{tables, CORNERS, EDGE_LOW};
use super::{Mesh, SurfaceVertex};

/// A density field, x fastest; samples outside the grid read as 0.
struct Field<'a> {
    density: &'a [f32],
    size: [i32; 3],
}

impl Field<'_> {
    fn at(&self, p: [i32; 3]) -> f32 {
        if (0..3).any(|a| p[a] < 0 || p[a] >= self.size[a]) {
            return 0.0;
        }
        let [sx, sy, _] = self.size.map(|d| d as usize);
        self.density[p[0] as usize + sx * (p[1] as usize + sy * p[2] as usize)]
    }

    /// Central-difference gradient at sample `p`.
    fn gradient(&self, p: [i32; 3]) -> [f32; 3] {
        let mut g = [0.0; 3];
        for (a, ga) in g.iter_mut().enumerate() {
            let (mut hi, mut lo) = (p, p);
            hi[a] += 1;
            lo[a] -= 1;
            *ga = 0.5 * (self.at(hi) - self.at(lo));
        }
        g
    }
}

fn add(p: [i32; 3], q: [i32; 3]) -> [i32; 3] {
    [p[0] + q[0], p[1] + q[1], p[2] + q[2]]
}

/// Inside the soil iff `d > iso`: a tie (or NaN) is outside, in every cell.
fn inside(d: f32, iso: f32) -> bool {
    d > iso
}

/// The case index of the cell whose lowest corner is `c` (bit set: corner outside).
fn case_of(f: &Field, c: [i32; 3], iso: f32) -> usize {
    let mut case = 0;
    for (i, o) in CORNERS.iter().enumerate() {
        if !inside(f.at(add(c, *o)), iso) {
            case |= 1 << i;
        }
    }
    case
}

/// The vertex on edge `e` of the cell at `c` (as `edge_vertex` in the kernel).
fn edge_vertex(f: &Field, c: [i32; 3], e: usize, iso: f32) -> SurfaceVertex {
    let (corner, axis) = EDGE_LOW[e];
    let lo = add(c, CORNERS[corner]);
    let mut step = [0; 3];
    step[axis] = 1;
    let hi = add(lo, step);
    let (d_lo, d_hi) = (f.at(lo), f.at(hi));
    let t = (iso - d_lo) / (d_hi - d_lo);
    let (g_lo, g_hi) = (f.gradient(lo), f.gradient(hi));
    let mut position = [0.0f32; 4];
    let mut g = [0.0f32; 3];
    for a in 0..3 {
        position[a] = lo[a] as f32 + step[a] as f32 * t;
        g[a] = g_lo[a] + (g_hi[a] - g_lo[a]) * t;
    }
    position[3] = 1.0;
    let len2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    let mut normal = [0.0f32; 4];
    if len2 > 1e-20 {
        let len = len2.sqrt();
        for a in 0..3 {
            normal[a] = -g[a] / len;
        }
    } else {
        // No gradient: the edge's direction from the soil corner to the empty one.
        normal[axis] = if inside(d_hi, iso) { -1.0 } else { 1.0 };
    }
    SurfaceVertex { position, normal }
}

/// Cells that hold surface, as (cell index + 1 per axis, case), in the GPU's packing order:
/// z slowest, x fastest, over cells -1..size.
pub fn classify(density: &[f32], size: [u32; 3], iso: f32) -> Vec<([u32; 3], usize)> {
    check(density, size);
    let f = Field { density, size: size.map(|d| d as i32) };
    let mut active = Vec::new();
    for z in 0..=size[2] {
        for y in 0..=size[1] {
            for x in 0..=size[0] {
                let c = [x as i32 - 1, y as i32 - 1, z as i32 - 1];
                let case = case_of(&f, c, iso);
                if case != 0 && case != 255 {
                    active.push(([x, y, z], case));
                }
            }
        }
    }
    active
}

fn check(density: &[f32], size: [u32; 3]) {
    let n = size.iter().map(|&d| d as usize).product::<usize>();
    assert_eq!(density.len(), n, "density has {} values but the grid {size:?} needs {n}", density.len());
}

/// Extracts the `iso` surface of `density` (x fastest, `size` samples), the reference of
/// [`super::Surface::encode_extract`]. Triangles come in cell order (z, y, x slowest to
/// fastest), each cell's in table order. Panics if `density` does not match `size`.
pub fn marching_cubes(density: &[f32], size: [u32; 3], iso: f32) -> Mesh {
    let f = Field { density, size: size.map(|d| d as i32) };
    let t = tables();
    let mut vertices = Vec::new();
    for (cell, case) in classify(density, size, iso) {
        let c = cell.map(|v| v as i32 - 1);
        for &e in t.triangles[case].iter().take_while(|&&e| e >= 0) {
            vertices.push(edge_vertex(&f, c, e as usize, iso));
        }
    }
    Mesh { vertices }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every one of the 256 cases, alone in a 2x2x2 grid (so the 26 cells around it see many
    /// more): closed, consistently wound, outward, positive volume.
    #[test]
    fn every_case_alone_is_closed() {
        for case in 1..256usize {
            let density: Vec<f32> = (0..8).map(|i| if (case >> i) & 1 == 1 { 0.0 } else { 1.0 }).collect();
            // Corner i of the cell at 0 is sample CORNERS[i]; lay the samples out x fastest.
            let mut grid = vec![0.0; 8];
            for (i, o) in CORNERS.iter().enumerate() {
                grid[(o[0] + 2 * (o[1] + 2 * o[2])) as usize] = density[i];
            }
            let mesh = marching_cubes(&grid, [2, 2, 2], 0.5);
            let welded = mesh.weld(0.0);
            if case == 255 {
                assert!(mesh.vertices.is_empty());
                continue;
            }
            assert!(welded.is_watertight(), "case {case}: {:?}", welded.edge_report());
            assert_eq!(welded.collapsed, 0, "case {case}");
            let soil = (0..8).filter(|i| (case >> i) & 1 == 0).count();
            let volume = mesh.volume();
            assert!(volume > 0.0, "case {case}: volume {volume}");
            // Each soil sample holds an octahedron of volume 1/6 around itself at iso 0.5,
            // plus whatever joins neighbours: never less than that.
            assert!(volume >= soil as f64 / 6.0 - 1e-9, "case {case}: volume {volume}");
            assert_eq!(mesh.invalid_vertices(), 0, "case {case}");
        }
    }

    #[test]
    fn random_fields_are_watertight_and_outward() {
        let mut s = 0x1234_5678_u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..20 {
            let size = [7, 6, 5];
            let density: Vec<f32> = (0..7 * 6 * 5).map(|_| rnd()).collect();
            let mesh = marching_cubes(&density, size, 0.5);
            let w = mesh.weld(0.0);
            assert!(w.is_watertight(), "{:?}", w.edge_report());
            assert!(mesh.volume() > 0.0);
            assert_eq!(mesh.invalid_vertices(), 0);
            // Gradient normals agree with the winding on most triangles.
            let agree = mesh
                .vertices
                .chunks_exact(3)
                .filter(|t| {
                    let [a, b, c] = [t[0].xyz(), t[1].xyz(), t[2].xyz()];
                    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
                    let m: [f32; 3] = [0, 1, 2].map(|k| t[0].normal[k] + t[1].normal[k] + t[2].normal[k]);
                    n[0] * m[0] + n[1] * m[1] + n[2] * m[2] > 0.0
                })
                .count();
            assert!(agree * 10 > mesh.triangle_count() * 8, "{agree} of {}", mesh.triangle_count());
        }
    }

    #[test]
    fn ties_are_outside() {
        // A sample exactly at iso is outside: one voxel at exactly 0.5 gives no surface.
        let mut d = vec![0.0; 27];
        d[13] = 0.5;
        assert!(marching_cubes(&d, [3, 3, 3], 0.5).vertices.is_empty());
        d[13] = 0.5000001;
        assert_eq!(marching_cubes(&d, [3, 3, 3], 0.5).triangle_count(), 8);
    }
}
