//! CPU port of `shaders/overflow.wgsl` (`loam.overflow`).

use super::common::*;
use crate::units::MASS_ONE;
use crate::StepUniforms;
use std::ops::Range;

/// The receiver offsets of every heuristic in one table; heuristic h uses a run of it
/// ([`receivers`]).
const RECEIVERS: [V3; 14] = [
    [0, -1, 0],                                     // 2
    [1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1],   // 2, 4
    [0, 1, 0],                                      // 1, 2, 3
    [1, 1, 0], [-1, 1, 0], [0, 1, 1], [0, 1, -1],   // 3
    [1, 1, 1], [-1, 1, 1], [1, 1, -1], [-1, 1, -1], // 3
];

/// The run of [`RECEIVERS`] that `heuristic` (1..=4) sends to.
fn receivers(heuristic: u32) -> Range<usize> {
    match heuristic {
        1 => 5..6,
        2 => 0..6,
        3 => 5..14,
        _ => 1..5,
    }
}

fn excess_at(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    if !in_grid(p, u.size) {
        return 0;
    }
    // select(0u, m - MASS_ONE, m > MASS_ONE) in the shader.
    mass_in[index(p, u.size)].saturating_sub(MASS_ONE)
}

/// What a voxel with excess `e` sends to its receiver at offset `o` (one of [`receivers`])
/// under `heuristic` (1..=4).
pub(crate) fn overflow_share(heuristic: u32, e: u32, o: V3) -> u32 {
    match heuristic {
        1 => e,
        2 => {
            if o[1] == 1 {
                return e / 6 + e % 6;
            }
            e / 6
        }
        3 => {
            let base = e >> 4;
            match o[0].abs() + o[2].abs() {
                0 => 4 * base + (e & 15),
                1 => 2 * base,
                _ => base,
            }
        }
        _ => e / 4,
    }
}

/// `loam.overflow` (one pass) over the whole grid.
/// Rock refuses like the outside of the grid: a sender keeps the share it would send there,
/// and a rock voxel takes nothing.
pub fn overflow(u: &StepUniforms, heuristic: u32, (mass_in, solid): (&[u32], &crate::Solid), mass_out: &mut [u32]) {
    for_each_voxel(u, |x| {
        let mut m = mass_in[index(x, u.size)];
        let e_self = m.saturating_sub(MASS_ONE);
        let receiving = !solid.at(x);
        for o in &RECEIVERS[receivers(heuristic)] {
            // Outgoing: only to open receivers.
            let r = [x[0] + o[0], x[1] + o[1], x[2] + o[2]];
            if e_self != 0 && is_open(solid, r, u.size) {
                m = m.wrapping_sub(overflow_share(heuristic, e_self, *o));
            }
            if !receiving {
                continue;
            }
            // Incoming: from the sender for which this voxel is the receiver at offset o.
            let e = excess_at(mass_in, u, [x[0] - o[0], x[1] - o[1], x[2] - o[2]]);
            if e != 0 {
                m = m.wrapping_add(overflow_share(heuristic, e, *o));
            }
        }
        mass_out[index(x, u.size)] = m;
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel before it read only its senders: every voxel visits all 26 neighbours, and
    /// a share is zero unless the offset is one of the heuristic's receivers.
    fn dense_share(heuristic: u32, e: u32, o: V3) -> u32 {
        match heuristic {
            1 => {
                if o == [0, 1, 0] {
                    e
                } else {
                    0
                }
            }
            2 => {
                let n = o[0].abs() + o[1].abs() + o[2].abs();
                if n != 1 {
                    return 0;
                }
                if o[1] == 1 {
                    return e / 6 + e % 6;
                }
                e / 6
            }
            3 => {
                if o[1] != 1 || o[0].abs() > 1 || o[2].abs() > 1 {
                    return 0;
                }
                let base = e >> 4;
                match o[0].abs() + o[2].abs() {
                    0 => 4 * base + (e & 15),
                    1 => 2 * base,
                    _ => base,
                }
            }
            _ => {
                if o[1] != 0 || o[0].abs() + o[2].abs() != 1 {
                    return 0;
                }
                e / 4
            }
        }
    }

    fn dense_overflow(u: &StepUniforms, heuristic: u32, mass_in: &[u32], mass_out: &mut [u32]) {
        for_each_voxel(u, |x| {
            let mut m = mass_in[index(x, u.size)];
            let e_self = m.saturating_sub(MASS_ONE);
            for k in 0..27 {
                let o = [k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1];
                if o == [0, 0, 0] {
                    continue;
                }
                let r = [x[0] + o[0], x[1] + o[1], x[2] + o[2]];
                if e_self != 0 && in_grid(r, u.size) {
                    m = m.wrapping_sub(dense_share(heuristic, e_self, o));
                }
                let e = excess_at(mass_in, u, [x[0] - o[0], x[1] - o[1], x[2] - o[2]]);
                if e != 0 {
                    m = m.wrapping_add(dense_share(heuristic, e, o));
                }
            }
            mass_out[index(x, u.size)] = m;
        });
    }

    /// A random state: a third empty, a third below capacity, a third overfull (up to 40×).
    fn random_mass(n: usize, seed: &mut u64) -> Vec<u32> {
        (0..n)
            .map(|_| {
                *seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                let r = (*seed >> 33) as u32;
                match r % 3 {
                    0 => 0,
                    1 => r % MASS_ONE,
                    _ => MASS_ONE + r % (40 * MASS_ONE),
                }
            })
            .collect()
    }

    #[test]
    fn reading_only_senders_matches_the_dense_kernel() {
        let sizes = [[1, 1, 1], [1, 5, 1], [3, 1, 4], [2, 7, 3], [5, 4, 6], [7, 3, 5], [9, 9, 1]];
        let mut seed = 0x5EED_u64;
        for size in sizes {
            let u = StepUniforms { size, ..bytemuck::Zeroable::zeroed() };
            let n = (size[0] * size[1] * size[2]) as usize;
            for heuristic in 1..=4 {
                let start = random_mass(n, &mut seed);
                let total = |m: &[u32]| m.iter().map(|&v| v as u64).sum::<u64>();
                let start_total = total(&start);
                let (mut ours, mut dense) = (start.clone(), start);
                let (mut ours_out, mut dense_out) = (vec![0; n], vec![0; n]);
                for pass in 0..6 {
                    overflow(&u, heuristic, (&ours, &crate::Solid::empty(size)), &mut ours_out);
                    dense_overflow(&u, heuristic, &dense, &mut dense_out);
                    assert_eq!(ours_out, dense_out, "size {size:?}, heuristic {heuristic}, pass {pass}");
                    std::mem::swap(&mut ours, &mut ours_out);
                    std::mem::swap(&mut dense, &mut dense_out);
                }
                assert_eq!(total(&ours), start_total, "mass, size {size:?}, heuristic {heuristic}");
            }
        }
    }
}
