// loam.advect_scatter: the same advection as loam.advect (gather), computed by scattering, so
// that its cost does not grow with K: each non-empty voxel adds its eight overlap parts and
// their momenta into accumulators with integer atomics (`scatter`), then each voxel turns its
// sums into mass and velocity (`resolve`). Integer sums do not depend on the order of the adds,
// so the result is the gather's to the last bit (tests/gpu_matches_cpu.rs).
//
// Accumulators, ACC_WORDS u32 per voxel: [total mass, momentum x lo, hi, y lo, hi, z lo, hi,
// offset]; a momentum is the 64-bit two's-complement sum of part * velocity, the offset the
// largest fraction carried by a part (the sand model's, contact.wgsl; 0 in the seed's). Zero between steps: resolve
// clears what it reads, and scatter adds only into voxels of active bricks, which resolve reads.
//
// `scatter` runs on the active bricks and the sources around them (within K); a source adds
// only into voxels of active bricks (the rest sleep: their sums would be thrown away).

@group(0) @binding(0) var<uniform> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(4) var velocity_out: texture_storage_3d<rgba32sint, write>;
@group(0) @binding(5) var<storage, read_write> acc: array<atomic<u32>>;
// One flag per brick: 1 when the brick is on this step's active list.
@group(0) @binding(6) var<storage, read> brick_active: array<u32>;
// Set for the bricks a part arrives in (see resolve_bricks.wgsl).
@group(0) @binding(7) var<storage, read_write> must_resolve: array<atomic<u32>>;
// The sand model's resting flags (slope_flags.wgsl).
@group(0) @binding(8) var<storage, read_write> slope_resting: array<atomic<u32>>;


fn voxel_index(p: vec3<i32>) -> u32 {
    let q = vec3<u32>(p);
    return q.x + u.size.x * (q.y + u.size.y * q.z);
}

fn brick_of(p: vec3<i32>) -> u32 {
    let c = vec3<u32>(p) / bricks.edge;
    return c.x + bricks.grid.x * (c.y + bricks.grid.y * c.z);
}

// Adds a signed 64-bit value (two's complement, as lo/hi) into two u32 atomics: the carry out
// of the low word goes into the high word, so the final pair is the exact sum in any order.
// The high word's add is left out when it adds zero (a small positive value without a carry, a
// small negative one with): most of them, since |part * v| is mostly below 2^32.
fn add_wide_atomic(at: u32, v: vec2<u32>) {
    let old = atomicAdd(&acc[at], v.x);
    let carry = select(0u, 1u, old > 0xFFFFFFFFu - v.x);
    let hi = v.y + carry;
    if hi != 0u {
        atomicAdd(&acc[at + 1u], hi);
    }
}

