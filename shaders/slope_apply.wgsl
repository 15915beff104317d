// loam.slope_apply: the second half of the sand model's slope rule (slope.wgsl), and sand's
// contact. Each voxel keeps what it did not send, takes what its eight neighbours send it
// (loam.slope_flux) with their momentum, and, where it rests:
//   - turns the impact speed that at_rest took from it (the velocity's w, contact.wgsl) into
//     speed down the local surface (a grain that lands on a flank slides on; so does sand that
//     gravity pulls on one, whose pull of each step arrives as an impact);
//   - loses speed to Coulomb friction with coefficient tan(repose), stopping dead rather than
//     reversing: on a slope at the angle of repose pull and friction balance.
// All in integers, so the CPU port (cpu/slope_apply.rs) is bit for bit the same.

@group(0) @binding(0) var<uniform> u: StepUniforms;
// Whether the sand model's flow is on (SimParams::flow): an override, not u.flow, so that
// lavapipe finds no branch to fold from the uniforms and recompile at each dispatch
// (kernels/defs.rs, tests/memory.rs).
override FLOW: bool = false;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var flux_in: texture_3d<u32>;
@group(0) @binding(4) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(5) var velocity_out: texture_storage_3d<rgba32sint, write>;
// The local heights (loam.slope_heights).
@group(0) @binding(6) var heights_in: texture_3d<u32>;
// The flags per brick (slope_flags.wgsl, slope_flux.wgsl): sand that does not fall; a voxel sends.
@group(0) @binding(7) var<storage, read> slope_resting: array<u32>;
@group(0) @binding(8) var<storage, read> slope_sending: array<u32>;

fn sends(p: vec3<i32>) -> bool {
    let c = vec3<u32>(p) / bricks.edge;
    return slope_sending[c.x + bricks.grid.x * (c.y + bricks.grid.y * c.z)] != 0u;
}

// Whether a brick holding q or one of its eight neighbours sends: else no flux reaches q
// (the columns outside the grid send nothing).
fn flux_near(q: vec3<i32>) -> bool {
    let top = vec3<i32>(u.size) - vec3<i32>(1);
    let lo = clamp(q - vec3<i32>(1, 0, 1), vec3<i32>(0), top);
    let hi = clamp(q + vec3<i32>(1, 0, 1), vec3<i32>(0), top);
    return sends(lo) || sends(vec3<i32>(hi.x, q.y, lo.z)) || sends(vec3<i32>(lo.x, q.y, hi.z)) || sends(hi);
}

// The part that the flux texel `words` sends toward direction i.
fn flux_part(words: vec4<u32>, i: u32) -> u32 {
    return (words[i >> 1u] >> ((i & 1u) * FLUX_PART_BITS)) & FLUX_PART_MAX;
}

fn sent_total(words: vec4<u32>) -> u32 {
    var s = 0u;
    for (var i = 0u; i < 8u; i++) {
        s += flux_part(words, i);
    }
    return s;
}

// floor(sqrt(n)) for n < 2^31: the f32 root, within one of it, corrected (the CPU port counts
// digit by digit; the same integer, tests/gpu_matches_cpu.rs). A SIMD adapter takes the root of
// eight lanes at once; sixteen dependent digit steps cost more there.
fn isqrt(n: u32) -> u32 {
    var r = u32(sqrt(f32(n)));
    if r * r > n {
        r -= 1u;
    } else if (r + 1u) * (r + 1u) <= n {
        r += 1u;
    }
    return r;
}

// |(a, b)| rounded down, through a square root of the two shifted to 15 bits.
fn norm2(a: u32, b: u32) -> u32 {
    let s = max(0, 17 - i32(countLeadingZeros(max(a, b))));
    let su = u32(s);
    let sa = a >> su;
    let sb = b >> su;
    return isqrt(sa * sa + sb * sb) << su;
}

// v * n / d for |v| < 2^31 and 0 <= n <= d, rounded toward zero.
fn scale(v: i32, n: u32, d: u32) -> i32 {
    let q = i32(div_wide(mul_wide(u32(abs(v)), n), d));
    return select(q, -q, v < 0);
}

