//! CPU port of `shaders/body.wgsl` (`loam.body`): `body_push`, `body_settle` and
//! `body_contact`, same names and structure, over the same work boxes. Sums that the GPU makes
//! with atomics are plain 64-bit wrapping sums here: integer sums do not depend on order.

#![allow(clippy::needless_range_loop)] // the loops index by axis, as the shader does

use super::common::*;
use crate::body::{BodyFrame, BodyStep, BODY_ACC_WORDS, FORCE_WORDS};
use crate::units::{FRAC_BITS, FRAC_ONE};
use crate::StepUniforms;

/// What the body kernels read: the step's frame and its solid.
struct Frame<'a> {
    f: &'a BodyFrame,
    size: [u32; 3],
}

impl Frame<'_> {
    fn body(&self, j: usize) -> &BodyStep {
        &self.f.steps[j]
    }

    fn in_work(&self, j: usize, p: V3) -> bool {
        let b = self.body(j);
        (0..3).all(|a| p[a] >= b.work_lo[a] && ((p[a] - b.work_lo[a]) as u32) < b.work_extent[a])
    }

    fn owner(&self, p: V3) -> usize {
        (0..self.f.steps.len()).find(|&k| self.in_work(k, p)).unwrap_or(self.f.steps.len())
    }

    fn is_body(&self, j: usize, p: V3) -> bool {
        let b = self.body(j);
        let q = [0, 1, 2].map(|a| p[a] - b.mask_lo[a]);
        if (0..3).any(|a| q[a] < 0 || q[a] as u32 >= b.mask_extent[a]) {
            return false;
        }
        let w = q.map(|c| c as u32);
        self.f.masks[(b.mask_offset + w[0] + b.mask_extent[0] * (w[1] + b.mask_extent[1] * w[2])) as usize] != 0
    }

    fn is_solid(&self, p: V3) -> bool {
        self.f.solid.at(p)
    }

    fn is_free(&self, p: V3) -> bool {
        in_grid(p, self.size) && !self.is_solid(p)
    }

    fn surface_velocity(&self, j: usize, p: V3) -> V3 {
        let b = self.body(j);
        [0, 1, 2].map(|a| b.base[a].wrapping_add(b.per_x[a].wrapping_mul(p[0])).wrapping_add(b.per_y[a].wrapping_mul(p[1])).wrapping_add(b.per_z[a].wrapping_mul(p[2])))
    }

    fn acc_at(&self, j: usize, p: V3) -> usize {
        let b = self.body(j);
        let q = [0, 1, 2].map(|a| (p[a] - b.work_lo[a]) as u32);
        (b.acc_offset + q[0] + b.work_extent[0] * (q[1] + b.work_extent[1] * q[2])) as usize * BODY_ACC_WORDS
    }

    /// Every voxel of every body's slice, as a dispatch covers them.
    fn for_each(&self, mut f: impl FnMut(usize, V3)) {
        for j in 0..self.f.steps.len() {
            let b = *self.body(j);
            for z in 0..b.work_extent[2] as i32 {
                for y in 0..b.work_extent[1] as i32 {
                    for x in 0..b.work_extent[0] as i32 {
                        f(j, [b.work_lo[0] + x, b.work_lo[1] + y, b.work_lo[2] + z]);
                    }
                }
            }
        }
    }
}

fn dominant(v: V3) -> V3 {
    let a = v.map(|c| c.wrapping_abs());
    if a == [0, 0, 0] {
        return [0, 0, 0];
    }
    let s = |c: i32| if c > 0 { 1 } else { -1 };
    if a[0] >= a[1] && a[0] >= a[2] {
        return [s(v[0]), 0, 0];
    }
    if a[1] >= a[2] {
        return [0, s(v[1]), 0];
    }
    [0, 0, s(v[2])]
}

fn momentum(part: u32, v: i32) -> u64 {
    let p = part as u64 * v.unsigned_abs() as u64;
    if v >= 0 {
        p
    } else {
        p.wrapping_neg()
    }
}

fn mean_of(s: u64, total: u32) -> i32 {
    if total == 0 {
        return 0;
    }
    let w = |n: u64| [n as u32, (n >> 32) as u32];
    if s >> 63 == 0 {
        return div_wide(w(s), total) as i32;
    }
    -(div_wide(w(s.wrapping_neg()), total) as i32)
}

fn moment(m: u32, r: i32, dv: i32) -> u64 {
    momentum(m.wrapping_mul(r.unsigned_abs()), if r < 0 { dv.wrapping_neg() } else { dv })
}

