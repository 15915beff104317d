// loam.wind: wind acceleration on exposed voxels (seed section 3.1.1).
// A non-empty voxel is exposed along an axis when its neighbour on the upwind side of that axis
// (where the wind comes from) is inside the grid, not rock and empty; it then gains that axis's wind.
// Dispatched only when the wind is non-zero.

// Read from a storage buffer, not a uniform one: lavapipe recompiles (and never frees) a kernel
// at each dispatch whose uniform values it could fold into it (tests/memory.rs).
@group(0) @binding(0) var<storage, read> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var velocity_out: texture_storage_3d<rgba32sint, write>;

fn is_empty(p: vec3<i32>) -> bool {
    return is_open(p) && load_u(mass_in, p).x == 0u;
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn wind(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    let v_all = load_i(velocity_in, x);
    let v_in = v_all.xyz;
    var v = v_in;
    if load_u(mass_in, x).x != 0u {
        let w = u.wind_step;
        if w.x != 0 && is_empty(x - vec3<i32>(sign(w.x), 0, 0)) { v.x += w.x; }
        if w.y != 0 && is_empty(x - vec3<i32>(0, sign(w.y), 0)) { v.y += w.y; }
        if w.z != 0 && is_empty(x - vec3<i32>(0, 0, sign(w.z))) { v.z += w.z; }
        v = clamp(v, vec3<i32>(-u.max_speed), vec3<i32>(u.max_speed));
        if any(v != v_in) {
            mark_changed(at.brick);
        }
    }
    // w passes through: it holds the sand model's impact speed until loam.slope_apply.
    textureStore(velocity_out, STORE_AT(x), vec4<i32>(v, v_all.w));
}
