// loam.bricks: the list of bricks one step runs on, built on the GPU (nothing is read back).
// A brick is active when a brick within `bricks.reach` of it (Chebyshev distance, in bricks)
// changed in the last step, or was woken by an edit (the host or the brush sets its flag).
// Everything a step computes for a voxel depends only on voxels within advection's K, wind's
// one and one per overflow pass; `reach` covers that distance, so a brick left out would have
// computed exactly what it holds (and both ping-pong copies hold it: it was quiet all last step).
// The per-brick flags that follow from being active are loam.brick_flags's (brick_flags.wgsl),
// the next dispatch: together the two would bind more storage buffers than WebGPU's default 8.

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
// Set by the last step's kernels (or by a wake); read here.
@group(0) @binding(1) var<storage, read> changed_last: array<u32>;
// This step's flags: cleared here, set by this step's kernels.
@group(0) @binding(2) var<storage, read_write> changed_now: array<u32>;
// The active bricks, [count, packed brick coordinates...]; the host clears the count before this pass.
@group(0) @binding(3) var<storage, read_write> active_list: array<atomic<u32>>;
// The bricks holding sand among the active ones and those within `bricks.source_reach` of
// them: where scattering advection has sources to run ([count, brick ids...]).
@group(0) @binding(4) var<storage, read_write> source_list: array<atomic<u32>>;
// 1 for an active brick, 0 otherwise.
@group(0) @binding(5) var<storage, read_write> brick_active: array<u32>;
// Indirect dispatch arguments over the two lists: [x, y, z] of the active list, then the sources'.
@group(0) @binding(6) var<storage, read_write> dispatch_args: array<u32>;
// Which bricks held sand at the end of the last step (or were woken: set by an edit).
@group(0) @binding(7) var<storage, read> occupied_last: array<u32>;

@compute @workgroup_size(LIST_GROUP)
fn plan_bricks(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b >= bricks.total {
        return;
    }
    let g = bricks.grid;
    let c = vec3<i32>(brick_coords(b, g));
    let r = i32(bricks.reach + bricks.source_reach);
    let lift = i32(bricks.lift);
    let sink = i32(bricks.sink);
    let lo = max(c - vec3<i32>(r, r + lift, r), vec3<i32>(0));
    let hi = min(c + vec3<i32>(r, r + sink, r), vec3<i32>(g) - vec3<i32>(1));
    // Chebyshev distance (in bricks) to the nearest brick that changed, up to r + 1; a change
    // below counts `lift` bricks nearer, one above `sink`.
    var nearest = r + 1;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                if changed_last[u32(x) + g.x * (u32(y) + g.y * u32(z))] != 0u {
                    let d = vec3<i32>(x, y, z) - c;
                    let dy = select(max(0, d.y - sink), max(0, -d.y - lift), d.y < 0);
                    nearest = min(nearest, max(abs(d.x), max(dy, abs(d.z))));
                }
            }
        }
    }
    changed_now[b] = 0u;
    let is_active = nearest <= i32(bricks.reach);
    brick_active[b] = select(0u, 1u, is_active);
    if is_active {
        let slot = atomicAdd(&active_list[0], 1u);
        atomicStore(&active_list[1u + slot], pack_brick(vec3<u32>(c)));
    }
    // A brick without sand has no sources for advection.
    if nearest <= r && occupied_last[b] != 0u {
        let slot = atomicAdd(&source_list[0], 1u);
        atomicStore(&source_list[1u + slot], pack_brick(vec3<u32>(c)));
    }
}

fn write_args(at: u32, listed: u32) {
    let a = list_args(listed, bricks.groups_edge);
    dispatch_args[at] = a.x;
    dispatch_args[at + 1u] = a.y;
    dispatch_args[at + 2u] = a.z;
}

// One invocation: each list's count as indirect dispatch arguments.
@compute @workgroup_size(1)
fn prepare_bricks() {
    write_args(0u, atomicLoad(&active_list[0]));
    write_args(3u, atomicLoad(&source_list[0]));
}
