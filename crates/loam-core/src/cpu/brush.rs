//! CPU port of `shaders/brush.wgsl` (`loam.brush`): the same edit of the state, bit for bit.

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
