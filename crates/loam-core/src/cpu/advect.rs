//! CPU port of `shaders/advect.wgsl` (`loam.advect`): same names, same loop order.

use super::common::*;
use super::contact::{at_rest, displacement, is_locked, load_mass, moving_mass, next_offset, part_of, Inputs};
use crate::StepUniforms;

/// One voxel of `advect`: returns (mass, velocity) of voxel `x` after advection and gravity;
/// the velocity's w is the impact speed of `at_rest`.
pub(crate) fn advect_voxel(u: &StepUniforms, k: i32, (mass_in, velocity_in, solid): Inputs<'_>, x: V3) -> (u32, [i32; 4]) {
    // Rock is locked: it takes only its own mass, none.
    let locked = is_locked(mass_in, velocity_in, u, solid, x);
    let mut total = 0u32;
    let mut offset = 0u32;
    let mut pos = [[0u32; 2]; 3];
    let mut neg = [[0u32; 2]; 3];

    for dz in -k..=k {
        for dy in -k..=k {
            for dx in -k..=k {
                let o = [dx, dy, dz];
                if locked && o != [0, 0, 0] {
                    continue;
                }
                let s = [x[0] - o[0], x[1] - o[1], x[2] - o[2]];
                if !in_grid(s, u.size) {
                    continue;
                }
                let m = load_mass(mass_in, u, s);
                if m == 0 {
                    continue;
                }
                let v4 = velocity_in[index(s, u.size)];
                let v = [v4[0], v4[1], v4[2]];
                let moving = moving_mass(u, (mass_in, velocity_in, solid), s, v4, m);
                let part = part_of(u, m, displacement(u, k, v4, moving), o);
                if part == 0 {
                    continue;
                }
                total = total.wrapping_add(part);
                offset = offset.max(next_offset(u, k, v4, moving));
                for a in 0..3 {
                    let p = mul_wide(part, v[a].unsigned_abs());
                    if v[a] >= 0 {
                        pos[a] = add_wide(pos[a], p);
                    } else {
                        neg[a] = add_wide(neg[a], p);
                    }
                }
            }
        }
    }

    let m_self = load_mass(mass_in, u, x);
    if m_self != 0 {
        let v_self = velocity_in[index(x, u.size)];
        let d = displacement(u, k, v_self, moving_mass(u, (mass_in, velocity_in, solid), x, v_self, m_self));
        let lo = d.map(|c| c >> crate::units::FRAC_BITS);
        for kk in 0..8 {
            let o = [lo[0] + (kk & 1), lo[1] + ((kk >> 1) & 1), lo[2] + ((kk >> 2) & 1)];
            if o == [0, 0, 0] {
                continue;
            }
            let part = part_of(u, m_self, d, o);
            if part != 0 && is_locked(mass_in, velocity_in, u, solid, [x[0] + o[0], x[1] + o[1], x[2] + o[2]]) {
                total = total.wrapping_add(part);
            }
        }
    }

    let mut v_new = [0i32; 3];
    for a in 0..3 {
        v_new[a] = weighted_mean(pos[a], neg[a], total);
    }
    if total != 0 {
        v_new[1] = v_new[1].wrapping_sub(u.gravity_step);
    }
    let mut v_new = v_new.map(|c| c.clamp(-u.max_speed, u.max_speed));
    let rest = at_rest(u, (mass_in, velocity_in, solid), x, total, v_new[1], offset);
    v_new[1] = rest[0];
    (total, [v_new[0], v_new[1], v_new[2], rest[1]])
}

/// `loam.advect` over the whole grid.
pub fn advect(
    u: &StepUniforms,
    k: u32,
    inputs: Inputs<'_>,
    mass_out: &mut [u32],
    velocity_out: &mut [[i32; 4]],
) {
    for_each_voxel(u, |x| {
        let (m, v) = advect_voxel(u, k as i32, inputs, x);
        let i = index(x, u.size);
        mass_out[i] = m;
        velocity_out[i] = v;
    });
}
