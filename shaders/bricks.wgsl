// loam.bricks: the list of bricks one step runs on, built on the GPU (nothing is read back).
// A brick is active when a brick within `bricks.reach` of it (Chebyshev distance, in bricks)
// changed in the last step, or was woken by an edit (the host or the brush sets its flag).
// Everything a step computes for a voxel depends only on voxels within advection's K, wind's
// one and one per overflow pass; `reach` covers that distance, so a brick left out would have
// computed exactly what it holds (and both ping-pong copies hold it: it was quiet all last step).

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
// Set by the last step's kernels (or by a wake); read here.
@group(0) @binding(1) var<storage, read> changed_last: array<u32>;
// This step's flags: cleared here, set by this step's kernels.
@group(0) @binding(2) var<storage, read_write> changed_now: array<u32>;
// [count, brick ids...]; the host clears the count before this pass.
@group(0) @binding(3) var<storage, read_write> active_list: array<atomic<u32>>;
// Indirect dispatch arguments of the step's kernels over the list: [x, y, z].
@group(0) @binding(4) var<storage, read_write> dispatch_args: array<u32>;

@compute @workgroup_size(LIST_GROUP)
fn plan_bricks(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = gid.x + gid.y * ng.x * LIST_GROUP;
    if b >= bricks.total {
        return;
    }
    let g = bricks.grid;
    let c = vec3<i32>(vec3<u32>(b % g.x, (b / g.x) % g.y, b / (g.x * g.y)));
    let r = i32(bricks.reach);
    let lo = max(c - vec3<i32>(r), vec3<i32>(0));
    let hi = min(c + vec3<i32>(r), vec3<i32>(g) - vec3<i32>(1));
    var near_change = false;
    for (var z = lo.z; z <= hi.z && !near_change; z++) {
        for (var y = lo.y; y <= hi.y && !near_change; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                if changed_last[u32(x) + g.x * (u32(y) + g.y * u32(z))] != 0u {
                    near_change = true;
                    break;
                }
            }
        }
    }
    changed_now[b] = 0u;
    if near_change {
        let slot = atomicAdd(&active_list[0], 1u);
        atomicStore(&active_list[1u + slot], b);
    }
}

// One invocation: the list's count, as workgroups (groups_edge^3 per brick) in at most
// MAX_GROUPS per dimension.
@compute @workgroup_size(1)
fn prepare_bricks() {
    let ge = bricks.groups_edge;
    let groups = atomicLoad(&active_list[0]) * ge * ge * ge;
    let x = min(groups, MAX_GROUPS);
    dispatch_args[0] = x;
    dispatch_args[1] = select(1u, (groups + x - 1u) / max(x, 1u), x > 0u);
    dispatch_args[2] = 1u;
}