// Adds part * v to the signed 64-bit sum kept as (pos, neg).
struct Momentum {
    pos: array<vec2<u32>, 3>,
    neg: array<vec2<u32>, 3>,
};

fn add_momentum(acc: ptr<function, Momentum>, part: u32, v: vec3<i32>) {
    for (var a = 0; a < 3; a++) {
        let p = mul_wide(part, u32(abs(v[a])));
        if v[a] >= 0 {
            (*acc).pos[a] = add_wide((*acc).pos[a], p);
        } else {
            (*acc).neg[a] = add_wide((*acc).neg[a], p);
        }
    }
}

// The surface's downhill gradient at q in height units per voxel (1/HEIGHT_ONE voxel, so tan
// of its slope is |g| / HEIGHT_ONE): Sobel weights over the eight neighbour columns' local
// heights, exact for a plane. A column outside the grid, or rock at q's level, counts as high as
// q's (a wall: rock bounds the sand as the grid's faces do, and a wall beside sand is no slope).
// Divided toward zero, so mirrored scenes stay mirrored.
fn downhill(q: vec3<i32>, needed: bool) -> vec2<i32> {
    let hq = i32(load_u(heights_in, q).x & ((1u << LOCAL_HEIGHT_BITS) - 1u));
    var g = vec2<i32>(0);
    for (var i = 0u; i < lanes(needed, 8u); i++) {
        let d = slope_direction(i);
        let n = q + d;
        var h = hq;
        if column_in_grid(n) && !is_rock(n) {
            h = i32(load_u(heights_in, n).x & ((1u << LOCAL_HEIGHT_BITS) - 1u));
        }
        let w = select(2, 1, is_diagonal(i));
        g += vec2<i32>(d.x, d.z) * ((hq - h) * w);
    }
    // Sobel's 1/8 (GRADIENT_WEIGHTS), and the local heights' mass units to height units.
    return g / (GRADIENT_WEIGHTS << MASS_TO_HEIGHT);
}

// With flow: the downhill gradient of the deep heights at q, in height units per voxel, fitted
// as a plane over the 5 x 5 columns about q (least squares: each column's offset times its drop,
// over the sum of offset² DEEP_GRADIENT_WEIGHTS). A voxel surface is a staircase: over three
// columns the partial voxels at its steps read a slope a level steeper than the flank's, and the
// pull kept them sliding for seconds after a heap's supply stopped; over five the steps average
// out. A column outside the grid or rock at q's level, or behind such a column on the way from
// q, counts as high as q's (a wall). Divided toward zero, so mirrored scenes stay mirrored.
fn deep_downhill(q: vec3<i32>, needed: bool) -> vec2<i32> {
    let dq = i32(load_u(heights_in, q).x >> LOCAL_HEIGHT_BITS);
    let side = 2 * DEEP_GRADIENT_REACH + 1;
    var g = vec2<i32>(0);
    for (var i = 0u; i < lanes(needed, u32(side * side)); i++) {
        let d = vec3<i32>(i32(i) % side - DEEP_GRADIENT_REACH, 0, i32(i) / side - DEEP_GRADIENT_REACH);
        let n = q + d;
        var hd = dq;
        if is_open(n) && is_open(q + d / 2) {
            hd = i32(load_u(heights_in, n).x >> LOCAL_HEIGHT_BITS);
        }
        g += vec2<i32>(d.x, d.z) * (dq - hd);
    }
    return g / DEEP_GRADIENT_WEIGHTS;
}

// HEIGHT_ONE² (1 + tan² of the slope): the normal of a slope with gradient g is HEIGHT_ONE / sqrt
// of it.
fn slope_norm(g: vec2<i32>) -> u32 {
    return HEIGHT_ONE * HEIGHT_ONE + u32(g.x * g.x) + u32(g.y * g.y);
}

