// loam: shared definitions for every simulation kernel.
// Prepended to each kernel's source by loam-core (WGSL has no #include), after the constants
// prelude that loam-core generates from its Rust constants (shaders::constants_prelude):
//
// All state is integer so that the GPU kernels and the CPU reference agree bit for bit:
//   mass      u32, MASS_ONE units = one voxel's capacity (density 1.0)
//   velocity  i32 per axis, VEL_ONE units = one voxel per second
//   displacement i32 per axis, FRAC_ONE = 1 << FRAC_BITS units = one voxel

// Per-step constants, computed once on the host from `SimParams` (see params.rs).
struct StepUniforms {
    size: vec3<u32>,
    // dt in seconds: displacement (1/FRAC_ONE voxel) = trunc(velocity (1/VEL_ONE voxel/s) * dt).
    dt: f32,
    // Wind acceleration times dt, in velocity units, per axis.
    wind_step: vec3<i32>,
    // Gravity times dt, in velocity units (subtracted from y).
    gravity_step: i32,
    // Largest speed per axis, in velocity units: K / dt (the neighbourhood bound).
    max_speed: i32,
    // The neighbourhood size K (eq. 3.2): displacements are held to K voxels per axis.
    k: i32,
    // The model: MODEL_SEED or MODEL_SAND (params.rs, Model). The CPU reference reads it; the
    // kernels are compiled for one model each instead (MODEL in contact.wgsl).
    model: u32,
    // 1 with flow with inertia in the sand model (SimParams::flow), else 0.
    flow: u32,
    // The sand model's slope (slope.wgsl): how far, in mass units, a stable surface may rise
    // over one voxel (tan(repose) * MASS_ONE), and over a diagonal of √2 voxels.
    repose_rise: u32,
    repose_rise_diagonal: u32,
    // The speed friction takes from sliding sand in one step, in velocity units.
    friction_step: i32,
    // With flow, the speed Coulomb friction takes from resting and flowing sand in one step
    // (slope_apply): (tan(repose) + FLOW_FRICTION_EXCESS) * g * dt, velocity units.
    flow_friction_step: i32,
};

fn in_grid(p: vec3<i32>, size: vec3<u32>) -> bool {
    return all(p >= vec3<i32>(0)) && all(vec3<u32>(p) < size);
}

// floor(m * w / FRAC_ONE) for w <= FRAC_ONE, without 64-bit integers (m split in 16-bit halves,
// which is why FRAC_BITS must be 16).
fn mul_frac(m: u32, w: u32) -> u32 {
    return (m >> FRAC_BITS) * w + (((m & FRAC_MASK) * w) >> FRAC_BITS);
}

// The share of mass m that goes to the upper cell (offset lo + 1) of one axis, when the displaced
// voxel starts `frac` / FRAC_ONE past cell `lo`. The far cell (from the displaced centre) gets the
// rounded-down share, the near one the rest; on a tie the cell farther from the origin gets the
// rounded-down share. This keeps mirrored scenes mirrored to the last unit.
fn split_hi(m: u32, lo: i32, frac: u32) -> u32 {
    if frac == 0u {
        return 0u;
    }
    if frac < FRAC_HALF {
        return mul_frac(m, frac);
    }
    if frac > FRAC_HALF {
        return m - mul_frac(m, u32(FRAC_ONE) - frac);
    }
    if lo >= 0 {
        return mul_frac(m, FRAC_HALF);
    }
    return m - mul_frac(m, FRAC_HALF);
}

// The part of mass m that a displacement d (one axis) puts into the cell at offset o.
fn axis_share(m: u32, d: i32, o: i32) -> u32 {
    let lo = d >> FRAC_BITS;
    let frac = u32(d) & FRAC_MASK;
    let hi = split_hi(m, lo, frac);
    if o == lo {
        return m - hi;
    }
    if o == lo + 1 {
        return hi;
    }
    return 0u;
}

// Eq. 2.1 / 3.3 in integers: rho * lambda for the cell at offset o from the source, split axis by
// axis (x, then y, then z) so the eight parts of a source sum to its mass exactly.
fn share(m: u32, d: vec3<i32>, o: vec3<i32>) -> u32 {
    return axis_share(axis_share(axis_share(m, d.x, o.x), d.y, o.y), d.z, o.z);
}

// The sand model's split (share_level): the same overlaps, but x and z split together so that
// swapping x and z swaps the parts exactly (share() splits x before z, and its rounding tells
// them apart). The y split comes first, as share()'s would; then each of the four cells of
// the level gets floor(m * wx * wz) and the cell nearest the displaced centre the rest.

// The overlap weight (FRAC_ONE = all) of the cell at offset o along one axis.
fn axis_weight(d: i32, o: i32) -> u32 {
    let lo = d >> FRAC_BITS;
    let frac = u32(d) & FRAC_MASK;
    if o == lo {
        return u32(FRAC_ONE) - frac;
    }
    if o == lo + 1 {
        return frac;
    }
    return 0u;
}

