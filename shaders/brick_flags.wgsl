// loam.brick_flags: the per-brick flags that follow from loam.bricks's choice of active bricks
// (bricks.wgsl, the dispatch before this one, which sets `brick_active`). A sleeping brick keeps
// its flags of the last step; an active one starts this step's clear, and the kernels set them
// again from what they write.

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
// 1 for an active brick, 0 otherwise (loam.bricks).
@group(0) @binding(1) var<storage, read> brick_active: array<u32>;
// Which bricks held a voxel above capacity at the end of the last step.
@group(0) @binding(2) var<storage, read> overfull_end: array<u32>;
// The same at the start of this step's overflow passes: kept for a brick that sleeps, cleared
// for an active one (advection sets it again from what it writes).
@group(0) @binding(3) var<storage, read_write> overfull_start: array<u32>;
// Which bricks held sand at the end of the last step (or were woken: set by an edit).
@group(0) @binding(4) var<storage, read> occupied_last: array<u32>;
// The same for this step: kept for a brick that sleeps, cleared for an active one (the kernels
// set it again where they leave sand).
@group(0) @binding(5) var<storage, read_write> occupied_now: array<u32>;
// Whether an active brick may hold sand in either ping-pong copy (the scatter adds the bricks
// it brings sand into): what scattering advection's resolve runs on (resolve_bricks.wgsl).
@group(0) @binding(6) var<storage, read_write> must_resolve: array<u32>;

@compute @workgroup_size(LIST_GROUP)
fn plan_brick_flags(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b >= bricks.total {
        return;
    }
    let is_active = brick_active[b] != 0u;
    overfull_start[b] = select(overfull_end[b], 0u, is_active);
    // occupied_now still holds the flags of the step before last: the other ping-pong copy.
    let sand_in_other_copy = occupied_now[b] != 0u;
    must_resolve[b] = select(0u, 1u, is_active && (occupied_last[b] != 0u || sand_in_other_copy));
    occupied_now[b] = select(occupied_last[b], 0u, is_active);
}
