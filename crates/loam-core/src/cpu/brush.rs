//! CPU port of `shaders/brush.wgsl` (`loam.brush`): the same edit of the state, bit for bit.

use crate::stroke::{Moved, Stroke};
use crate::units::MASS_ONE;
use crate::State;

/// `loam.brush` over the stroke's box: applies it to `state`, returns the mass it moved.
pub fn brush(stroke: &Stroke, state: &mut State) -> Moved {
    let size = state.size();
    let State { mass, velocity, .. } = state;
    brush_fields(stroke, size, mass, Some(velocity))
}

/// [`brush`] on bare fields of a `size` grid; without `velocity`, on the mass alone (which the
/// velocity does not affect: a host copy of the mass follows the GPU's exactly).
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
                let (new, at_rest) = if stroke.pour {
                    let add = amount.min(MASS_ONE.saturating_sub(m));
                    moved.poured += add as u64;
                    (m + add, m == 0 && add > 0)
                } else {
                    let take = amount.min(m);
                    moved.dug += take as u64;
                    (m - take, take > 0 && m == take)
                };
                mass[i] = new;
                if let (true, Some(v)) = (at_rest, velocity.as_deref_mut()) {
                    v[i] = [0; 4];
                }
            }
        }
    }
    moved
}
