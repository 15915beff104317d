// loam.resolve_bricks: the bricks scattering advection's resolve runs on, after the scatter:
// the active bricks that held sand at the end of either of the last two steps (one for each
// ping-pong copy) or into which the scatter added a part. An active brick empty in both copies
// that received nothing would resolve to zeros it already holds: it is left out.

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
@group(0) @binding(1) var<storage, read> brick_active: array<u32>;
// Set by loam.bricks (sand in either copy) and by the scatter (a part arrived).
@group(0) @binding(2) var<storage, read> must_resolve: array<u32>;
// [count, packed brick coordinates...]; the host clears the count before this pass.
@group(0) @binding(3) var<storage, read_write> resolve_list: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> resolve_args: array<u32>;

@compute @workgroup_size(LIST_GROUP)
fn plan_resolve(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b >= bricks.total || brick_active[b] == 0u || must_resolve[b] == 0u {
        return;
    }
    let slot = atomicAdd(&resolve_list[0], 1u);
    atomicStore(&resolve_list[1u + slot], pack_brick(brick_coords(b, bricks.grid)));
}

@compute @workgroup_size(1)
fn prepare_resolve() {
    let a = list_args(atomicLoad(&resolve_list[0]), bricks.groups_edge);
    resolve_args[0] = a.x;
    resolve_args[1] = a.y;
    resolve_args[2] = a.z;
}