// The impact speed turned along the surface: a grain that lands (or that gravity pulls, one
// step's worth) on a slope keeps the tangential part of its speed, sin a, whose horizontal part
// is sin a cos a = tan a / (1 + tan² a) of it, downhill.
fn slide(impact: u32, g: vec2<i32>, norm: u32) -> vec2<i32> {
    if impact == 0u {
        return vec2<i32>(0);
    }
    let s = i32(impact);
    return vec2<i32>(scale(s, u32(abs(g.x)) * HEIGHT_ONE, norm) * sign(g.x), scale(s, u32(abs(g.y)) * HEIGHT_ONE, norm) * sign(g.y));
}

// What of the impact slides: all of it on a slope steeper than the angle of repose; none on a
// gentler one, where static friction holds the grains that land and gravity's pull alike.
fn sliding_impact(impact: u32, g: vec2<i32>) -> u32 {
    let rise = u.repose_rise >> MASS_TO_HEIGHT;
    return select(0u, impact, u32(g.x * g.x) + u32(g.y * g.y) > rise * rise);
}

// Coulomb friction on the horizontal speed (vx, vz): takes `f` of it, stopped rather than
// reversed. Without flow f is slope_friction(); with flow, flow_friction_step.
fn friction(v: vec2<i32>, f: u32) -> vec2<i32> {
    let speed = norm2(u32(abs(v.x)), u32(abs(v.y)));
    if speed <= f {
        return vec2<i32>(0);
    }
    return vec2<i32>(scale(v.x, speed - f, speed), scale(v.y, speed - f, speed));
}

// The friction of a step on a slope of normal `norm`: the horizontal part of tan(repose) * g cos a
// along the slope, friction_step cos² a. At the angle of repose it balances the pull of slide()
// exactly.
fn slope_friction(norm: u32) -> u32 {
    return div_wide(mul_wide(u32(u.friction_step), HEIGHT_ONE * HEIGHT_ONE), norm);
}

// With flow: the friction of a landing, Coulomb's on its impulse. Sand that lands with speed
// `landing` on a slope of normal `norm` loses the normal part of it, landing cos a; friction takes
// up to mu times that along the surface, whose horizontal part is mu landing cos² a
// (mu = flow_friction_step / gravity_step). So a grain that lands on a slope gentler than the
// friction angle stops there, and one that lands on a steeper slope keeps only
// landing cos a (sin a - mu cos a) of its speed along it.
fn landing_friction(landing: u32, norm: u32) -> u32 {
    if landing == 0u || u.gravity_step <= 0 {
        return 0u;
    }
    let mu_landing = div_wide(mul_wide(landing, u32(max(0, u.flow_friction_step))), u32(u.gravity_step));
    return div_wide(mul_wide(mu_landing, HEIGHT_ONE * HEIGHT_ONE), norm);
}

fn saturating_add(a: u32, b: u32) -> u32 {
    return select(a + b, ~0u, a > ~0u - b);
}

