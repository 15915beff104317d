// loam: the sand model's resting flag per brick (gpu/world.rs, `slope_resting`, cleared at the
// start of each step). Advection flags a brick where it leaves sand that does not fall: the only
// sand the rule can move or slide (rests() in slope.wgsl). Wind, which runs between them, cannot
// stop a fall that matters there: rests() needs full sand under the voxel, which shelters it
// from wind along y, and wind along x or z leaves the vertical speed alone. loam.slope_flux and loam.slope_apply test the flag, uniform over
// a brick's workgroups, so the bricks of falling sand skip the rule's loads; the CPU port
// (cpu/slope.rs) runs the rule everywhere, with the same result. Kernels that include this
// declare `slope_resting: array<atomic<u32>>` in group 0.

// Flags brick b when a voxel of it ends with `total` sand and a vertical speed vy that does not
// fall; with flow, any sand (the pull moves sand that touches sand below it, falling or not).
fn mark_resting(b: u32, total: u32, vy: i32) {
    if sand_model() && total != 0u && (vy >= 0 || u.flow != 0u) && atomicLoad(&slope_resting[b]) == 0u {
        atomicStore(&slope_resting[b], 1u);
    }
}
