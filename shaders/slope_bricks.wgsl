// loam.slope_bricks: the bricks the sand model's slope kernels run on, built on the GPU before
// each of them from the flags of slope_flags.wgsl. `plan_slope_heights` lists where
// loam.slope_heights measures the heights the two read. `plan_slope_flux` lists the active bricks
// holding sand that does not fall (only it can send, rests() in slope.wgsl); `plan_slope_apply`
// those and the active bricks next to one that sends (what it sends lands one voxel away). For
// any other brick loam.slope_apply would write back what it read: it is left out, so the bricks
// of falling sand cost two list passes, not the rule's loads (`copy_back` keeps the state in the
// texture advection wrote).

@group(0) @binding(0) var<uniform> bricks: BrickUniforms;
@group(0) @binding(1) var<storage, read> brick_active: array<u32>;
@group(0) @binding(2) var<storage, read> slope_resting: array<u32>;
@group(0) @binding(3) var<storage, read> slope_sending: array<u32>;
// [count, packed brick coordinates...]; the host clears the count before each plan.
@group(0) @binding(4) var<storage, read_write> slope_list: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> slope_args: array<u32>;

fn list_brick(b: u32) {
    let slot = atomicAdd(&slope_list[0], 1u);
    atomicStore(&slope_list[1u + slot], pack_brick(brick_coords(b, bricks.grid)));
}

// Whether an active brick within `reach` bricks (along x and z) of brick coordinates c holds
// sand that does not fall.
fn resting_near(c: vec3<i32>, reach: i32) -> bool {
    let g = bricks.grid;
    let lo = max(c - vec3<i32>(reach, 0, reach), vec3<i32>(0));
    let hi = min(c + vec3<i32>(reach, 0, reach), vec3<i32>(g) - vec3<i32>(1));
    var near = false;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var x = lo.x; x <= hi.x; x++) {
            let b = u32(x) + g.x * (u32(c.y) + g.y * u32(z));
            near = near || (brick_active[b] != 0u && slope_resting[b] != 0u);
        }
    }
    return near;
}

// The heights the slope kernels read: those of their bricks' columns and of the ring around.
// slope_flux runs on resting bricks and slope_apply within one brick of one (it receives what a
// resting brick sends): every brick within two of a resting one.
@compute @workgroup_size(LIST_GROUP)
fn plan_slope_heights(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b < bricks.total && resting_near(vec3<i32>(brick_coords(b, bricks.grid)), 2) {
        list_brick(b);
    }
}

@compute @workgroup_size(LIST_GROUP)
fn plan_slope_flux(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b < bricks.total && brick_active[b] != 0u && slope_resting[b] != 0u {
        list_brick(b);
    }
}

@compute @workgroup_size(LIST_GROUP)
fn plan_slope_apply(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>) {
    let b = brick_of_invocation(gid, ng);
    if b >= bricks.total || brick_active[b] == 0u {
        return;
    }
    let g = bricks.grid;
    let c = vec3<i32>(brick_coords(b, g));
    // Slope flux moves along x and z, one voxel.
    let lo = max(c - vec3<i32>(1, 0, 1), vec3<i32>(0));
    let hi = min(c + vec3<i32>(1, 0, 1), vec3<i32>(g) - vec3<i32>(1));
    var near = slope_resting[b] != 0u;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var x = lo.x; x <= hi.x; x++) {
            near = near || slope_sending[u32(x) + g.x * (u32(c.y) + g.y * u32(z))] != 0u;
        }
    }
    if near {
        list_brick(b);
    }
}

@compute @workgroup_size(1)
fn prepare_slope() {
    let a = list_args(atomicLoad(&slope_list[0]), bricks.groups_edge);
    slope_args[0] = a.x;
    slope_args[1] = a.y;
    slope_args[2] = a.z;
}
