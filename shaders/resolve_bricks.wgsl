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
    let b = gid.x + gid.y * ng.x * LIST_GROUP;
    if b >= bricks.total || brick_active[b] == 0u || must_resolve[b] == 0u {
        return;
    }
    let g = bricks.grid;
    let c = vec3<u32>(b % g.x, (b / g.x) % g.y, b / (g.x * g.y));
    let slot = atomicAdd(&resolve_list[0], 1u);
    atomicStore(&resolve_list[1u + slot], pack_brick(c));
}

@compute @workgroup_size(1)
fn prepare_resolve() {
    let ge = bricks.groups_edge;
    let groups = atomicLoad(&resolve_list[0]) * ge * ge * ge;
    let x = min(groups, MAX_GROUPS);
    resolve_args[0] = x;
    resolve_args[1] = select(1u, (groups + x - 1u) / max(x, 1u), x > 0u);
    resolve_args[2] = 1u;
}
