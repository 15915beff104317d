// loam.slope_flux: the first half of the sand model's slope rule (slope.wgsl). Every sand voxel
// on the surface (nothing full above it) that rests where the surface is steeper than the angle
// of repose sends half the largest excess (at most its mass) downhill, split among the
// directions in proportion to their excess and held to each receiver's room. It writes what it
// sends, 16 bits a direction, for loam.slope_apply to move: a receiver reads what its
// neighbours send it, so the move is race-free and mass exact.

@group(0) @binding(0) var<uniform> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var flux_out: texture_storage_3d<rgba32uint, write>;
// The local heights (loam.slope_heights).
@group(0) @binding(4) var heights_in: texture_3d<u32>;
// This pass runs on the bricks with sand that does not fall (slope_bricks.wgsl) and flags those
// that send: slope_apply reads the flux of those only (the others' texels are stale).
@group(0) @binding(5) var<storage, read_write> slope_sending: array<atomic<u32>>;

// At the surface: the top of the grid, or neither full sand nor rock above.
fn exposed(p: vec3<i32>) -> bool {
    let above = p + vec3<i32>(0, 1, 0);
    return p.y + 1 >= i32(u.size.y) || (!is_rock(above) && load_u(mass_in, above).x < MASS_ONE);
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn slope_flux(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let p = at.voxel;
    var out: array<u32, 8>;
    let m = load_u(mass_in, p).x;
    let excess = slope_excess(p, m != 0u && exposed(p) && rests(p));
    // Half the steepest excess, from height units back to mass units.
    let moved = min(m, excess.most << (MASS_TO_HEIGHT - 1u));
    for (var i = 0u; i < lanes(excess.sum != 0u, 8u); i++) {
        if excess.e[i] != 0u {
            let room = MASS_ONE - load_u(mass_in, p + slope_direction(i)).x;
            out[i] = min(moved * excess.e[i] / excess.sum, min(room, FLUX_PART_MAX));
        }
    }
    let words = vec4<u32>(
        out[0] | (out[1] << FLUX_PART_BITS),
        out[2] | (out[3] << FLUX_PART_BITS),
        out[4] | (out[5] << FLUX_PART_BITS),
        out[6] | (out[7] << FLUX_PART_BITS),
    );
    let x = p;
    textureStore(flux_out, STORE_AT(x), words);
    // A brick that sends keeps its neighbours' flux reads fresh: it stays awake next step.
    if any(words != vec4<u32>(0u)) {
        if atomicLoad(&slope_sending[at.brick]) == 0u {
            atomicStore(&slope_sending[at.brick], 1u);
        }
        mark_changed(at.brick);
    }
}
