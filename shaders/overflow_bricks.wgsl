// loam.overflow_bricks: the bricks one overflow pass runs on, built on the GPU before it: those
// within one brick of a brick holding a voxel above capacity. When no voxel is above capacity
// the list is empty and the pass dispatches nothing. Each brick's flag says whether it holds
// a voxel above capacity: a pass sets the flags of the bricks it runs on (from what it wrote);
// a brick it does not run on keeps its flag, which is still true (its voxels did not change).

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
// Flags at the start of this pass.
@group(0) @binding(1) var<storage, read> overfull_last: array<u32>;
// Flags at its end: carried here for the bricks the pass skips, cleared for those it runs on
// (the pass sets them again where a voxel stays above capacity).
@group(0) @binding(2) var<storage, read_write> overfull_next: array<u32>;
// [count, packed brick coordinates...]; the host clears the count before this pass.
@group(0) @binding(3) var<storage, read_write> overflow_list: array<atomic<u32>>;
// Indirect dispatch arguments of the pass over the list: [x, y, z].
@group(0) @binding(4) var<storage, read_write> overflow_args: array<u32>;

@compute @workgroup_size(LIST_GROUP)
fn plan_overflow(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b >= bricks.total {
        return;
    }
    let g = bricks.grid;
    let c = vec3<i32>(brick_coords(b, g));
    // A pass moves mass one voxel: receivers of an overfull voxel lie within one brick of it.
    let lo = max(c - vec3<i32>(1), vec3<i32>(0));
    let hi = min(c + vec3<i32>(1), vec3<i32>(g) - vec3<i32>(1));
    var near = false;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                near = near || overfull_last[u32(x) + g.x * (u32(y) + g.y * u32(z))] != 0u;
            }
        }
    }
    if near {
        overfull_next[b] = 0u;
        let slot = atomicAdd(&overflow_list[0], 1u);
        atomicStore(&overflow_list[1u + slot], pack_brick(vec3<u32>(c)));
    } else {
        overfull_next[b] = overfull_last[b];
    }
}

@compute @workgroup_size(1)
fn prepare_overflow() {
    let a = list_args(atomicLoad(&overflow_list[0]), bricks.groups_edge);
    overflow_args[0] = a.x;
    overflow_args[1] = a.y;
    overflow_args[2] = a.z;
}
