// loam.slope_heights: the local height of every voxel's column at its level (slope.wgsl), into a
// texture, once per step before the slope kernels: loam.slope_flux and loam.slope_apply each
// read nine of them per voxel that needs them, one texel each, where measuring them took five
// (45 loads a voxel, twice). It runs on the bricks within two columns of bricks of one with
// sand that does not fall (slope_bricks.wgsl): every height the slope kernels read.

// Read from a storage buffer, not a uniform one: lavapipe recompiles (and never frees) a kernel
// at each dispatch whose uniform values it could fold into it (tests/memory.rs).
@group(0) @binding(0) var<storage, read> u: StepUniforms;
// Whether the sand model's flow is on (SimParams::flow): an override, so that the window's loop
// has a constant bound.
override FLOW: bool = false;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var heights_out: texture_storage_3d<r32uint, write>;

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn slope_heights(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    // The local height (SLOPE_WINDOW levels each way, mass units) and, with flow, the deep
    // height (DEEP_WINDOW levels, height units), packed in one texel (slope.wgsl). Without flow
    // the deep height is 0 and its levels are not loaded.
    let window = select(SLOPE_WINDOW, DEEP_WINDOW, FLOW);
    var h = 0u;
    var deep = 0u;
    // Above the voxel the deep height counts the sand that lies on it, up to the first empty
    // voxel: sand falling through the air above presses on nothing yet.
    var gap = false;
    for (var j = -window; j <= window; j++) {
        let y = x.y + j;
        var level = 0u;
        if y < 0 || (y < i32(u.size.y) && is_rock(vec3<i32>(x.x, y, x.z))) {
            level = MASS_ONE;
        } else if y < i32(u.size.y) {
            level = min(load_u(mass_in, vec3<i32>(x.x, y, x.z)).x, MASS_ONE);
        }
        gap = gap || (j > 0 && level == 0u);
        // Above a gap and beyond the local height's levels nothing more counts: most voxels
        // the stage runs on are air above the surface, and flow's window is 31 levels.
        if gap && j > SLOPE_WINDOW {
            break;
        }
        if !gap && FLOW {
            deep += level;
        }
        if abs(j) <= SLOPE_WINDOW {
            h += level;
        }
    }
    h |= (deep >> MASS_TO_HEIGHT) << LOCAL_HEIGHT_BITS;
    textureStore(heights_out, STORE_AT(x), vec4<u32>(h, 0u, 0u, 0u));
}
