// loam.advect: soil advection (Geiger 2015; seed section 3.1.1), then gravity.
// One invocation per voxel of the active bricks; each gathers the inflow aimed at it from its (2K+1)^3 neighbourhood,
// plus the backflow of its own parts that were aimed at a locked voxel or outside the grid.

// Neighbourhood size (eq. 3.2) of the gather's loops, pipeline-overridable: 1, 2 or 3 (equal to
// u.k, which the shared displacement() holds speeds to).
override K: i32 = 1;

@group(0) @binding(0) var<uniform> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(4) var velocity_out: texture_storage_3d<rgba32sint, write>;
@group(0) @binding(5) var<storage, read_write> slope_resting: array<atomic<u32>>;

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn advect(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    let m_self = load_mass(x);
    let v_self4 = load_i(velocity_in, x);
    let v_self = v_self4.xyz;
    let locked = is_locked(x);
    let d_self = displacement(v_self4, moving_mass(x, v_self4, m_self));
    var offset = 0u;

    var total = 0u;
    var pos_x = vec2<u32>(0u);
    var neg_x = vec2<u32>(0u);
    var pos_y = vec2<u32>(0u);
    var neg_y = vec2<u32>(0u);
    var pos_z = vec2<u32>(0u);
    var neg_z = vec2<u32>(0u);

    // Inflow (eq. 3.3). A locked voxel takes only its own.
    for (var dz = -K; dz <= K; dz++) {
        for (var dy = -K; dy <= K; dy++) {
            for (var dx = -K; dx <= K; dx++) {
                let o = vec3<i32>(dx, dy, dz);
                if locked && any(o != vec3<i32>(0)) {
                    continue;
                }
                let s = x - o;
                if !in_grid(s, u.size) {
                    continue;
                }
                let m = load_mass(s);
                if m == 0u {
                    continue;
                }
                let v4 = load_i(velocity_in, s);
                let v = v4.xyz;
                let moving = moving_mass(s, v4, m);
                let part = part_of(m, displacement(v4, moving), o);
                if part == 0u {
                    continue;
                }
                total += part;
                offset = max(offset, next_offset(v4, moving));
                let px = mul_wide(part, u32(abs(v.x)));
                let py = mul_wide(part, u32(abs(v.y)));
                let pz = mul_wide(part, u32(abs(v.z)));
                if v.x >= 0 { pos_x = add_wide(pos_x, px); } else { neg_x = add_wide(neg_x, px); }
                if v.y >= 0 { pos_y = add_wide(pos_y, py); } else { neg_y = add_wide(neg_y, py); }
                if v.z >= 0 { pos_z = add_wide(pos_z, pz); } else { neg_z = add_wide(neg_z, pz); }
            }
        }
    }

    // Backflow: the parts of this voxel aimed at a locked voxel come back with zero velocity.
    if m_self != 0u {
        let d = d_self;
        let lo = d >> vec3<u32>(FRAC_BITS);
        for (var k = 0; k < 8; k++) {
            let o = lo + vec3<i32>(k & 1, (k >> 1u) & 1, (k >> 2u) & 1);
            if all(o == vec3<i32>(0)) {
                continue;
            }
            let part = part_of(m_self, d, o);
            if part != 0u && is_locked(x + o) {
                total += part;
            }
        }
    }

    var v_new = vec3<i32>(
        weighted_mean(pos_x, neg_x, total),
        weighted_mean(pos_y, neg_y, total),
        weighted_mean(pos_z, neg_z, total),
    );
    // Gravity on every non-empty voxel.
    if total != 0u {
        v_new.y -= u.gravity_step;
    }
    v_new = clamp(v_new, vec3<i32>(-u.max_speed), vec3<i32>(u.max_speed));
    let rest = at_rest(x, total, v_new.y, offset);
    v_new.y = rest.x;
    let v_out = vec4<i32>(v_new, rest.y);
    textureStore(mass_out, STORE_AT(x), vec4<u32>(total, 0u, 0u, 0u));
    textureStore(velocity_out, STORE_AT(x), v_out);
    mark_resting(at.brick, total, v_out.y);
    if total != m_self || any(v_out != v_self4) {
        mark_changed(at.brick);
    }
    if total > MASS_ONE {
        mark_overfull(at.brick);
    }
    if total != 0u {
        mark_occupied(at.brick);
    }
}