/// Adds the sand's change of momentum `m * dv` at `x` to body `j`'s sums (as words: lo, hi).
fn add_force(forces: &mut [u64], f: &Frame<'_>, j: usize, x: V3, m: u32, dv: V3) {
    let at = j * FORCE_WORDS / 2;
    for a in 0..3 {
        forces[at + a] = forces[at + a].wrapping_add(momentum(m, dv[a]));
    }
    let c = f.body(j).centre;
    let r = [0, 1, 2].map(|a| (2 * x[a] + 1).wrapping_sub(2 * c[a]));
    let n = |v: i32| v.wrapping_neg();
    let t = [
        moment(m, r[1], dv[2]).wrapping_add(moment(m, r[2], n(dv[1]))),
        moment(m, r[2], dv[0]).wrapping_add(moment(m, r[0], n(dv[2]))),
        moment(m, r[0], dv[1]).wrapping_add(moment(m, r[1], n(dv[0]))),
    ];
    for a in 0..3 {
        forces[at + 3 + a] = forces[at + 3 + a].wrapping_add(t[a]);
    }
}

/// The body kernels' working fields: the push's accumulators and the force sums.
#[derive(Clone, Debug, Default)]
pub(crate) struct BodyScratch {
    pub acc: Vec<u64>,
    /// Six 64-bit sums per body.
    pub forces: Vec<u64>,
}

/// The force sums as the GPU leaves them: FORCE_WORDS u32 words per body.
pub(crate) fn force_words(forces: &[u64]) -> Vec<u32> {
    forces.iter().flat_map(|&s| [s as u32, (s >> 32) as u32]).collect()
}

/// `body_push` then `body_settle`: sand out of the bodies' new voxels, into `mass`/`velocity`.
pub(crate) fn body_push(u: &StepUniforms, frame: &BodyFrame, mass: &mut [u32], velocity: &mut [[i32; 4]], scratch: &mut BodyScratch) {
    let f = Frame { f: frame, size: u.size };
    // acc words: [mass, momentum x, y, z (64-bit each), pushed out], per voxel of the work boxes.
    let per = BODY_ACC_WORDS / 2 + 1;
    let voxels = frame.steps.iter().map(|b| b.acc_offset as usize + b.work_extent.iter().map(|&e| e as usize).product::<usize>()).max().unwrap_or(0);
    scratch.acc.clear();
    scratch.acc.resize(voxels * per, 0);
    let slot = |f: &Frame<'_>, j: usize, p: V3| f.acc_at(j, p) / BODY_ACC_WORDS * per;
    f.for_each(|j, x| {
        let b = f.body(j);
        if b.moved == 0 || !f.is_body(j, x) {
            return;
        }
        let i = index(x, u.size);
        let m = mass[i];
        if m == 0 {
            return;
        }
        let v = [velocity[i][0], velocity[i][1], velocity[i][2]];
        let vs = f.surface_velocity(j, x);
        let arm = [0, 1, 2].map(|a| (2 * x[a] + 1).wrapping_sub(2 * b.centre[a]));
        let dirs = [dominant(vs), dominant([arm[0], 0, arm[2]]), [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1], [0, -1, 0]];
        let reach = *b.mask_extent.iter().max().unwrap_or(&0) as i32 + 1;
        let mut dest = None;
        // First a way to a voxel with room; failing that, to any free voxel (body.wgsl).
        for pass in 0..2 {
            for e in dirs {
                if dest.is_some() || e == [0, 0, 0] {
                    continue;
                }
                for t in 1..=reach {
                    let p = [x[0] + e[0] * t, x[1] + e[1] * t, x[2] + e[2] * t];
                    if f.is_body(j, p) {
                        continue;
                    }
                    if f.is_free(p) {
                        // Into full sand, it goes up its column to the first voxel with room.
                        let mut q = p;
                        for _ in 0..b.work_extent[1] {
                            let up = [q[0], q[1] + 1, q[2]];
                            if mass[index(q, u.size)] < crate::units::MASS_ONE || !f.in_work(j, up) || !f.is_free(up) {
                                break;
                            }
                            q = up;
                        }
                        if pass == 1 || mass[index(q, u.size)] < crate::units::MASS_ONE {
                            dest = Some(q);
                        }
                    }
                    break;
                }
            }
        }
        let Some(dest) = dest else {
            return;
        };
        let at = slot(&f, j, dest);
        scratch.acc[at] = scratch.acc[at].wrapping_add(m as u64) & 0xFFFF_FFFF;
        for a in 0..3 {
            scratch.acc[at + 1 + a] = scratch.acc[at + 1 + a].wrapping_add(momentum(m, vs[a]));
        }
        let here = slot(&f, j, x);
        scratch.acc[here + 4] = 1;
        add_force(&mut scratch.forces, &f, j, x, m, [0, 1, 2].map(|a| vs[a].wrapping_sub(v[a])));
    });
    // body_settle reads the state as the push left it (the push writes only accumulators).
    let (mass_in, velocity_in) = (mass.to_vec(), velocity.to_vec());
    f.for_each(|j, x| {
        if f.owner(x) != j {
            return;
        }
        let i = index(x, u.size);
        let (m, v) = (mass_in[i], velocity_in[i]);
        let (mut total, mut mom, mut left) = (0u32, [0u64; 3], false);
        for k in 0..frame.steps.len() {
            if !f.in_work(k, x) {
                continue;
            }
            let at = slot(&f, k, x);
            if scratch.acc[at] != 0 {
                total = total.wrapping_add(scratch.acc[at] as u32);
                for a in 0..3 {
                    mom[a] = mom[a].wrapping_add(scratch.acc[at + 1 + a]);
                }
                scratch.acc[at..at + 4].fill(0);
            }
            if scratch.acc[at + 4] != 0 {
                left = true;
                scratch.acc[at + 4] = 0;
            }
        }
        if left || total != 0 {
            let kept = if left { 0 } else { m };
            let m_new = kept.wrapping_add(total);
            let mut v_new = [0i32; 4];
            if m_new != 0 {
                for a in 0..3 {
                    v_new[a] = mean_of(mom[a].wrapping_add(momentum(kept, v[a])), m_new);
                }
                v_new[3] = if kept != 0 { v[3] } else { 0 };
            }
            mass[i] = m_new;
            velocity[i] = v_new;
        }
    });
}

