// loam: the active bricks a simulation kernel runs on (group 1 of every simulation kernel: the
// advections, wind, the slope kernels and overflow; each stage binds it over its own list).
// The grid is tiled in bricks of `bricks.edge` voxels; loam.bricks lists, each step, the bricks
// that can change (see bricks.wgsl), and every kernel of the step is dispatched indirectly over
// that list: `bricks.groups_edge`^3 workgroups of WORKGROUP_EDGE^3 voxels per listed brick. A kernel
// marks a brick changed when it writes a voxel of it that differs from what the voxel held, so
// the next step's list follows the sand that moves. Skipping the other bricks is exact: a brick
// whose neighbourhood did not change in the last step cannot change in this one.


@group(1) @binding(0) var<uniform> bricks: BrickUniforms;
// [count, packed brick coordinates...], written by loam.bricks.plan_bricks.
@group(1) @binding(1) var<storage, read> brick_list: array<u32>;
// One flag per brick, set when a kernel changes a voxel of it.
@group(1) @binding(2) var<storage, read_write> brick_changed: array<atomic<u32>>;
// One flag per brick, set when a kernel leaves a voxel of it above capacity (what the next
// overflow pass runs near: overflow_bricks.wgsl).
@group(1) @binding(3) var<storage, read_write> brick_overfull: array<atomic<u32>>;
// One flag per brick, set when a kernel leaves sand in a voxel of it: where the next step's
// advection has sources (bricks.wgsl lists only those).
@group(1) @binding(4) var<storage, read_write> brick_occupied: array<atomic<u32>>;
// The rock (loam-core's solid.rs): bit i & 31 of word i >> 5 is voxel i (x fastest). Static: a
// world writes it when its state is set, so it never wakes a brick. Read only when bricks.rock.
@group(1) @binding(5) var<storage, read> solid: array<u32>;
// One flag per brick: 1 where rock lies within the reach of the rock checks a kernel makes from
// a voxel of the brick (Solid::bricks_near). Elsewhere no check loads `solid`.
@group(1) @binding(6) var<storage, read> rock_near: array<u32>;

// Whether the world holds rock: the kernels are compiled both ways (gpu/stages), so that a world
// without rock runs the code it ran before rock existed, every check folded away.
override ROCK: bool = true;

// Whether this invocation's voxel has rock within reach: set by listed_voxel.
var<private> near_rock: bool;

// Whether voxel p (inside the grid, within the checks' reach of this invocation's voxel) is rock.
// A loop rather than a branch: lavapipe runs the body of a branch that no lane takes (the load
// with it) but leaves a loop once every lane has (slope.wgsl's lanes()), so a group far from
// rock loads nothing.
fn is_rock(p: vec3<i32>) -> bool {
    if !ROCK {
        return false;
    }
    var rock = false;
    for (var n = select(0u, 1u, near_rock); n > 0u; n--) {
        let q = vec3<u32>(p);
        let i = q.x + u.size.x * (q.y + u.size.y * q.z);
        rock = ((solid[i >> 5u] >> (i & 31u)) & 1u) != 0u;
    }
    return rock;
}

// Whether sand may be at p: inside the grid and not rock. Rock bounds the sand as the grid's
// faces do, in every kernel.
fn is_open(p: vec3<i32>) -> bool {
    return in_grid(p, u.size) && !is_rock(p);
}

struct ListedVoxel {
    voxel: vec3<i32>,
    brick: u32,
    // False for the workgroups past the list's end and for voxels outside the grid.
    inside: bool,
};

// The voxel of invocation `lid` in workgroup `wg` of a dispatch of `ng` workgroups over the list.
// Shifts only: groups_edge is a power of two.
fn listed_voxel(wg: vec3<u32>, ng: vec3<u32>, lid: vec3<u32>) -> ListedVoxel {
    let w = wg.x + wg.y * ng.x;
    let shift = countTrailingZeros(bricks.groups_edge);
    let slot = w >> (3u * shift);
    if slot >= brick_list[0] {
        return ListedVoxel(vec3<i32>(0), 0u, false);
    }
    let c = unpack_brick(brick_list[1u + slot]);
    let mask = bricks.groups_edge - 1u;
    let sub = vec3<u32>(w & mask, (w >> shift) & mask, (w >> (2u * shift)) & mask);
    let v = c * bricks.edge + sub * WORKGROUP_EDGE + lid;
    let b = c.x + bricks.grid.x * (c.y + bricks.grid.y * c.z);
    // In a loop, so that a grid without rock loads no flag either (is_rock says why).
    near_rock = false;
    for (var n = select(0u, 1u, ROCK && bricks.rock != 0u); n > 0u; n--) {
        near_rock = rock_near[b] != 0u;
    }
    return ListedVoxel(vec3<i32>(v), b, all(v < u.size));
}

// The flags hold 0 or 1: a load, and a store only where the flag is still 0, rather than a
// read-modify-write per voxel (an overflow pass over overfull bricks: 5.1 -> 4.2 ms on lavapipe).
fn mark_changed(b: u32) {
    if atomicLoad(&brick_changed[b]) == 0u {
        atomicStore(&brick_changed[b], 1u);
    }
}

fn mark_overfull(b: u32) {
    if atomicLoad(&brick_overfull[b]) == 0u {
        atomicStore(&brick_overfull[b], 1u);
    }
}

fn mark_occupied(b: u32) {
    if atomicLoad(&brick_occupied[b]) == 0u {
        atomicStore(&brick_occupied[b], 1u);
    }
}
