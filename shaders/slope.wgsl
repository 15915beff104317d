// loam: the sand model's slope rule, shared by its two kernels (slope_flux.wgsl, then
// slope_apply.wgsl). They define mass_in / velocity_in.
//
// The height of sand near a voxel is measured on the columns around it: the local height of
// column (x, z) at level y is the sand in levels y - SLOPE_WINDOW ..= y + SLOPE_WINDOW, each
// voxel counted up to its capacity and the levels below the floor and of rock full (loam.slope_heights
// measures it into `heights_in`). Only differences of
// local heights at one level matter, so a cave or an overhang is seen where it is (3D, not a
// height field). A surface is steeper than the angle of repose toward a neighbour column when
// its local height exceeds that neighbour's by more than tan(repose) times the run (1 voxel,
// or √2 on a diagonal) and the neighbour voxel has room.
//
// The eight directions are numbered over the 3x3 ring in x-fastest order, skipping the centre,
// so direction 7 - i is the opposite of i.

fn slope_direction(i: u32) -> vec3<i32> {
    let j = i32(i + select(0u, 1u, i >= 4u));
    return vec3<i32>(j % 3 - 1, 0, j / 3 - 1);
}

fn is_diagonal(i: u32) -> bool {
    let d = slope_direction(i);
    return d.x != 0 && d.z != 0;
}

// Whether column c (its x, z) lies inside the grid.
fn column_in_grid(c: vec3<i32>) -> bool {
    return c.x >= 0 && c.z >= 0 && u32(c.x) < u.size.x && u32(c.z) < u.size.z;
}

// The loops of the slope rule that load texels run `lanes(needed, n)` times: n where a voxel
// needs them, none where it does not. On a SIMD adapter a group of voxels none of which needs a
// loop then runs it once, masked, rather than in full: lavapipe executes the body of a branch
// that no lane takes, but leaves a loop once every lane has. What a loop not needed returns is
// zero, and unused.
fn lanes(needed: bool, n: u32) -> u32 {
    return select(0u, n, needed);
}

// The local height of column c at level c.y (c in the grid), as loam.slope_heights measured it.
fn local_height(c: vec3<i32>) -> u32 {
    return load_u(heights_in, c).x & ((1u << LOCAL_HEIGHT_BITS) - 1u);
}

// Sand that can slide: it does not fall, and rests on the floor, on rock or on full sand that
// does not fall, nor does the full sand under that for SUPPORT_DEPTH voxels (at_rest's test, on
// this step's velocities: the upper part of a block whose lower part has begun to fall does not
// slide off it).
fn rests(p: vec3<i32>) -> bool {
    if load_i(velocity_in, p).y < 0 {
        return false;
    }
    if p.y == 0 {
        return true;
    }
    let below = p - vec3<i32>(0, 1, 0);
    if is_rock(below) {
        return true;
    }
    if load_u(mass_in, below).x < MASS_ONE || load_i(velocity_in, below).y < 0 {
        return false;
    }
    for (var j = 2; j <= SUPPORT_DEPTH; j++) {
        let q = vec3<i32>(p.x, p.y - j, p.z);
        if q.y < 0 || is_rock(q) || load_u(mass_in, q).x < MASS_ONE {
            break;
        }
        if load_i(velocity_in, q).y < 0 {
            return false;
        }
    }
    return true;
}

// How much (height units, 1/HEIGHT_ONE of a voxel) the surface at p is steeper than the angle
// of repose toward each direction: 0 where it is not, or where the neighbour has no room.
struct Excess {
    e: array<u32, 8>,
    sum: u32,
    most: u32,
};

// The excess toward each direction where `needed`; all zero elsewhere.
fn slope_excess(p: vec3<i32>, needed: bool) -> Excess {
    var x: Excess;
    for (var i = 0u; i < 8u; i++) {
        x.e[i] = 0u;
    }
    let hp = local_height(p);
    for (var i = 0u; i < lanes(needed, 8u); i++) {
        let n = p + slope_direction(i);
        if column_in_grid(n) && !is_rock(n) && load_u(mass_in, n).x < MASS_ONE {
            let rise = select(u.repose_rise, u.repose_rise_diagonal, is_diagonal(i));
            let hn = local_height(n) + rise;
            if hp > hn {
                // In height units (1/HEIGHT_ONE voxel), so that mass * excess stays within 32 bits.
                x.e[i] = (hp - hn) >> MASS_TO_HEIGHT;
            }
        }
        x.sum += x.e[i];
        x.most = max(x.most, x.e[i]);
    }
    return x;
}
