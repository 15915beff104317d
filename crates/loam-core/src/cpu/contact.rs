//! CPU port of `shaders/contact.wgsl`: the contact rules both advection kernels share — how far
//! a voxel moves (the sand model moves full sand in whole voxels vertically and carries the
//! fraction to the next step), which voxels are locked against inflow, how a voxel's mass is
//! split over the voxels it lands in, and when falling sand comes to rest. Same names as the
//! WGSL.

use super::common::*;
use crate::model::{DUST_MASS, SUPPORT_DEPTH};
use crate::units::{FRAC_ONE, MASS_ONE};
use crate::{Solid, StepUniforms};

/// A kernel's inputs: the mass and velocity it reads, and the rock.
pub(crate) type Inputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a Solid);

/// `displacement` of contact.wgsl: u * dt held within K, the vertical whole in the sand model.
pub(crate) fn displacement(u: &StepUniforms, k: i32, v: [i32; 4], m: u32) -> V3 {
    // `as i32` truncates toward zero and saturates, like WGSL's i32(f32).
    let d = [v[0], v[1], v[2]].map(|c| ((c as f32 * u.dt) as i32).clamp(-k * FRAC_ONE, k * FRAC_ONE));
    if !sand_model(u) || m < MASS_ONE {
        return d;
    }
    [d[0], whole_jump(k, d[1] + carried(v[3])) * FRAC_ONE, d[2]]
}

/// `moving_mass` of contact.wgsl: the mass [`displacement`] and [`next_offset`] move the voxel at
/// `s` as (sand below capacity falling over nothing, or over sand below capacity that falls by
/// whole voxels, moves as a full voxel does, by whole voxels vertically; so does dust, below
/// [`DUST_MASS`], falling over any sand, which is no reason for the sand above it to).
pub(crate) fn moving_mass(u: &StepUniforms, (mass_in, velocity_in, solid): Inputs<'_>, s: V3, v: [i32; 4], m: u32) -> u32 {
    if !sand_model(u) || m >= MASS_ONE || v[1] >= 0 {
        return m;
    }
    let b = [s[0], s[1] - 1, s[2]];
    if b[1] < 0 || solid.at(b) {
        return m;
    }
    let (mb, vb) = (load_mass(mass_in, u, b), velocity_in[index(b, u.size)]);
    if mb == 0 || m < DUST_MASS || ((DUST_MASS..MASS_ONE).contains(&mb) && vb[1] < 0 && vb[3] > 0) {
        return MASS_ONE;
    }
    m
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

pub(crate) fn load_mass(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    mass_in[index(p, u.size)]
}

/// `is_locked` of contact.wgsl.
pub(crate) fn is_locked(mass_in: &[u32], velocity_in: &[[i32; 4]], u: &StepUniforms, solid: &Solid, p: V3) -> bool {
    if !is_open(solid, p, u.size) {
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

pub(crate) fn sand_model(u: &StepUniforms) -> bool {
    u.model == crate::model::Model::Sand as u32
}

pub(crate) fn velocity_at(velocity_in: &[[i32; 4]], u: &StepUniforms, p: V3) -> V3 {
    let v = velocity_in[index(p, u.size)];
    [v[0], v[1], v[2]]
}

/// `supported` of contact.wgsl: full, still sand for SUPPORT_DEPTH voxels below `x`, or the
/// floor or rock within them.
fn supported((mass_in, velocity_in, solid): Inputs<'_>, u: &StepUniforms, x: V3) -> bool {
    let mut full = true;
    let mut ground = false;
    for j in 1..=SUPPORT_DEPTH {
        let y = x[1] - j;
        if y >= 0 && full && !ground {
            let p = [x[0], y, x[2]];
            ground = solid.at(p);
            full = ground || (load_mass(mass_in, u, p) >= MASS_ONE && velocity_at(velocity_in, u, p)[1] >= 0);
        }
    }
    full
}

/// `at_rest` of contact.wgsl: sand falling onto the floor, or onto full sand that is not falling
/// and is supported, stops dead (inelastic contact); returns (the new vy, the new w: the impact
/// speed, which the slope rule turns into sliding).
pub(crate) fn at_rest(u: &StepUniforms, (mass_in, velocity_in, solid): Inputs<'_>, x: V3, total: u32, vy: i32, offset: u32) -> [i32; 2] {
    if !sand_model(u) || total == 0 {
        return [vy, 0];
    }
    if vy >= 0 {
        return [vy, offset as i32];
    }
    let below = [x[0], x[1] - 1, x[2]];
    if below[1] < 0 || solid.at(below) || (load_mass(mass_in, u, below) >= MASS_ONE && velocity_at(velocity_in, u, below)[1] >= 0 && supported((mass_in, velocity_in, solid), u, x)) {
        return [0, -(vy.wrapping_neg().wrapping_sub(u.gravity_step)).max(0)];
    }
    [vy, offset as i32]
}

