//! The marching cubes case table, in Bourke's corner and edge numbering — the single source of
//! truth for the CPU reference and the GPU kernel (uploaded as a uniform buffer by
//! [`super::gpu::SurfacePipelines`]).
//!
//! Corners of the cell whose lowest corner is `c`:
//!
//! ```text
//! 0 (0,0,0)  1 (1,0,0)  2 (1,1,0)  3 (0,1,0)  4 (0,0,1)  5 (1,0,1)  6 (1,1,1)  7 (0,1,1)
//! ```
//!
//! Edges: 0 = 0-1, 1 = 1-2, 2 = 2-3, 3 = 3-0, 4 = 4-5, 5 = 5-6, 6 = 6-7, 7 = 7-4, 8 = 0-4,
//! 9 = 1-5, 10 = 2-6, 11 = 3-7. Bit `i` of a case index is set when corner `i` is *outside*
//! the soil (density <= iso), Bourke's convention.
//!
//! The 256 triangle lists are the classic Lorensen–Cline case set, derived here rather than
//! typed in: on each face of the cube the iso-contour runs between the crossed edges, and on a
//! face with two diagonal outside corners (the face ambiguity) the outside corners are cut off
//! separately — the same rule in every cell, so neighbouring cells always agree on their shared
//! face and the surface has no cracks (the original complement-symmetric table does not have
//! this property). The face segments chain into closed polygons, fanned into at most five
//! triangles, counter-clockwise seen from outside the soil. The edge table (edges crossed per
//! case) is Bourke's `edgeTable` by construction; a test checks it.

use std::sync::OnceLock;

/// Offset of each corner from the cell's lowest corner.
pub const CORNERS: [[i32; 3]; 8] =
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];

/// The two corners of each edge, in Bourke's order.
pub const EDGE_CORNERS: [[usize; 2]; 12] =
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];

/// Each edge as (corner with the lower coordinate, axis). Vertices are interpolated from that
/// corner along +axis, so the two cells sharing an edge compute the same bits.
pub const EDGE_LOW: [(usize, usize); 12] =
    [(0, 0), (1, 1), (3, 0), (0, 1), (4, 0), (5, 1), (7, 0), (4, 1), (0, 2), (1, 2), (2, 2), (3, 2)];

/// The cube's faces, corners counter-clockwise seen from outside the cube.
const FACES: [[usize; 4]; 6] = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [3, 7, 6, 2], [0, 4, 7, 3], [1, 2, 6, 5]];

/// Most triangles one cell can produce.
pub const MAX_TRIANGLES: usize = 5;

/// The case table: per case index, up to five triangles as edge triples, -1 terminated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tables {
    /// Triangles of each case as edges, `-1` after the last (Bourke's `triTable` layout).
    pub triangles: [[i8; 16]; 256],
    /// Edges crossed in each case, bit per edge (Bourke's `edgeTable`).
    pub edges: [u16; 256],
}

fn edge_of(a: usize, b: usize) -> usize {
    EDGE_CORNERS.iter().position(|e| (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a)).expect("a cube edge")
}

/// Do edges `a` and `b` lie on a common face of the cube?
fn share_face(a: usize, b: usize) -> bool {
    let [a0, a1] = EDGE_CORNERS[a];
    let [b0, b1] = EDGE_CORNERS[b];
    FACES.iter().any(|f| [a0, a1, b0, b1].iter().all(|c| f.contains(c)))
}

/// Triangulates a polygon of edge vertices (kept in order, so the winding is kept) with no
/// diagonal between two vertices on one cube face: such a diagonal would lie in the face, where
/// the neighbouring cell may draw the same one (four triangles on one edge).
fn triangulate(polygon: &[usize]) -> Option<Vec<[usize; 3]>> {
    let n = polygon.len();
    if n < 3 {
        return None;
    }
    if n == 3 {
        return Some(vec![[polygon[0], polygon[1], polygon[2]]]);
    }
    // The side (p0, p1) belongs to one triangle (p0, p1, pk); the rest splits in two.
    for k in 2..n {
        let ok = |i: usize, j: usize| j == i + 1 || (i == 0 && j == n - 1) || !share_face(polygon[i], polygon[j]);
        if !ok(1, k) || !ok(0, k) {
            continue;
        }
        let mut tris = vec![[polygon[0], polygon[1], polygon[k]]];
        let right: Vec<usize> = polygon[1..=k].to_vec();
        let left: Vec<usize> = std::iter::once(polygon[0]).chain(polygon[k..].iter().copied()).collect();
        let (r, l) = (
            if right.len() >= 3 { triangulate(&right) } else { Some(vec![]) },
            if left.len() >= 3 { triangulate(&left) } else { Some(vec![]) },
        );
        if let (Some(r), Some(l)) = (r, l) {
            tris.extend(r);
            tris.extend(l);
            return Some(tris);
        }
    }
    None
}

