//! CPU port of `shaders/advect.wgsl` (`loam.advect`): same names, same loop order.

use super::common::*;
use crate::units::{FRAC_ONE, MASS_ONE};
use crate::StepUniforms;

/// `displacement` of contact.wgsl: u * dt held within K, the vertical whole in the sand model.
pub(crate) fn displacement(u: &StepUniforms, k: i32, v: [i32; 4], m: u32) -> V3 {
    // `as i32` truncates toward zero and saturates, like WGSL's i32(f32).
    let d = [v[0], v[1], v[2]].map(|c| ((c as f32 * u.dt) as i32).clamp(-k * FRAC_ONE, k * FRAC_ONE));
    if !sand_model(u) || m < MASS_ONE {
        return d;
    }
    [d[0], whole_jump(k, d[1] + carried(v[3])) * FRAC_ONE, d[2]]
}

fn carried(w: i32) -> i32 {
    if w <= 0 {
        return crate::units::FRAC_HALF as i32;
    }
    (w - 1).min(FRAC_ONE - 1)
}

fn whole_jump(k: i32, dy: i32) -> i32 {
    (dy >> crate::units::FRAC_BITS).clamp(-k, k)
}

/// `next_offset` of contact.wgsl: the fraction a voxel of velocity v carries into the next step.
pub(crate) fn next_offset(u: &StepUniforms, k: i32, v: [i32; 4], m: u32) -> u32 {
    if !sand_model(u) || m < MASS_ONE {
        return 0;
    }
    let dy = ((v[1] as f32 * u.dt) as i32).clamp(-k * FRAC_ONE, k * FRAC_ONE) + carried(v[3]);
    (dy - whole_jump(k, dy) * FRAC_ONE).clamp(0, FRAC_ONE - 1) as u32 + 1
}

fn load_mass(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    mass_in[index(p, u.size)]
}

/// `is_locked` of contact.wgsl.
pub(crate) fn is_locked(mass_in: &[u32], velocity_in: &[[i32; 4]], u: &StepUniforms, p: V3) -> bool {
    if !in_grid(p, u.size) {
        return true;
    }
    let m = load_mass(mass_in, u, p);
    if m < MASS_ONE {
        return false;
    }
    if !sand_model(u) {
        return true;
    }
    let d = displacement(u, u.k, velocity_in[index(p, u.size)], m);
    axis_weight(d[0], 0) != 0 && axis_weight(d[1], 0) != 0 && axis_weight(d[2], 0) != 0
}

/// `part_of` of contact.wgsl: the seed's split or the sand model's.
pub(crate) fn part_of(u: &StepUniforms, m: u32, d: V3, o: V3) -> u32 {
    if sand_model(u) {
        share_level(m, d, o)
    } else {
        share(m, d, o)
    }
}

fn sand_model(u: &StepUniforms) -> bool {
    u.model == crate::params::Model::Sand as u32
}

fn velocity_at(velocity_in: &[[i32; 4]], u: &StepUniforms, p: V3) -> V3 {
    let v = velocity_in[index(p, u.size)];
    [v[0], v[1], v[2]]
}

/// `at_rest` of `shaders/contact.wgsl`.
/// `supported` of contact.wgsl.
fn supported(mass_in: &[u32], u: &StepUniforms, x: V3) -> bool {
    let mut full = true;
    for j in 1..=SUPPORT_DEPTH {
        let y = x[1] - j;
        if y >= 0 && full {
            full = load_mass(mass_in, u, [x[0], y, x[2]]) >= MASS_ONE;
        }
    }
    full
}

/// How far below a voxel the sand model looks for the floor before it calls a voxel supported.
pub const SUPPORT_DEPTH: i32 = 8;

/// Returns (the new vy, the new w).
pub(crate) fn at_rest(u: &StepUniforms, mass_in: &[u32], velocity_in: &[[i32; 4]], x: V3, total: u32, vy: i32, offset: u32) -> [i32; 2] {
    if !sand_model(u) || total == 0 {
        return [vy, 0];
    }
    if vy >= 0 {
        return [vy, offset as i32];
    }
    let below = [x[0], x[1] - 1, x[2]];
    if below[1] < 0 || (load_mass(mass_in, u, below) >= MASS_ONE && velocity_at(velocity_in, u, below)[1] >= 0 && supported(mass_in, u, x)) {
        return [0, -(vy.wrapping_neg().wrapping_sub(u.gravity_step)).max(0)];
    }
    [vy, offset as i32]
}

/// One voxel of `advect`: returns (mass, velocity) of voxel `x` after advection and gravity;
/// the velocity's w is the impact speed of `at_rest`.
pub(crate) fn advect_voxel(u: &StepUniforms, k: i32, mass_in: &[u32], velocity_in: &[[i32; 4]], x: V3) -> (u32, [i32; 4]) {
    let locked = is_locked(mass_in, velocity_in, u, x);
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
                let part = part_of(u, m, displacement(u, k, v4, m), o);
                if part == 0 {
                    continue;
                }
                total = total.wrapping_add(part);
                offset = offset.max(next_offset(u, k, v4, m));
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
        let d = displacement(u, k, velocity_in[index(x, u.size)], m_self);
        let lo = d.map(|c| c >> crate::units::FRAC_BITS);
        for kk in 0..8 {
            let o = [lo[0] + (kk & 1), lo[1] + ((kk >> 1) & 1), lo[2] + ((kk >> 2) & 1)];
            if o == [0, 0, 0] {
                continue;
            }
            let part = part_of(u, m_self, d, o);
            if part != 0 && is_locked(mass_in, velocity_in, u, [x[0] + o[0], x[1] + o[1], x[2] + o[2]]) {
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
    let rest = at_rest(u, mass_in, velocity_in, x, total, v_new[1], offset);
    v_new[1] = rest[0];
    (total, [v_new[0], v_new[1], v_new[2], rest[1]])
}

/// `loam.advect` over the whole grid.
pub fn advect(
    u: &StepUniforms,
    k: u32,
    mass_in: &[u32],
    velocity_in: &[[i32; 4]],
    mass_out: &mut [u32],
    velocity_out: &mut [[i32; 4]],
) {
    for_each_voxel(u, |x| {
        let (m, v) = advect_voxel(u, k as i32, mass_in, velocity_in, x);
        let i = index(x, u.size);
        mass_out[i] = m;
        velocity_out[i] = v;
    });
}