fn add_part(t: vec3<i32>, part: u32, v: vec3<i32>, offset: u32) {
    let at = voxel_index(t) * ACC_WORDS;
    atomicAdd(&acc[at], part);
    if v.x != 0 { add_wide_atomic(at + 1u, momentum(part, v.x)); }
    if v.y != 0 { add_wide_atomic(at + 3u, momentum(part, v.y)); }
    if v.z != 0 { add_wide_atomic(at + 5u, momentum(part, v.z)); }
    if offset != 0u { atomicMax(&acc[at + 7u], offset); }
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn scatter(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let s = at.voxel;
    let m = load_mass(s);
    if m == 0u {
        return;
    }
    let v4 = load_i(velocity_in, s);
    let v = v4.xyz;
    let moving = moving_mass(s, v4, m);
    let d = displacement(v4, moving);
    let offset = next_offset(v4, moving);
    let lo = d >> vec3<u32>(FRAC_BITS);
    let source_active = brick_active[at.brick] != 0u;
    // A source around the active bricks matters only if a part of it lands in one.
    if !source_active && !reaches_active(s, lo) {
        return;
    }
    // The eight parts first, then a loop over the non-empty ones only. On a SIMD adapter the
    // lanes of a group run a loop as long as its longest lane, and lavapipe runs the body of a
    // branch that no lane takes: a loop is what skips work. So a group of voxels at rest (one
    // part each) or of full sand falling by whole voxels sends one part, not eight.
    var parts: array<u32, 8>;
    var sending = 0u;
    for (var c = 0u; c < 8u; c++) {
        parts[c] = part_of(m, d, lo + corner(c));
        if parts[c] != 0u {
            sending |= 1u << c;
        }
    }
    loop {
        if sending == 0u {
            break;
        }
        let c = countTrailingZeros(sending);
        sending &= sending - 1u;
        send_part(s, lo + corner(c), parts[c], v, offset, source_active);
    }
}

// Cell c (x + 2y + 4z) of the 2x2x2 block a displaced voxel overlaps.
fn corner(c: u32) -> vec3<i32> {
    return vec3<i32>(vec3<u32>(c, c >> 1u, c >> 2u) & vec3<u32>(1u));
}

// Whether a cell of the 2x2x2 block at s + lo (clamped to the grid: parts outside it come
// back to the source) lies in an active brick. At most two bricks per axis.
fn reaches_active(s: vec3<i32>, lo: vec3<i32>) -> bool {
    let top = vec3<i32>(u.size) - vec3<i32>(1);
    let b0 = vec3<u32>(clamp(s + lo, vec3<i32>(0), top)) / bricks.edge;
    let b1 = vec3<u32>(clamp(s + lo + vec3<i32>(1), vec3<i32>(0), top)) / bricks.edge;
    var reaches = false;
    for (var c = 0u; c < 8u; c++) {
        let b = select(b0, b1, (vec3<u32>(c, c >> 1u, c >> 2u) & vec3<u32>(1u)) == vec3<u32>(1u));
        reaches = reaches || brick_active[b.x + bricks.grid.x * (b.y + bricks.grid.y * b.z)] != 0u;
    }
    return reaches;
}

// Where one part of source s goes: its own voxel, back to s when the target is locked
// (backflow, with zero velocity) when the target is locked, or into an active target.
fn send_part(s: vec3<i32>, o: vec3<i32>, part: u32, v: vec3<i32>, offset: u32, source_active: bool) {
    let t = s + o;
    if all(o == vec3<i32>(0)) {
        if source_active {
            add_part(s, part, v, offset);
        }
    } else if is_locked(t) {
        if source_active {
            atomicAdd(&acc[voxel_index(s) * ACC_WORDS], part);
        }
    } else {
        let tb = brick_of(t);
        if brick_active[tb] != 0u {
            add_part(t, part, v, offset);
            if atomicLoad(&must_resolve[tb]) == 0u {
                atomicStore(&must_resolve[tb], 1u);
            }
        }
    }
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn resolve(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    let i = voxel_index(x) * ACC_WORDS;
    // Read and clear in one: the accumulators are zero again for the next step. A voxel that
    // received nothing has no momentum either (every part added is above zero).
    var w: array<u32, 8>;
    // Nothing else touches the accumulators in this pass, so a load and a store do what an
    // exchange would, without a read-modify-write per word.
    w[0] = atomicLoad(&acc[i]);
    if w[0] != 0u {
        atomicStore(&acc[i], 0u);
        for (var k = 1u; k < ACC_WORDS; k++) {
            w[k] = atomicLoad(&acc[i + k]);
            atomicStore(&acc[i + k], 0u);
        }
    }
    let total = w[0];
    var v_new = vec3<i32>(mean_of(w[1], w[2], total), mean_of(w[3], w[4], total), mean_of(w[5], w[6], total));
    if total != 0u {
        v_new.y -= u.gravity_step;
    }
    v_new = clamp(v_new, vec3<i32>(-u.max_speed), vec3<i32>(u.max_speed));
    let rest = at_rest(x, total, v_new.y, w[7]);
    v_new.y = rest.x;
    let v_out = vec4<i32>(v_new, rest.y);
    textureStore(mass_out, STORE_AT(x), vec4<u32>(total, 0u, 0u, 0u));
    textureStore(velocity_out, STORE_AT(x), v_out);
    mark_resting(at.brick, total, v_out.y);
    if total != load_mass(x) || any(v_out != load_i(velocity_in, x)) {
        mark_changed(at.brick);
    }
    if total > MASS_ONE {
        mark_overfull(at.brick);
    }
    if total != 0u {
        mark_occupied(at.brick);
    }
}
