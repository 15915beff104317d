// loam.overflow: one pass of overflow management (seed section 3.1.1).
// Runs on the bricks near a voxel above capacity (overflow_bricks.wgsl), then `copy_back` puts
// the result into the texture the pass read: the passes run in place, and cost nothing when no
// voxel is above capacity.
// A voxel above capacity sends its excess (mass - MASS_ONE) to the receivers of the heuristic;
// a receiver outside the grid or in rock refuses, and that share stays. Each invocation gathers what its
// senders send it, so the pass needs no atomics. Integer shares; the remainder of a division
// goes to the voxel above (heuristics 2 and 3) or stays (heuristic 4), so nothing is ever dropped.
//
//   1: all of the excess to the voxel above (0,+1,0).
//   2: evenly to the 6 face neighbours (+-x, +-y, +-z); remainder to the voxel above.
//   3: to the 3x3 voxels of the layer above, weights 4 centre / 2 edge / 1 corner (of 16);
//      remainder to the centre.
//   4: evenly to the 4 face neighbours on the same level (+-x, +-z); remainder stays.
//
// A voxel's senders are the voxels at minus the receiver offsets, so an invocation loads only
// the masses of its own senders (1, 6, 9 or 4 of them); its outgoing shares need only to know
// which receivers are open (is_open).

override HEURISTIC: u32 = 1u;

@group(0) @binding(0) var<uniform> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var mass_out: texture_storage_3d<r32uint, write>;

// The receiver offsets of every heuristic in one table; heuristic h uses a run of it (receivers).
const RECEIVERS = array<vec3<i32>, 14>(
    vec3<i32>(0, -1, 0),                                                              // 2
    vec3<i32>(1, 0, 0), vec3<i32>(-1, 0, 0), vec3<i32>(0, 0, 1), vec3<i32>(0, 0, -1), // 2, 4
    vec3<i32>(0, 1, 0),                                                               // 1, 2, 3
    vec3<i32>(1, 1, 0), vec3<i32>(-1, 1, 0), vec3<i32>(0, 1, 1), vec3<i32>(0, 1, -1), // 3
    vec3<i32>(1, 1, 1), vec3<i32>(-1, 1, 1), vec3<i32>(1, 1, -1), vec3<i32>(-1, 1, -1), // 3
);

// The run of RECEIVERS that HEURISTIC sends to: (first, count).
fn receivers() -> vec2<i32> {
    switch HEURISTIC {
        case 1u: {
            return vec2<i32>(5, 1);
        }
        case 2u: {
            return vec2<i32>(0, 6);
        }
        case 3u: {
            return vec2<i32>(5, 9);
        }
        default: {
            return vec2<i32>(1, 4);
        }
    }
}

fn excess_at(p: vec3<i32>) -> u32 {
    if !in_grid(p, u.size) {
        return 0u;
    }
    let m = load_u(mass_in, p).x;
    return select(0u, m - MASS_ONE, m > MASS_ONE);
}

// What a voxel with excess e sends to its receiver at offset o (one of receivers()).
fn overflow_share(e: u32, o: vec3<i32>) -> u32 {
    switch HEURISTIC {
        case 1u: {
            return e;
        }
        case 2u: {
            if o.y == 1 {
                return e / 6u + e % 6u;
            }
            return e / 6u;
        }
        case 3u: {
            let base = e >> 4u;
            let ring = abs(o.x) + abs(o.z);
            if ring == 0 {
                return 4u * base + (e & 15u);
            }
            if ring == 1 {
                return 2u * base;
            }
            return base;
        }
        default: {
            return e / 4u;
        }
    }
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn overflow(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    let m_in = load_u(mass_in, x).x;
    var m = m_in;
    let e_self = select(0u, m_in - MASS_ONE, m_in > MASS_ONE);
    let receiving = !is_rock(x);
    let r = receivers();
    for (var k = r.x; k < r.x + r.y; k++) {
        let o = RECEIVERS[k];
        // Outgoing: only to open receivers.
        if e_self != 0u && is_open(x + o) {
            m -= overflow_share(e_self, o);
        }
        if !receiving {
            continue;
        }
        // Incoming: from the sender for which this voxel is the receiver at offset o.
        let e = excess_at(x - o);
        if e != 0u {
            m += overflow_share(e, o);
        }
    }
    textureStore(mass_out, STORE_AT(x), vec4<u32>(m, 0u, 0u, 0u));
    if m != m_in {
        mark_changed(at.brick);
    }
    if m > MASS_ONE {
        mark_overfull(at.brick);
    }
    if m != 0u {
        mark_occupied(at.brick);
    }
}

// After a pass, over the same bricks, with the two textures swapped: puts what the pass wrote
// back into the texture it read, so that the passes run in place and skip what they skip.
@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn copy_back(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    textureStore(mass_out, STORE_AT(x), load_u(mass_in, x));
}
