// loam: what both advection kernels (advect.wgsl, advect_scatter.wgsl) share: displacement,
// locking and the sand model's rest. They define the mass_in / velocity_in textures.

// Displacement u*dt of a voxel in 1/FRAC_ONE voxel, held within K voxels so that no part of a
// voxel can land where no gatherer looks (mass would vanish otherwise).
fn displacement(v: vec3<i32>) -> vec3<i32> {
    let d = vec3<i32>(vec3<f32>(v) * u.dt);
    return clamp(d, vec3<i32>(-u.k * FRAC_ONE), vec3<i32>(u.k * FRAC_ONE));
}

// The part of mass m that displacement d puts at offset o: the seed's split, or the sand model's
// (share_level, symmetric in x and z).
fn part_of(m: u32, d: vec3<i32>, o: vec3<i32>) -> u32 {
    if sand_model() {
        return share_level(m, d, o);
    }
    return share(m, d, o);
}

fn load_mass(p: vec3<i32>) -> u32 {
    return load_u(mass_in, p).x;
}

// A voxel at capacity is locked; the outside of the grid is locked too.
fn is_locked(p: vec3<i32>) -> bool {
    return !in_grid(p, u.size) || load_mass(p) >= MASS_ONE;
}

// Sand: the downward speed of sand on the floor or on locked sand that does not fall stops dead.
// Returns (the new vy, the impact speed it lost): the impact waits in the velocity's w for
// loam.slope_apply, which turns it into sliding where the surface is too steep (slope.wgsl).
fn at_rest(x: vec3<i32>, total: u32, vy: i32) -> vec2<i32> {
    if !sand_model() || total == 0u || vy >= 0 {
        return vec2<i32>(vy, 0);
    }
    let below = x - vec3<i32>(0, 1, 0);
    if below.y < 0 || (load_mass(below) >= MASS_ONE && load_i(velocity_in, below).y >= 0) {
        return vec2<i32>(0, -vy);
    }
    return vec2<i32>(vy, 0);
}

