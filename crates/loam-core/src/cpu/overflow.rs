//! CPU port of `shaders/overflow.wgsl` (`loam.overflow`).

use super::common::*;
use crate::units::MASS_ONE;
use crate::StepUniforms;

fn excess_at(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    if !in_grid(p, u.size) {
        return 0;
    }
    // select(0u, m - MASS_ONE, m > MASS_ONE) in the shader.
    mass_in[index(p, u.size)].saturating_sub(MASS_ONE)
}

/// What a voxel with excess `e` sends to its receiver at offset `o` under `heuristic` (1..=4).
pub(crate) fn overflow_share(heuristic: u32, e: u32, o: V3) -> u32 {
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

/// `loam.overflow` (one pass) over the whole grid.
pub fn overflow(u: &StepUniforms, heuristic: u32, mass_in: &[u32], mass_out: &mut [u32]) {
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
                m = m.wrapping_sub(overflow_share(heuristic, e_self, o));
            }
            let e = excess_at(mass_in, u, [x[0] - o[0], x[1] - o[1], x[2] - o[2]]);
            if e != 0 {
                m = m.wrapping_add(overflow_share(heuristic, e, o));
            }
        }
        mass_out[index(x, u.size)] = m;
    });
}
