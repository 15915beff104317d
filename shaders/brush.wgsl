// loam.brush: pour or dig sand in a box of the grid (the sandbox's tools, any embedder's edits)
// without reading the state back. The host gives the mass units each voxel of the box is to
// gain or lose (a sphere, weighted towards its centre: stroke.rs); this kernel applies them
// against the state: pouring never fills a voxel beyond its capacity, digging never takes more
// than a voxel holds, and soil that appears in an empty voxel takes the stroke's velocity (0 for
// a brush: at rest); poured onto sand, it joins the sand's momentum, mass-weighted (so a source's
// stream tends to the source's speed however full its voxels are); soil that empties one leaves
// it at rest. Sources and sinks are strokes a
// world applies every step (exchange.rs). It counts the mass
// it moved exactly (64-bit, from two u32 atomics) and marks the bricks it changed, so they wake.

struct BrushUniforms {
    // First voxel of the box.
    origin: vec3<u32>,
    // 1 to pour, 0 to dig.
    pour: u32,
    // Voxels of the box per axis.
    extent: vec3<u32>,
    _pad: u32,
    // The velocity of the sand poured (a source's; 0 for the brush).
    velocity: vec4<i32>,
};

// Read from a storage buffer, not a uniform one: lavapipe recompiles (and never frees) a kernel
// at each dispatch whose uniform values it could fold into it (tests/memory.rs).
@group(0) @binding(0) var<storage, read> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(4) var velocity_out: texture_storage_3d<rgba32sint, write>;
@group(0) @binding(5) var<storage, read> stroke: BrushUniforms;
// Mass units per voxel of the box, x fastest.
@group(0) @binding(6) var<storage, read> amounts: array<u32>;
// [poured lo, hi, dug lo, hi] since the brush's counters were last cleared.
@group(0) @binding(7) var<storage, read_write> moved: array<atomic<u32>>;
// The world's change flags that the next step plans from.
@group(0) @binding(8) var<storage, read_write> changed_next: array<atomic<u32>>;
@group(0) @binding(9) var<uniform> bricks: BrickUniforms;
// The world's occupancy flags that the next step plans from.
@group(0) @binding(10) var<storage, read_write> occupied: array<atomic<u32>>;

fn count_moved(at: u32, n: u32) {
    let old = atomicAdd(&moved[at], n);
    atomicAdd(&moved[at + 1u], select(0u, 1u, old > 0xFFFFFFFFu - n));
}

// One axis of the velocity of m units at v joined by add units poured at s: their momentum over
// their mass, truncated toward zero (cpu/brush.rs: poured_velocity).
fn poured_velocity(m: u32, v: i32, add: u32, s: i32) -> i32 {
    let sum = add_wide(momentum(m, v), momentum(add, s));
    return mean_of(sum.x, sum.y, m + add);
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn brush(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid >= stroke.extent) {
        return;
    }
    let p = stroke.origin + gid;
    if any(p >= u.size) {
        return;
    }
    let x = vec3<i32>(p);
    let m_in = load_u(mass_in, x).x;
    var m = m_in;
    var v = load_i(velocity_in, x);
    let amount = amounts[gid.x + stroke.extent.x * (gid.y + stroke.extent.y * gid.z)];
    if stroke.pour == 1u {
        let add = min(amount, select(0u, MASS_ONE - m, m < MASS_ONE));
        if add > 0u {
            if m == 0u {
                v = stroke.velocity;
            } else {
                // Poured onto sand: the two momenta, mass-weighted.
                let s = stroke.velocity;
                v = vec4<i32>(poured_velocity(m, v.x, add, s.x), poured_velocity(m, v.y, add, s.y), poured_velocity(m, v.z, add, s.z), v.w);
            }
            m += add;
            count_moved(0u, add);
        }
    } else {
        let take = min(amount, m);
        if take > 0u {
            m -= take;
            if m == 0u {
                v = vec4<i32>(0);
            }
            count_moved(2u, take);
        }
    }
    textureStore(mass_out, STORE_AT(x), vec4<u32>(m, 0u, 0u, 0u));
    textureStore(velocity_out, STORE_AT(x), v);
    if m != m_in {
        let c = p / bricks.edge;
        let b = c.x + bricks.grid.x * (c.y + bricks.grid.y * c.z);
        atomicOr(&changed_next[b], 1u);
        if m != 0u {
            atomicOr(&occupied[b], 1u);
        }
    }
}
