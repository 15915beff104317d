// loam: what both advection kernels (advect.wgsl, advect_scatter.wgsl) share: displacement,
// locking and the sand model's rest. They define the mass_in / velocity_in textures.
//
// The velocity's w: 0 in the seed model. In the sand model, between steps, where a moving voxel's
// contents lie in its cell vertically: 0 centred, else 1 + the offset from the cell's bottom
// face to the contents' centre minus half a voxel, in 1/FRAC_ONE voxel (1..=FRAC_ONE); from
// advection to loam.slope_apply within a step, for sand that came to rest, minus the impact
// speed it brought beyond this step's gravity (w <= 0).

// The model the pipeline was compiled for (params.rs, Model): the advection kernels are
// specialised on it rather than branching on the uniform `u.model`. (lavapipe specialises a
// shader on the uniform values its branches read and compiled the scatter again at every
// dispatch: 3.4 ms a step from the shader cache, 148 ms without one.)
override MODEL: u32 = MODEL_SAND;

// The sand model's contact rules (params.rs, Model::Sand), shared by both advection kernels.
fn sand_model() -> bool {
    return MODEL == MODEL_SAND;
}

// Displacement u*dt of a voxel of mass m in 1/FRAC_ONE voxel, held within K voxels so that no
// part of a voxel can land where no gatherer looks (mass would vanish otherwise). In the sand
// model a full voxel moves vertically by whole voxels, the fraction carried in w: a full body
// whose voxels share a speed falls as one piece rather than spreading over two cells each step.
// Callers pass moving_mass(): sand below capacity moves so too where it falls freely, and keeps
// the seed's fractional motion where it meets what holds it (it settles into the slopes the
// slope rule measures).
fn displacement(v: vec4<i32>, m: u32) -> vec3<i32> {
    let d = clamp(vec3<i32>(vec3<f32>(v.xyz) * u.dt), vec3<i32>(-u.k * FRAC_ONE), vec3<i32>(u.k * FRAC_ONE));
    if !sand_model() || m < MASS_ONE {
        return d;
    }
    return vec3<i32>(d.x, whole_jump(d.y + carried(v.w)) * FRAC_ONE, d.z);
}

// The mass displacement() and next_offset() move the voxel at s (velocity v, mass m) as: in the
// sand model, sand below capacity that falls over nothing, or over sand that falls too, moves as
// a full voxel does, by whole voxels vertically, so that a body below capacity falls whole
// rather than spreading over two cells each step; so does dust (below DUST_MASS) over any sand,
// whose fractional parts would round to nothing and hold it in mid-air (dust falling so is no
// reason for the sand above it to); other sand that falls onto sand that does not, or onto the
// floor or rock, keeps the fractional split that settles slopes.
fn moving_mass(s: vec3<i32>, v: vec4<i32>, m: u32) -> u32 {
    if !sand_model() || m >= MASS_ONE || v.y >= 0 {
        return m;
    }
    let b = s - vec3<i32>(0, 1, 0);
    if b.y < 0 || is_rock(b) {
        return m;
    }
    let mb = load_mass(b);
    let vb = load_i(velocity_in, b);
    if mb == 0u || m < DUST_MASS || (mb >= DUST_MASS && mb < MASS_ONE && vb.y < 0 && vb.w > 0) {
        return MASS_ONE;
    }
    return m;
}

// Where a voxel's contents lie in its cell (w read as an offset), 0..FRAC_ONE: FRAC_HALF when
// centred.
fn carried(w: i32) -> i32 {
    if w <= 0 {
        return i32(FRAC_HALF);
    }
    return min(w - 1, FRAC_ONE - 1);
}

// Whole voxels of a vertical displacement (with the carried fraction), held within K.
fn whole_jump(dy: i32) -> i32 {
    return clamp(dy >> FRAC_BITS, -u.k, u.k);
}

// The w a full voxel of velocity v carries into the next step, 1..=FRAC_ONE (0 in the seed
// model and below capacity).
fn next_offset(v: vec4<i32>, m: u32) -> u32 {
    if !sand_model() || m < MASS_ONE {
        return 0u;
    }
    let dy = clamp(i32(f32(v.y) * u.dt), -u.k * FRAC_ONE, u.k * FRAC_ONE) + carried(v.w);
    return u32(clamp(dy - whole_jump(dy) * FRAC_ONE, 0, FRAC_ONE - 1)) + 1u;
}

// The part of mass m that displacement d puts at offset o: the seed's split, or the sand model's
// (share_level, symmetric in x and z).
fn part_of(m: u32, d: vec3<i32>, o: vec3<i32>) -> u32 {
    if sand_model() {
        return share_level(m, d, o);
    }
    return share(m, d, o);
}

// Whether the voxels below x are full and still down to the floor or rock, or for SUPPORT_DEPTH
// voxels: what rests on a block in the air does not rest (a block released at rest falls whole,
// not from below), and what rests on a block whose lower part falls falls with it next step.
fn supported(x: vec3<i32>) -> bool {
    var full = true;
    var ground = false;
    for (var j = 1; j <= SUPPORT_DEPTH; j++) {
        let y = x.y - j;
        if y >= 0 && full && !ground {
            let p = vec3<i32>(x.x, y, x.z);
            ground = is_rock(p);
            full = ground || (load_mass(p) >= MASS_ONE && load_i(velocity_in, p).y >= 0);
        }
    }
    return full;
}

fn load_mass(p: vec3<i32>) -> u32 {
    return load_u(mass_in, p).x;
}

// A voxel at capacity is locked; rock and the outside of the grid are locked too. In the sand model a full
// voxel that moves all of itself away this step (no overlap with its own cell) is not: what
// arrives takes its place, so a falling block falls whole.
fn is_locked(p: vec3<i32>) -> bool {
    if !is_open(p) {
        return true;
    }
    let m = load_mass(p);
    if m < MASS_ONE {
        return false;
    }
    if !sand_model() {
        return true;
    }
    let d = displacement(load_i(velocity_in, p), m);
    return axis_weight(d.x, 0) != 0u && axis_weight(d.y, 0) != 0u && axis_weight(d.z, 0) != 0u;
}

// Sand: the downward speed of sand on the floor, on rock or on full sand that does not fall stops dead.
// Returns (the new vy, the new w): for sand that stops, minus the impact speed it lost beyond
// this step's gravity (loam.slope_apply turns the impact into sliding where the surface is too
// steep, slope.wgsl); for sand that moves on, `offset`, the fraction it carries.
fn at_rest(x: vec3<i32>, total: u32, vy: i32, offset: u32) -> vec2<i32> {
    if !sand_model() || total == 0u {
        return vec2<i32>(vy, 0);
    }
    if vy >= 0 {
        return vec2<i32>(vy, i32(offset));
    }
    let below = x - vec3<i32>(0, 1, 0);
    if below.y < 0 || is_rock(below) || (load_mass(below) >= MASS_ONE && load_i(velocity_in, below).y >= 0 && supported(x)) {
        return vec2<i32>(0, -max(0, -vy - u.gravity_step));
    }
    return vec2<i32>(vy, i32(offset));
}

