//! CPU port of `shaders/advect_scatter.wgsl` (`loam.advect_scatter`): `scatter` then `resolve`,
//! same names and order. Dense (every voxel a source and every voxel active). The CPU world
//! steps with the gather (`advect`); this port shows the two are the same function, bit for bit.

use super::contact::{at_rest, displacement, is_locked, moving_mass, next_offset, Inputs};
use super::common::*;
use crate::units::FRAC_BITS;
use crate::StepUniforms;

/// Words per voxel of the accumulators ([`crate::model::ACC_WORDS`]).
const ACC_WORDS: usize = crate::model::ACC_WORDS as usize;

/// Adds a signed 64-bit value (two's complement lo/hi) to a pair of words, carrying as the
/// shader's two atomics do (which leave out the high word's add when it adds zero).
fn add_wide_atomic(acc: &mut [u32], at: usize, v: [u32; 2]) {
    let old = acc[at];
    acc[at] = old.wrapping_add(v[0]);
    let carry = u32::from(old > u32::MAX - v[0]);
    let hi = v[1].wrapping_add(carry);
    if hi != 0 {
        acc[at + 1] = acc[at + 1].wrapping_add(hi);
    }
}

fn add_part(acc: &mut [u32], u: &StepUniforms, t: V3, part: u32, v: V3, offset: u32) {
    let at = index(t, u.size) * ACC_WORDS;
    acc[at] = acc[at].wrapping_add(part);
    for (a, &va) in v.iter().enumerate() {
        if va != 0 {
            add_wide_atomic(acc, at + 1 + 2 * a, momentum(part, va));
        }
    }
    acc[at + 7] = acc[at + 7].max(offset);
}

/// `scatter` over the whole grid: every non-empty voxel adds its eight parts into `acc`.
pub fn scatter(u: &StepUniforms, inputs: Inputs<'_>, acc: &mut [u32]) {
    let (mass_in, velocity_in, _) = inputs;
    let k = u.k;
    for_each_voxel(u, |s| {
        let m = mass_in[index(s, u.size)];
        if m == 0 {
            return;
        }
        let vt = velocity_in[index(s, u.size)];
        let v = [vt[0], vt[1], vt[2]];
        let moving = moving_mass(u, inputs, s, vt, m);
        let d = displacement(u, k, vt, moving);
        let offset = next_offset(u, k, vt, moving);
        let lo = d.map(|c| c >> FRAC_BITS);
        if u.model == crate::model::Model::Sand as u32 {
            for c in 0..8 {
                let o = [lo[0] + (c & 1), lo[1] + ((c >> 1) & 1), lo[2] + ((c >> 2) & 1)];
                let part = share_level(m, d, o);
                if part != 0 {
                    send_part(u, inputs, acc, s, o, part, (v, offset));
                }
            }
            return;
        }
        for cx in 0..2 {
            let mx = axis_share(m, d[0], lo[0] + cx);
            if mx == 0 {
                continue;
            }
            for cy in 0..2 {
                let my = axis_share(mx, d[1], lo[1] + cy);
                if my == 0 {
                    continue;
                }
                for cz in 0..2 {
                    let part = axis_share(my, d[2], lo[2] + cz);
                    if part != 0 {
                        let o = [lo[0] + cx, lo[1] + cy, lo[2] + cz];
                        send_part(u, inputs, acc, s, o, part, (v, offset));
                    }
                }
            }
        }
    });
}

/// Where one part (velocity v) of source `s` goes, as `send_part` does.
fn send_part(u: &StepUniforms, (mass_in, velocity_in, solid): Inputs<'_>, acc: &mut [u32], s: V3, o: V3, part: u32, (v, offset): (V3, u32)) {
    let t = [s[0] + o[0], s[1] + o[1], s[2] + o[2]];
    if o == [0, 0, 0] {
        add_part(acc, u, s, part, v, offset);
    } else if is_locked(mass_in, velocity_in, u, solid, t) {
        let at = index(s, u.size) * ACC_WORDS;
        acc[at] = acc[at].wrapping_add(part);
    } else {
        add_part(acc, u, t, part, v, offset);
    }
}

/// `resolve` over the whole grid: the sums into mass and velocity (with gravity and, in the sand
/// model, rest against the step's input `mass_in` / `velocity_in`); clears `acc`.
pub fn resolve(
    u: &StepUniforms,
    inputs: Inputs<'_>,
    acc: &mut [u32],
    mass_out: &mut [u32],
    velocity_out: &mut [[i32; 4]],
) {
    for_each_voxel(u, |x| {
        let i = index(x, u.size);
        let mut w = [0u32; ACC_WORDS];
        w[0] = std::mem::take(&mut acc[i * ACC_WORDS]);
        if w[0] != 0 {
            for (k, word) in w.iter_mut().enumerate().skip(1) {
                *word = std::mem::take(&mut acc[i * ACC_WORDS + k]);
            }
        }
        let total = w[0];
        let mut v = [mean_of(w[1], w[2], total), mean_of(w[3], w[4], total), mean_of(w[5], w[6], total)];
        if total != 0 {
            v[1] = v[1].wrapping_sub(u.gravity_step);
        }
        let mut v = v.map(|c| c.clamp(-u.max_speed, u.max_speed));
        let rest = at_rest(u, inputs, x, total, v[1], w[7]);
        v[1] = rest[0];
        mass_out[i] = total;
        velocity_out[i] = [v[0], v[1], v[2], rest[1]];
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Reach, SimParams, State};

    fn random_state(size: [u32; 3], seed: u64, speed: f32) -> State {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
        };
        let n = (size[0] * size[1] * size[2]) as usize;
        let density: Vec<f32> = (0..n).map(|_| if next() < 0.5 { 0.0 } else { next() * 1.6 }).collect();
        let mut s = State::from_densities(size, &density).unwrap();
        let v: Vec<[f32; 3]> = (0..n).map(|_| [(next() - 0.5) * speed, (next() - 0.5) * speed, (next() - 0.5) * speed]).collect();
        s.set_velocities(&v).unwrap();
        s
    }

    #[test]
    fn scattering_equals_gathering_bit_for_bit_for_every_k() {
        for (k, model) in [1, 2, 3, 5, 8, 16].into_iter().flat_map(|k| crate::model::Model::ALL.map(|m| (k, m))) {
            let size = [13, 11, 9];
            let state = random_state(size, k as u64, 2.0 * 60.0 * k as f32);
            let params = SimParams { k: Reach::new(k).unwrap(), gravity: 9.81, model, ..Default::default() };
            let u = params.uniforms(size);
            let n = state.len();
            let (mut gm, mut gv) = (vec![0; n], vec![[0; 4]; n]);
            let inputs = (&state.mass[..], &state.velocity[..], state.solid());
            super::super::advect(&u, k, inputs, &mut gm, &mut gv);
            let mut acc = vec![0; n * ACC_WORDS];
            let (mut sm, mut sv) = (vec![0; n], vec![[0; 4]; n]);
            scatter(&u, inputs, &mut acc);
            resolve(&u, inputs, &mut acc, &mut sm, &mut sv);
            assert!(acc.iter().all(|&w| w == 0), "resolve clears the accumulators");
            assert_eq!(sm, gm, "mass, K={k} {model}");
            assert_eq!(sv, gv, "velocity, K={k} {model}");
            assert_eq!(sm.iter().map(|&m| m as u64).sum::<u64>(), state.total_mass(), "mass exact, K={k}");
        }
    }
}
