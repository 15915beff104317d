//! CPU port of `shaders/bricks.wgsl` and of the change flags the kernels set
//! (`shaders/brick_list.wgsl`): which bricks a step runs on. The CPU world itself stays dense;
//! these say what the GPU world's list must be, for the tests.

use crate::tiling::BrickUniforms;

/// `loam.bricks.plan_bricks`: the bricks within `reach` (Chebyshev, in bricks; `reach + lift`
/// above a change, `reach + sink` below it) of a brick flagged in `changed_last`, in increasing
/// id (the GPU list holds them in any order).
pub fn plan_bricks(bricks: &BrickUniforms, changed_last: &[bool]) -> Vec<u32> {
    let g = bricks.grid.map(|d| d as i64);
    let r = bricks.reach as i64;
    let (lift, sink) = (bricks.lift as i64, bricks.sink as i64);
    (0..bricks.total)
        .filter(|&b| {
            let b = b as i64;
            let c = [b % g[0], (b / g[0]) % g[1], b / (g[0] * g[1])];
            let lo = [(c[0] - r).max(0), (c[1] - r - lift).max(0), (c[2] - r).max(0)];
            let hi = [(c[0] + r).min(g[0] - 1), (c[1] + r + sink).min(g[1] - 1), (c[2] + r).min(g[2] - 1)];
            (lo[2]..=hi[2]).any(|z| {
                (lo[1]..=hi[1]).any(|y| (lo[0]..=hi[0]).any(|x| changed_last[(x + g[0] * (y + g[1] * z)) as usize]))
            })
        })
        .collect()
}

/// `mark_changed` over a whole kernel: sets the flag of every brick in which `before` and
/// `after` differ (a field of one kernel's input and output).
pub fn mark_changed<T: PartialEq>(bricks: &BrickUniforms, size: [u32; 3], before: &[T], after: &[T], changed: &mut [bool]) {
    mark_where(bricks, size, before.iter().zip(after).map(|(a, b)| a != b), changed);
}

/// Sets the flag of every brick holding a voxel for which `flagged` (one item per voxel, in
/// voxel order) is true.
pub fn mark_where(bricks: &BrickUniforms, size: [u32; 3], flagged: impl Iterator<Item = bool>, changed: &mut [bool]) {
    let (sx, sy) = (size[0] as usize, size[1] as usize);
    for (i, f) in flagged.enumerate() {
        if f {
            let p = [i % sx, (i / sx) % sy, i / (sx * sy)].map(|v| v as u32 / bricks.edge);
            changed[(p[0] + bricks.grid[0] * (p[1] + bricks.grid[1] * p[2])) as usize] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SimParams;

    #[test]
    fn a_change_reaches_the_bricks_within_reach_and_no_further() {
        let params = SimParams { passes: 4, ..SimParams::seed() };
        // K 1 + 4 passes = 5 voxels: one brick of 8, two of 4.
        let b8 = BrickUniforms::new([40, 16, 24], 8, &params).unwrap();
        assert_eq!((b8.grid, b8.reach, b8.total), ([5, 2, 3], 1, 30));
        let b4 = BrickUniforms::new([40, 16, 24], 4, &params).unwrap();
        assert_eq!(b4.reach, 2);
        // The sand model adds its slope's reach (3): 8 voxels, one brick; upward its rest's look
        // down (8), then the slope rule's (8, of which reach counts 3) more: 21 voxels, two
        // bricks more.
        let sand = BrickUniforms::new([16, 40, 8], 8, &SimParams { passes: 4, ..SimParams::default() }).unwrap();
        assert_eq!((sand.grid, sand.reach, sand.lift, sand.sink), ([2, 5, 1], 1, 2, 0));
        let mut low = vec![false; sand.total as usize];
        low[0] = true;
        assert_eq!(plan_bricks(&sand, &low), (0..8).collect::<Vec<u32>>(), "three bricks above a change, one beside it");
        let mut high = vec![false; sand.total as usize];
        high[8] = true;
        assert_eq!(plan_bricks(&sand, &high), vec![6, 7, 8, 9], "one brick below it");
        // With flow, up and down the pull's deep heights (DEEP_WINDOW 15 - 2 = 13) more: 21
        // voxels, two bricks more below; 34 above, four more (the whole grid here).
        let flow = BrickUniforms::new([16, 40, 8], 8, &SimParams { passes: 4, flow: true, ..SimParams::default() }).unwrap();
        assert_eq!((flow.reach, flow.lift, flow.sink), (1, 4, 2));
        assert_eq!(plan_bricks(&flow, &low), (0..10).collect::<Vec<u32>>(), "four bricks above a change");
        assert_eq!(plan_bricks(&flow, &high), (2..10).collect::<Vec<u32>>(), "three bricks below it");
        let mut changed = vec![false; b8.total as usize];
        assert!(plan_bricks(&b8, &changed).is_empty(), "nothing changed: nothing runs");
        changed[0] = true;
        assert_eq!(plan_bricks(&b8, &changed), vec![0, 1, 5, 6, 10, 11, 15, 16], "the corner brick and its neighbours");
        let mut flags = vec![false; b8.total as usize];
        let before = vec![0u32; 40 * 16 * 24];
        let mut after = before.clone();
        after[39 + 40 * (15 + 16 * 23)] = 1;
        mark_changed(&b8, [40, 16, 24], &before, &after, &mut flags);
        assert_eq!(flags.iter().filter(|&&f| f).count(), 1);
        assert!(flags[29], "the last voxel is in the last brick");
    }

    #[test]
    fn bad_brick_edges_are_refused() {
        let params = SimParams::default();
        for edge in [0, 2, 6, 12, 36, 64] {
            assert!(BrickUniforms::new([8, 8, 8], edge, &params).is_err(), "edge {edge}");
        }
    }
}