fn build() -> Tables {
    let mut triangles = [[-1i8; 16]; 256];
    let mut edges = [0u16; 256];
    for case in 0..256usize {
        let outside = |c: usize| (case >> c) & 1 == 1;
        // next[q] = p: the contour segment on some face runs from edge q to edge p.
        let mut next = [usize::MAX; 12];
        for face in FACES {
            // Crossings in counter-clockwise order: (edge, enters the outside region).
            let crossings: Vec<(usize, bool)> = (0..4)
                .filter_map(|k| {
                    let (a, b) = (face[k], face[(k + 1) % 4]);
                    (outside(a) != outside(b)).then(|| (edge_of(a, b), outside(b)))
                })
                .collect();
            for (i, &(p, to_outside)) in crossings.iter().enumerate() {
                if to_outside {
                    // The run of outside corners after p ends at the next crossing q; the
                    // segment q -> p cuts that run off (separating outside corners).
                    let (q, _) = crossings[(i + 1) % crossings.len()];
                    next[q] = p;
                }
            }
        }
        let mut used = [false; 12];
        let mut out = Vec::new();
        for start in 0..12 {
            if next[start] == usize::MAX || used[start] {
                continue;
            }
            let mut polygon = vec![start];
            used[start] = true;
            let mut e = next[start];
            while e != start {
                used[e] = true;
                polygon.push(e);
                e = next[e];
            }
            let tris = triangulate(&polygon).unwrap_or_else(|| panic!("case {case}: no triangulation of {polygon:?}"));
            out.extend(tris.into_iter().flatten());
        }
        assert!(out.len() <= 3 * MAX_TRIANGLES, "case {case}: {} triangles", out.len() / 3);
        for (slot, &e) in triangles[case].iter_mut().zip(&out) {
            *slot = e as i8;
        }
        edges[case] = (0..12)
            .filter(|&e| outside(EDGE_CORNERS[e][0]) != outside(EDGE_CORNERS[e][1]))
            .fold(0u16, |m, e| m | 1 << e);
    }
    Tables { triangles, edges }
}

/// The case table (built on first use).
pub fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(build)
}

impl Tables {
    /// Triangles of case `case`.
    pub fn triangle_count(&self, case: usize) -> usize {
        self.triangles[case].iter().take_while(|&&e| e >= 0).count() / 3
    }

    /// The table as the GPU kernel reads it: 256 `vec4<u32>` per case (triangle count, edge
    /// mask, edges 0..7 and 8..14 of the triangle list, four bits each), then three `vec4<u32>`
    /// holding `low corner | axis << 4` per edge.
    pub fn gpu_words(&self) -> Vec<u32> {
        let mut words = Vec::with_capacity(4 * 259);
        for case in 0..256 {
            let list = &self.triangles[case];
            let (mut lo, mut hi) = (0u32, 0u32);
            for (i, &e) in list.iter().take_while(|&&e| e >= 0).enumerate() {
                if i < 8 {
                    lo |= (e as u32) << (4 * i);
                } else {
                    hi |= (e as u32) << (4 * (i - 8));
                }
            }
            words.extend([self.triangle_count(case) as u32, self.edges[case] as u32, lo, hi]);
        }
        for (corner, axis) in EDGE_LOW {
            words.push(corner as u32 | (axis as u32) << 4);
        }
        words
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_table_is_bourkes() {
        let t = tables();
        // The first row of Bourke's edgeTable.
        assert_eq!(&t.edges[..8], &[0x0, 0x109, 0x203, 0x30a, 0x406, 0x50f, 0x605, 0x70c]);
        assert_eq!(t.edges[255], 0);
        for case in 0..256 {
            assert_eq!(t.edges[case], t.edges[255 - case], "complement of {case}");
            // Every crossed edge carries a vertex and no other edge does.
            let used = t.triangles[case].iter().take_while(|&&e| e >= 0).fold(0u16, |m, &e| m | 1 << e);
            assert_eq!(used, t.edges[case], "case {case}");
        }
    }

    #[test]
    fn single_corner_cases_are_one_triangle() {
        let t = tables();
        for c in 0..8 {
            assert_eq!(t.triangle_count(1 << c), 1);
            assert_eq!(t.triangle_count(255 - (1 << c)), 1);
        }
        assert_eq!(t.triangle_count(0), 0);
        assert_eq!(t.triangle_count(255), 0);
        let max = (0..256).map(|c| t.triangle_count(c)).max().unwrap();
        assert_eq!(max, MAX_TRIANGLES);
        // Case 1 (corner 0 outside): the triangle joins edges 0, 3, 8, oriented so that its
        // normal points toward corner 0 (out of the soil).
        let tri = &t.triangles[1][..3];
        let mut sorted = tri.to_vec();
        sorted.sort();
        assert_eq!(sorted, vec![0, 3, 8]);
    }

    #[test]
    fn edge_low_matches_edge_corners() {
        for e in 0..12 {
            let [a, b] = EDGE_CORNERS[e];
            let (lo, axis) = EDGE_LOW[e];
            let hi = if lo == a { b } else { a };
            assert!(lo == a || lo == b);
            let mut step = CORNERS[lo];
            step[axis] += 1;
            assert_eq!(step, CORNERS[hi], "edge {e}");
        }
    }

    #[test]
    fn gpu_words_round_trip() {
        let t = tables();
        let w = t.gpu_words();
        assert_eq!(w.len(), 4 * 256 + 12);
        for case in 0..256 {
            let n = w[4 * case] as usize;
            assert_eq!(n, t.triangle_count(case));
            for i in 0..3 * n {
                let e = if i < 8 { w[4 * case + 2] >> (4 * i) } else { w[4 * case + 3] >> (4 * (i - 8)) } & 15;
                assert_eq!(e as i8, t.triangles[case][i]);
            }
        }
    }
}