// The offset of the cell nearest the displaced centre along one axis, with split_hi's tie rule.
fn nearest_cell(d: i32) -> i32 {
    let lo = d >> FRAC_BITS;
    let frac = u32(d) & FRAC_MASK;
    return lo + select(0, 1, frac > FRAC_HALF || (frac == FRAC_HALF && lo < 0));
}

// floor(m * wx * wz / FRAC_ONE²) for weights not both FRAC_ONE.
fn level_floor(m: u32, wx: u32, wz: u32) -> u32 {
    return mul_wide(m, wx * wz).y;
}

fn level_share(m: u32, d: vec3<i32>, o: vec3<i32>) -> u32 {
    let wx = axis_weight(d.x, o.x);
    let wz = axis_weight(d.z, o.z);
    if wx == 0u || wz == 0u {
        return 0u;
    }
    let near = vec2<i32>(nearest_cell(d.x), nearest_cell(d.z));
    if o.x != near.x || o.z != near.y {
        return level_floor(m, wx, wz);
    }
    var rest = m;
    let lo = vec2<i32>(d.x >> FRAC_BITS, d.z >> FRAC_BITS);
    for (var c = 0; c < 4; c++) {
        let cell = lo + vec2<i32>(c & 1, c >> 1u);
        if any(cell != near) {
            rest -= level_floor(m, axis_weight(d.x, cell.x), axis_weight(d.z, cell.y));
        }
    }
    return rest;
}

fn share_level(m: u32, d: vec3<i32>, o: vec3<i32>) -> u32 {
    return level_share(axis_share(m, d.y, o.y), d, o);
}

// Full 64-bit product of two u32, as (lo, hi).
fn mul_wide(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xFFFFu;
    let a1 = a >> 16u;
    let b0 = b & 0xFFFFu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xFFFFu) + (p10 & 0xFFFFu);
    let lo = (p00 & 0xFFFFu) | (mid << 16u);
    let hi = p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(lo, hi);
}

fn add_wide(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    let carry = select(0u, 1u, lo < a.x);
    return vec2<u32>(lo, a.y + b.y + carry);
}

// Is a (64-bit) >= b (64-bit)?
fn ge_wide(a: vec2<u32>, b: vec2<u32>) -> bool {
    return a.y > b.y || (a.y == b.y && a.x >= b.x);
}

fn sub_wide(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x - b.x;
    let borrow = select(0u, 1u, a.x < b.x);
    return vec2<u32>(lo, a.y - b.y - borrow);
}

// floor(n / m) for a 64-bit n and m > 0, when the quotient is known to be below 2^31.
// m is first reduced to 16 bits (n shifted alike), which keeps 15 significant bits of weight.
fn div_wide(n: vec2<u32>, m: u32) -> u32 {
    let s = max(0, 16 - i32(countLeadingZeros(m)));
    var nn = n;
    var mm = m;
    if s > 0 {
        let su = u32(s);
        nn = vec2<u32>((n.x >> su) | (n.y << (32u - su)), n.y >> su);
        mm = m >> su;
    }
    // nn < 2^47 here; split at 16 bits: nn = h * 2^16 + l.
    let h = (nn.y << 16u) | (nn.x >> 16u);
    let l = nn.x & 0xFFFFu;
    let q1 = h / mm;
    let r1 = h % mm;
    let q2 = ((r1 << 16u) | l) / mm;
    return (q1 << 16u) + q2;
}

// Density-weighted mean of velocities, truncated toward zero: (pos - neg) / total.
fn weighted_mean(pos: vec2<u32>, neg: vec2<u32>, total: u32) -> i32 {
    if total == 0u {
        return 0;
    }
    if ge_wide(pos, neg) {
        return i32(div_wide(sub_wide(pos, neg), total));
    }
    return -i32(div_wide(sub_wide(neg, pos), total));
}

// part * v as a 64-bit two's-complement pair.
fn momentum(part: u32, v: i32) -> vec2<u32> {
    let p = mul_wide(part, u32(abs(v)));
    if v >= 0 {
        return p;
    }
    let lo = ~p.x + 1u;
    return vec2<u32>(lo, ~p.y + select(0u, 1u, lo == 0u));
}

// (sum / total) truncated toward zero, for a 64-bit two's-complement sum.
fn mean_of(lo: u32, hi: u32, total: u32) -> i32 {
    if total == 0u {
        return 0;
    }
    if (hi >> 31u) == 0u {
        return i32(div_wide(vec2<u32>(lo, hi), total));
    }
    let nlo = ~lo + 1u;
    let nhi = ~hi + select(0u, 1u, nlo == 0u);
    return -i32(div_wide(vec2<u32>(nlo, nhi), total));
}
