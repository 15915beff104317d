//! CPU port of the sand model's slope stage: `slope_heights.wgsl` (`loam.slope_heights`),
//! `shaders/slope.wgsl` (shared) and `slope_flux.wgsl` (`loam.slope_flux`); `loam.slope_apply` is
//! [`super::slope_apply`]'s. Same names, same steps; the CPU runs each over the whole grid where the
//! GPU runs it over the bricks its lists hold (the results agree wherever they are read).

use super::common::*;
use crate::model::{DEEP_WINDOW, LOCAL_HEIGHT_BITS, FLUX_PART_BITS, FLUX_PART_MAX, MASS_TO_HEIGHT, SLOPE_WINDOW, SUPPORT_DEPTH};
use crate::units::MASS_ONE;
use crate::{Solid, StepUniforms};

/// The mass, velocity and rock a kernel reads.
pub(super) type Inputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a Solid);


/// What `slope_flux` reads: mass, velocity, the local heights and the rock.
pub type FluxInputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a [u32], &'a Solid);

/// What `slope_flux` writes per voxel: four words of two 16-bit parts, direction 2w low, 2w+1 high.
pub type Flux = [u32; 4];

pub(super) fn mass_at(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    mass_in[index(p, u.size)]
}

pub(super) fn velocity_at(velocity_in: &[[i32; 4]], u: &StepUniforms, p: V3) -> [i32; 4] {
    velocity_in[index(p, u.size)]
}

pub(crate) fn slope_direction(i: u32) -> V3 {
    let j = (i + u32::from(i >= 4)) as i32;
    [j % 3 - 1, 0, j / 3 - 1]
}

pub(super) fn is_diagonal(i: u32) -> bool {
    let d = slope_direction(i);
    d[0] != 0 && d[2] != 0
}

pub(super) fn column_in_grid(c: V3, u: &StepUniforms) -> bool {
    c[0] >= 0 && c[2] >= 0 && (c[0] as u32) < u.size[0] && (c[2] as u32) < u.size[2]
}

pub(super) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `loam.slope_heights` over the whole grid: each voxel's local height, the sand its column
/// holds from SLOPE_WINDOW levels below to SLOPE_WINDOW above (below the floor and rock count
/// as full: both support sand), in mass units. The slope rule compares these heights between
/// neighbouring columns.
pub fn slope_heights(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), heights_out: &mut [u32]) {
    for_each_voxel(u, |p| heights_out[index(p, u.size)] = measure_height(u, (mass_in, solid), p));
}

fn measure_height(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), c: V3) -> u32 {
    let (mut h, mut deep) = (0u32, 0u32);
    // With flow the deep height too, packed above the local height; above the voxel it counts
    // the sand lying on it, up to the first empty voxel.
    let window = if u.flow != 0 { DEEP_WINDOW } else { SLOPE_WINDOW };
    let mut gap = false;
    for j in -window..=window {
        let y = c[1] + j;
        let level = if y < 0 || (y < u.size[1] as i32 && solid.at([c[0], y, c[2]])) {
            MASS_ONE
        } else if y < u.size[1] as i32 {
            mass_at(mass_in, u, [c[0], y, c[2]]).min(MASS_ONE)
        } else {
            0
        };
        gap = gap || (j > 0 && level == 0);
        // Above a gap and beyond the local height's levels nothing more counts (the WGSL stops
        // there: most voxels it runs on are air).
        if gap && j > SLOPE_WINDOW {
            break;
        }
        if !gap && u.flow != 0 {
            deep += level;
        }
        if j.abs() <= SLOPE_WINDOW {
            h += level;
        }
    }
    h | ((deep >> MASS_TO_HEIGHT) << LOCAL_HEIGHT_BITS)
}

/// The local height at `c`, as `slope_heights` measured it.
pub(super) fn local_height(u: &StepUniforms, heights_in: &[u32], c: V3) -> u32 {
    heights_in[index(c, u.size)] & ((1 << LOCAL_HEIGHT_BITS) - 1)
}

/// The deep height at `c` (with flow: DEEP_WINDOW levels, height units; else 0).
pub(super) fn deep_height(u: &StepUniforms, heights_in: &[u32], c: V3) -> u32 {
    heights_in[index(c, u.size)] >> LOCAL_HEIGHT_BITS
}

