//! CPU port of `shaders/brush.wgsl` (`loam.brush`): the same edit of the state, bit for bit.

use crate::gpu::brush::Stroke;
use crate::units::MASS_ONE;
use crate::State;

/// Mass a stroke moved, in mass units.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Moved {
    /// Added by pouring.
    pub poured: u64,
    /// Removed by digging.
    pub dug: u64,
}

/// `loam.brush` over the stroke's box: applies it to `state`, returns the mass it moved.
pub fn brush(stroke: &Stroke, state: &mut State) -> Moved {
    let mut moved = Moved::default();
    let size = state.size();
    let e = stroke.extent;
    for z in 0..e[2] {
        for y in 0..e[1] {
            for x in 0..e[0] {
                let p = [stroke.origin[0] + x, stroke.origin[1] + y, stroke.origin[2] + z];
                if (0..3).any(|a| p[a] >= size[a]) {
                    continue;
                }
                let i = state.index(p);
                let amount = stroke.amounts[(x + e[0] * (y + e[1] * z)) as usize];
                let m = state.mass[i];
                if stroke.pour {
                    let add = amount.min(MASS_ONE.saturating_sub(m));
                    if add > 0 {
                        if m == 0 {
                            state.velocity[i] = [0; 4];
                        }
                        state.mass[i] = m + add;
                        moved.poured += add as u64;
                    }
                } else {
                    let take = amount.min(m);
                    if take > 0 {
                        state.mass[i] = m - take;
                        if m == take {
                            state.velocity[i] = [0; 4];
                        }
                        moved.dug += take as u64;
                    }
                }
            }
        }
    }
    moved
}