// With flow: gravity's push on sand that rests or touches sand below it, one step's worth,
// down the gradient g of the deep heights: g tan a per unit mass horizontally (the pressure
// gradient of a shallow granular layer, as in Savage-Hutter models), strongest where the sand
// stands steepest, which is what drives a collapse. Held to a slope and a share of max_speed
// (PULL_LIMIT_BITS), so that the product stays within 32 bits under any gravity. Divided toward
// zero, so mirrored scenes stay mirrored.
fn pull(g: vec2<i32>) -> vec2<i32> {
    let s = clamp(u.gravity_step, 0, u.max_speed >> PULL_LIMIT_BITS);
    let t = min(vec2<u32>(abs(g)), vec2<u32>(HEIGHT_ONE << PULL_LIMIT_BITS));
    return vec2<i32>(scale(s, t.x, HEIGHT_ONE) * sign(g.x), scale(s, t.y, HEIGHT_ONE) * sign(g.y));
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn slope_apply(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let q = at.voxel;
    let m = load_u(mass_in, q).x;
    let v_all = load_i(velocity_in, q);
    // A voxel far from sending bricks receives nothing, and one in a brick without resting sand
    // has none to slide: the flags spare them the loads (loops as slope.wgsl's lanes() says).
    var total = m;
    var moved = false;
    var acc: Momentum;
    let near = flux_near(q);
    if near {
        let kept = m - select(0u, sent_total(load_u(flux_in, q)), sends(q));
        total = kept;
        moved = kept != m;
        add_momentum(&acc, kept, v_all.xyz);
        for (var i = 0u; i < lanes(near, 8u); i++) {
            let s = q + slope_direction(i);
            if column_in_grid(s) && sends(s) {
                let part = flux_part(load_u(flux_in, s), 7u - i);
                if part != 0u {
                    total += part;
                    moved = true;
                    add_momentum(&acc, part, load_i(velocity_in, s).xyz);
                }
            }
        }
    }
    var v = v_all.xyz;
    if moved {
        v = vec3<i32>(weighted_mean(acc.pos[0], acc.neg[0], total), weighted_mean(acc.pos[1], acc.neg[1], total), weighted_mean(acc.pos[2], acc.neg[2], total));
    }
    // w: for sand at rest, minus its impact beyond this step's gravity; else the fraction its
    // fall carries (contact.wgsl), kept.
    var w = max(v_all.w, 0);
    // Sand rests only where it does not fall (a brick flagged resting) or where it just arrived.
    let resting = total != 0u && (moved || slope_resting[at.brick] != 0u) && rests(q);
    // With flow, sand that touches sand below it (or the floor, or rock) without resting on full
    // sand is pushed too: the loose sand at a collapsing flank (with flow every brick with sand
    // is flagged, slope_flags.wgsl).
    let flow = FLOW;
    let below = q - vec3<i32>(0, 1, 0);
    let touching = flow && !resting && total != 0u && (moved || slope_resting[at.brick] != 0u) && (q.y == 0 || is_rock(below) || load_u(mass_in, below).x != 0u);
    let g = downhill(q, resting);
    let deep = deep_downhill(q, flow && (resting || touching));
    if touching {
        let h = friction(vec2<i32>(v.x, v.z) + pull(deep), u32(max(0, u.flow_friction_step)));
        v = vec3<i32>(h.x, v.y, h.y);
    }
    if resting {
        let norm = slope_norm(g);
        var h: vec2<i32>;
        if flow {
            // The landing slides as without flow, less Coulomb's friction on its impulse;
            // gravity's pull is the deep gradient's.
            let landing = u32(max(0, -v_all.w));
            let f = u32(max(0, u.flow_friction_step));
            h = friction(vec2<i32>(v.x, v.z) + slide(sliding_impact(landing, g), g, norm) + pull(deep), saturating_add(f, landing_friction(landing, norm)));
        } else {
            let impact = u32(max(0, -v_all.w) + max(0, u.gravity_step));
            h = friction(vec2<i32>(v.x, v.z) + slide(sliding_impact(impact, g), g, norm), slope_friction(norm));
        }
        v = vec3<i32>(h.x, v.y, h.y);
        w = 0;
    }
    if total == 0u {
        w = 0;
    }
    v = clamp(v, vec3<i32>(-u.max_speed), vec3<i32>(u.max_speed));
    let x = q;
    let v_out = vec4<i32>(v, w);
    textureStore(mass_out, STORE_AT(x), vec4<u32>(total, 0u, 0u, 0u));
    textureStore(velocity_out, STORE_AT(x), v_out);
    if total != m || any(v_out != v_all) {
        mark_changed(at.brick);
    }
    if total > MASS_ONE {
        mark_overfull(at.brick);
    }
    if total != 0u {
        mark_occupied(at.brick);
    }
}

// Puts slope_apply's result back into the texture it read, over the same bricks (the group with
// the two copies swapped): the bricks slope_apply skips (slope_bricks.wgsl) keep advection's
// result where it is.
@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn copy_back(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) ng: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let at = listed_voxel(wg, ng, lid);
    if !at.inside {
        return;
    }
    let x = at.voxel;
    textureStore(mass_out, STORE_AT(x), load_u(mass_in, x));
    textureStore(velocity_out, STORE_AT(x), load_i(velocity_in, x));
}
