//! CPU port of `shaders/brush.wgsl` (`loam.brush`): the same edit of the state, bit for bit.

use super::common::{add_wide, mean_of, momentum};
use crate::stroke::{Moved, Stroke};
use crate::units::MASS_ONE;
use crate::State;

/// `loam.brush` over the stroke's box: applies it to `state`, returns the mass it moved.
/// Nothing is poured into rock ([`Stroke::outside_rock`]).
pub fn brush(stroke: &Stroke, state: &mut State) -> Moved {
    let size = state.size();
    let stroke = stroke.outside_rock(state.solid());
    let State { mass, velocity, .. } = state;
    brush_fields(&stroke, size, mass, Some(velocity))
}

/// [`brush`] on bare fields of a `size` grid, for a stroke already [`Stroke::outside_rock`];
/// without `velocity`, on the mass alone (which the velocity does not affect: a host copy of
/// the mass follows the GPU's exactly).
pub fn brush_fields(stroke: &Stroke, size: [u32; 3], mass: &mut [u32], mut velocity: Option<&mut Vec<[i32; 4]>>) -> Moved {
    let mut moved = Moved::default();
    let index = |p: [u32; 3]| (p[0] + size[0] * (p[1] + size[1] * p[2])) as usize;
    let e = stroke.extent;
    for z in 0..e[2] {
        for y in 0..e[1] {
            for x in 0..e[0] {
                let p = [stroke.origin[0] + x, stroke.origin[1] + y, stroke.origin[2] + z];
                if (0..3).any(|a| p[a] >= size[a]) {
                    continue;
                }
                let i = index(p);
                let amount = stroke.amounts.get((x + e[0] * (y + e[1] * z)) as usize).copied().unwrap_or(0);
                let m = mass[i];
                let (new, fresh) = if stroke.pour {
                    let add = amount.min(MASS_ONE.saturating_sub(m));
                    moved.poured += add as u64;
                    if let (true, Some(v)) = (m > 0 && add > 0, velocity.as_deref_mut()) {
                        // Poured onto sand: the two momenta, mass-weighted.
                        let (w, s) = (v[i], stroke.velocity);
                        let mix = |a: usize| poured_velocity(m, w[a], add, s[a]);
                        v[i] = [mix(0), mix(1), mix(2), w[3]];
                    }
                    (m + add, m == 0 && add > 0)
                } else {
                    let take = amount.min(m);
                    moved.dug += take as u64;
                    (m - take, take > 0 && m == take)
                };
                mass[i] = new;
                if let (true, Some(v)) = (fresh, velocity.as_deref_mut()) {
                    // Poured into an empty voxel: the stroke's velocity; emptied: at rest.
                    let s = if stroke.pour { stroke.velocity } else { [0; 3] };
                    v[i] = [s[0], s[1], s[2], 0];
                }
            }
        }
    }
    moved
}

/// One axis of the velocity of `m` units at `v` joined by `add` units poured at `s`: their
/// momentum over their mass, truncated toward zero (`poured_velocity` in `shaders/brush.wgsl`).
pub(crate) fn poured_velocity(m: u32, v: i32, add: u32, s: i32) -> i32 {
    let sum = add_wide(momentum(m, v), momentum(add, s));
    mean_of(sum[0], sum[1], m + add)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::VEL_ONE;

    #[test]
    fn sand_poured_onto_sand_keeps_the_momentum_of_both() {
        let mut state = State::new([3, 3, 3]).unwrap();
        let (half, quarter) = (MASS_ONE / 2, MASS_ONE / 4);
        let (a, b) = (state.index([1, 1, 1]), state.index([0, 0, 0]));
        state.mass[a] = half;
        state.velocity[a] = [VEL_ONE, -2 * VEL_ONE, 0, 7];
        // Half a voxel at (1, -2, 0) joined by a quarter at (-2, -5, 3): momentum (0, -2.25, 0.75)
        // over three quarters; the fourth word is the sand's own and stays.
        let mut amounts = vec![0; 27];
        amounts[a] = quarter;
        amounts[b] = quarter;
        let velocity = [-2 * VEL_ONE, -5 * VEL_ONE, 3 * VEL_ONE];
        let stroke = Stroke { pour: true, origin: [0; 3], extent: [3; 3], amounts, velocity };
        let moved = brush(&stroke, &mut state);
        assert_eq!(moved.poured, 2 * quarter as u64);
        assert_eq!(state.mass[a], half + quarter);
        assert_eq!(state.velocity[a], [0, -3 * VEL_ONE, VEL_ONE, 7]);
        // An empty voxel takes the stroke's velocity as it is.
        assert_eq!(state.velocity[b], [velocity[0], velocity[1], velocity[2], 0]);
        // A mean that does not divide: half a voxel at -1 and +2 units joined by a quarter at
        // rest, -2/3 and +4/3 units, truncated toward zero to 0 and 1 (flooring would give -1).
        let c = state.index([2, 2, 2]);
        state.mass[c] = half;
        state.velocity[c] = [-1, 2, 0, 0];
        let mut amounts = vec![0; 27];
        amounts[c] = quarter;
        brush(&Stroke { pour: true, origin: [0; 3], extent: [3; 3], amounts, velocity: [0; 3] }, &mut state);
        assert_eq!(state.velocity[c], [0, 1, 0, 0]);
    }
}