/// Whether the sand at `p` rests, so that the slope rule may move it: it is not falling, and it
/// lies on the floor, on rock or on full sand that is not falling either, nor is the full sand
/// under that for SUPPORT_DEPTH voxels.
pub(super) fn rests(u: &StepUniforms, (mass_in, velocity_in, solid): Inputs<'_>, p: V3) -> bool {
    if velocity_at(velocity_in, u, p)[1] < 0 {
        return false;
    }
    if p[1] == 0 {
        return true;
    }
    let below = [p[0], p[1] - 1, p[2]];
    if solid.at(below) {
        return true;
    }
    if mass_at(mass_in, u, below) < MASS_ONE || velocity_at(velocity_in, u, below)[1] < 0 {
        return false;
    }
    for j in 2..=SUPPORT_DEPTH {
        let q = [p[0], p[1] - j, p[2]];
        if q[1] < 0 || solid.at(q) || mass_at(mass_in, u, q) < MASS_ONE {
            break;
        }
        if velocity_at(velocity_in, u, q)[1] < 0 {
            return false;
        }
    }
    true
}

/// How much steeper than the angle of repose the surface at a voxel is, toward each of its eight
/// neighbour columns, in height units, with their sum and the largest.
#[derive(Default)]
struct Excess {
    e: [u32; 8],
    sum: u32,
    most: u32,
}

fn slope_excess(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), heights_in: &[u32], p: V3) -> Excess {
    let mut x = Excess::default();
    let hp = local_height(u, heights_in, p);
    for i in 0..8u32 {
        let n = add(p, slope_direction(i));
        x.e[i as usize] = 0;
        // Sand can only go where there is room: a neighbour inside the grid, not rock, not full.
        if column_in_grid(n, u) && !solid.at(n) && mass_at(mass_in, u, n) < MASS_ONE {
            // The neighbour column, raised by the rise the angle of repose allows over the
            // distance to it (one voxel, or √2 along a diagonal): what stands above that fails.
            let rise = if is_diagonal(i) { u.repose_rise_diagonal } else { u.repose_rise };
            let hn = local_height(u, heights_in, n) + rise;
            if hp > hn {
                x.e[i as usize] = (hp - hn) >> MASS_TO_HEIGHT;
            }
        }
        x.sum += x.e[i as usize];
        x.most = x.most.max(x.e[i as usize]);
    }
    x
}

/// Whether the voxel at `p` is at the surface: the top of the grid, or neither full sand nor
/// rock above.
fn exposed(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), p: V3) -> bool {
    let above = [p[0], p[1] + 1, p[2]];
    p[1] + 1 >= u.size[1] as i32 || (!solid.at(above) && mass_at(mass_in, u, above) < MASS_ONE)
}

/// `loam.slope_flux` over the whole grid: what each voxel sends in each direction.
#[allow(clippy::needless_range_loop, clippy::manual_checked_ops)] // the WGSL's loop, as written there
pub fn slope_flux(u: &StepUniforms, (mass_in, velocity_in, heights_in, solid): FluxInputs<'_>, flux_out: &mut [Flux]) {
    for_each_voxel(u, |p| {
        let mut out = [0u32; 8];
        let m = mass_at(mass_in, u, p);
        // Only resting sand at the surface fails: buried sand is held by what lies on it, and
        // falling sand is advection's.
        if m != 0 && exposed(u, (mass_in, solid), p) && rests(u, (mass_in, velocity_in, solid), p) {
            let x = slope_excess(u, (mass_in, solid), heights_in, p);
            if x.sum != 0 {
                // Half the steepest excess moves (in mass units): enough to bring the slope back
                // toward the angle of repose in one step without overshooting it.
                let moved = m.min(x.most << (MASS_TO_HEIGHT - 1));
                for i in 0..8 {
                    if x.e[i] != 0 {
                        // Shared in proportion to the excess toward each neighbour, and never more
                        // than the neighbour has room for (mass exact, nothing above capacity).
                        let room = MASS_ONE - mass_at(mass_in, u, add(p, slope_direction(i as u32)));
                        out[i] = (moved * x.e[i] / x.sum).min(room.min(FLUX_PART_MAX));
                    }
                }
            }
        }
        flux_out[index(p, u.size)] = [0, 2, 4, 6].map(|i| out[i] | (out[i + 1] << FLUX_PART_BITS));
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_pair_with_their_opposites() {
        for i in 0..8 {
            let (d, o) = (slope_direction(i), slope_direction(7 - i));
            assert_eq!(d.map(|c| -c), o, "{i}");
            assert_ne!(d, [0, 0, 0]);
        }
    }
}