/// `body_contact` over the bodies' work boxes: the sand beside a moving body, relative to its
/// surface, loses its velocity into it and its sliding speed to Coulomb friction.
pub(crate) fn body_contact(u: &StepUniforms, frame: &BodyFrame, mass: &[u32], velocity: &mut [[i32; 4]], scratch: &mut BodyScratch) {
    let f = Frame { f: frame, size: u.size };
    let velocity_in = velocity.to_vec();
    let friction = frame.header.friction;
    f.for_each(|j, x| {
        if f.owner(x) != j {
            return;
        }
        let i = index(x, u.size);
        let (m, v) = (mass[i], velocity_in[i]);
        if m == 0 || f.body(j).moving == 0 || f.is_solid(x) {
            return;
        }
        let mut n = [0i32; 3];
        for face in 0..6 {
            let mut e = [0i32; 3];
            e[face >> 1] = if face & 1 == 1 { 1 } else { -1 };
            if f.is_body(j, [x[0] + e[0], x[1] + e[1], x[2] + e[2]]) {
                n = [0, 1, 2].map(|a| n[a] - e[a]);
            }
        }
        let vs = f.surface_velocity(j, x);
        let rel = [0, 1, 2].map(|a| v[a].wrapping_sub(vs[a]));
        let vn = (0..3).fold(0i32, |s, a| s.wrapping_add(rel[a].wrapping_mul(n[a])));
        let load = if n[1] > 0 { u.gravity_step.max(0) } else { 0 };
        if n == [0; 3] || !(vn < 0 || load > 0) {
            return;
        }
        let c = n.iter().map(|k| k * k).sum::<i32>();
        let normal = n.map(|k| k.wrapping_mul(vn / c));
        let mut t = [0, 1, 2].map(|a| rel[a].wrapping_sub(normal[a]));
        let press = (vn.wrapping_neg().max(0) as u32).wrapping_add(load as u32);
        let inv_len = match c {
            1 => FRAC_ONE as u32,
            2 => 46341,
            _ => 37837,
        };
        let mut budget = mul_frac(mul_frac(press, friction), inv_len);
        if u.model == crate::Model::Sand as u32 && n[1] > 0 {
            budget = budget.wrapping_add(u.friction_step as u32);
        }
        let a = t.map(|r| r.unsigned_abs());
        let sum = a[0].wrapping_add(a[1]).wrapping_add(a[2]);
        if sum <= budget {
            t = [0; 3];
        } else {
            let shift = (FRAC_BITS as i32 - sum.leading_zeros() as i32).max(0) as u32;
            let (s2, b2) = (sum >> shift, budget >> shift);
            let q = ((s2 - b2) << FRAC_BITS) / s2;
            for k in 0..3 {
                let kept = mul_frac(a[k], q) as i32;
                t[k] = if t[k] < 0 { -kept } else { kept };
            }
        }
        let rel = [0, 1, 2].map(|k| t[k].wrapping_add(if vn > 0 { normal[k] } else { 0 }));
        let v_new = [vs[0].wrapping_add(rel[0]), vs[1].wrapping_add(rel[1]), vs[2].wrapping_add(rel[2]), v[3]];
        add_force(&mut scratch.forces, &f, j, x, m, [0, 1, 2].map(|a| v_new[a].wrapping_sub(v[a])));
        velocity[i] = v_new;
    });
}
