//! Rock: a static solid field, one flag per voxel, packed 32 voxels to a u32 (the layout the
//! kernels read, `solid` in `shaders/brick_list.wgsl`).
//!
//! A flag, not a fraction: a voxel is rock or holds sand, so its capacity is 0 or 1 and every
//! rule of the models (locking, rest, the overflow receivers, the slope's support) needs only
//! "is this voxel open?", which the grid's own boundary already answers. Fractional rock would
//! change every voxel's capacity and the Marching Cubes level with it.
//!
//! A grid without rock holds no words at all, and the kernels skip the load (`bricks.rock`).

use crate::memory::{filled, voxel_count};
use crate::{Error, Result};

/// Which voxels of a grid are rock. x fastest, then y, then z, like the state's fields.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Solid {
    size: [u32; 3],
    /// Bit `i & 31` of word `i >> 5` is voxel `i`; empty when no voxel is rock.
    words: Vec<u32>,
    count: u64,
}

impl Solid {
    /// No rock in a grid of `size`.
    pub fn empty(size: [u32; 3]) -> Self {
        Self { size, words: Vec::new(), count: 0 }
    }

    /// Rock where `flags` is true (x fastest). Fails on a length other than the grid's.
    pub fn from_flags(size: [u32; 3], flags: &[bool]) -> Result<Self> {
        let n = voxel_count(size);
        if flags.len() != n {
            return Err(Error::FieldLength { field: "solid", got: flags.len(), expected: n });
        }
        let mut solid = Self::empty(size);
        for (i, _) in flags.iter().enumerate().filter(|(_, &f)| f) {
            solid.set(i, true)?;
        }
        Ok(solid)
    }

    /// The grid size.
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Whether no voxel is rock.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// How many voxels are rock.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Whether voxel `i` (its index, x fastest) is rock.
    pub fn contains(&self, i: usize) -> bool {
        self.words.get(i >> 5).is_some_and(|w| (w >> (i & 31)) & 1 != 0)
    }

    /// Whether voxel `p`, inside the grid, is rock.
    pub fn at(&self, p: [i32; 3]) -> bool {
        if self.count == 0 {
            return false;
        }
        let [x, y, _] = self.size.map(|d| d as usize);
        self.contains(p[0] as usize + x * (p[1] as usize + y * p[2] as usize))
    }

    /// Makes voxel `i` rock or open. Fails only when the words cannot be allocated.
    pub fn set(&mut self, i: usize, rock: bool) -> Result<()> {
        if self.words.is_empty() {
            if !rock {
                return Ok(());
            }
            self.words = filled(voxel_count(self.size).div_ceil(32), 0, "the solid field")?;
        }
        let (w, bit) = (i >> 5, 1u32 << (i & 31));
        let was = self.words[w] & bit != 0;
        if was != rock {
            self.words[w] ^= bit;
            if rock {
                self.count += 1;
            } else {
                self.count -= 1;
            }
        }
        Ok(())
    }

    /// One flag per brick of `tiling` (x fastest): 1 where a rock voxel lies within `reach`
    /// voxels (per axis) of the brick, else 0. The kernels check for rock only from bricks
    /// flagged (`rock_near` in brick_list.wgsl), so what lies far from rock pays nothing for it.
    pub fn bricks_near(&self, tiling: &crate::tiling::BrickUniforms, reach: u32) -> Vec<u32> {
        let g = tiling.grid.map(|v| v as usize);
        let mut near = vec![0u32; g[0] * g[1] * g[2]];
        if self.count == 0 {
            return near;
        }
        let [sx, sy, _] = self.size.map(|d| d as usize);
        let (edge, reach) = (tiling.edge as usize, reach as usize);
        for (w, &word) in self.words.iter().enumerate().filter(|(_, &w)| w != 0) {
            for bit in (0..32).filter(|b| word >> b & 1 != 0) {
                let i = w * 32 + bit;
                let p = [i % sx, (i / sx) % sy, i / (sx * sy)];
                // The bricks whose voxels lie within `reach` of p.
                let lo = p.map(|c| c.saturating_sub(reach) / edge);
                let hi = [0, 1, 2].map(|a| ((p[a] + reach) / edge).min(g[a] - 1));
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            near[x + g[0] * (y + g[1] * z)] = 1;
                        }
                    }
                }
            }
        }
        near
    }

    /// One flag per voxel, x fastest.
    pub fn flags(&self) -> Vec<bool> {
        (0..voxel_count(self.size)).map(|i| self.contains(i)).collect()
    }

    /// The packed words (empty when no voxel is rock): a body frame uploads a range of them.
    pub(crate) fn words(&self) -> &[u32] {
        &self.words
    }

    /// The packed words the kernels read: at least one, so the buffer can be bound.
    pub fn gpu_words(&self) -> Vec<u32> {
        if self.words.is_empty() {
            vec![0]
        } else {
            self.words.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_round_trip_and_are_counted() {
        let size = [5, 3, 4];
        let flags: Vec<bool> = (0..60).map(|i| i % 7 == 0 || i == 59).collect();
        let solid = Solid::from_flags(size, &flags).unwrap();
        assert_eq!(solid.flags(), flags);
        assert_eq!(solid.count(), flags.iter().filter(|&&f| f).count() as u64);
        assert!(solid.at([4, 2, 3]) && !solid.at([1, 0, 0]) && solid.at([2, 1, 0]));
        let mut s = solid.clone();
        s.set(59, false).unwrap();
        s.set(59, false).unwrap();
        assert_eq!(s.count(), solid.count() - 1);
        assert!(Solid::empty(size).is_empty() && Solid::empty(size).gpu_words() == vec![0]);
        assert!(matches!(Solid::from_flags(size, &[true; 3]), Err(Error::FieldLength { field: "solid", got: 3, expected: 60 })));
    }
}
