// loam.body: kinematic bodies in the sand (loam-core's body.rs says what each entry point does;
// cpu/body.rs is the CPU port, same names). A body's voxels are rock to every other kernel of
// the step: the host adds them to `solid` each step. These kernels run over each body's work
// box (its voxels' box now and a step ago, grown by one), one slice of the dispatch per body:
//   body_push    (start of a step) sand in a voxel the body now covers goes out of it and up
//                through full sand to the first voxel with room (the surface by the body), with
//                the body's surface velocity;
//   body_settle  each voxel adds what was pushed into it (mass exact, velocity the
//                density-weighted mean) and writes the other copy of the state;
//   body_contact (end of a step) sand touching a moving body loses its velocity into it, relative
//                to its surface, and Coulomb friction takes its sliding speed.
// Every change of the sand's momentum is summed per body into `forces` (64-bit, two u32
// atomics per component; integer sums do not depend on order): the host turns them into the
// force and torque on the body.

struct BodyHeader {
    count: u32,
    // Workgroups along z of one body's slice.
    groups_z: u32,
    // Coulomb friction coefficient, FRAC_ONE = 1.
    friction: u32,
    _pad: u32,
};

struct BodyStep {
    mask_lo: vec3<i32>,
    mask_offset: u32,
    mask_extent: vec3<u32>,
    acc_offset: u32,
    work_lo: vec3<i32>,
    moved: u32,
    work_extent: vec3<u32>,
    moving: u32,
    // Surface velocity at voxel (0, 0, 0), plus per_x * x + per_y * y + per_z * z.
    base: vec3<i32>,
    per_x: vec3<i32>,
    per_y: vec3<i32>,
    per_z: vec3<i32>,
    centre: vec3<i32>,
};

@group(0) @binding(0) var<uniform> u: StepUniforms;
@group(0) @binding(1) var mass_in: texture_3d<u32>;
@group(0) @binding(2) var velocity_in: texture_3d<i32>;
@group(0) @binding(3) var mass_out: texture_storage_3d<r32uint, write>;
@group(0) @binding(4) var velocity_out: texture_storage_3d<rgba32sint, write>;
@group(0) @binding(5) var<storage, read> header: BodyHeader;
@group(0) @binding(6) var<storage, read> bodies: array<BodyStep>;
// One word per voxel of each body's voxel box: 1 where the voxel is the body's.
@group(0) @binding(7) var<storage, read> masks: array<u32>;
// BODY_ACC_WORDS per voxel of each body's work box: [mass, momentum x lo, hi, y lo, hi, z lo,
// hi, pushed out]. Zero between steps: body_settle clears what it reads.
@group(0) @binding(8) var<storage, read_write> body_acc: array<atomic<u32>>;
// FORCE_WORDS per body: the sand's change of momentum x, y, z, then twice its moment about
// the body's rounded centre, each 64-bit (lo, hi). Cleared by the host each step.
@group(0) @binding(9) var<storage, read_write> forces: array<atomic<u32>>;
// The rock and this step's bodies, a bit per voxel (brick_list.wgsl's `solid`).
@group(0) @binding(10) var<storage, read> solid: array<u32>;
@group(0) @binding(11) var<storage, read_write> changed_next: array<atomic<u32>>;
@group(0) @binding(12) var<storage, read_write> occupied: array<atomic<u32>>;
@group(0) @binding(13) var<uniform> bricks: BrickUniforms;

const BODY_ACC_WORDS: u32 = 8u;
const FORCE_WORDS: u32 = 12u;

struct Slice {
    body: u32,
    voxel: vec3<i32>,
    inside: bool,
};

// Invocation gid's body and voxel: body j's slice is workgroups j * groups_z .. along z.
fn slice_of(gid: vec3<u32>) -> Slice {
    let depth = header.groups_z * WORKGROUP_EDGE;
    let j = gid.z / depth;
    if j >= header.count {
        return Slice(0u, vec3<i32>(0), false);
    }
    let local = vec3<u32>(gid.x, gid.y, gid.z - j * depth);
    let b = bodies[j];
    return Slice(j, b.work_lo + vec3<i32>(local), all(local < b.work_extent));
}

fn in_work(j: u32, p: vec3<i32>) -> bool {
    let q = p - bodies[j].work_lo;
    return all(q >= vec3<i32>(0)) && all(vec3<u32>(q) < bodies[j].work_extent);
}

// The first body whose work box holds p: the one slice that writes p.
fn owner(p: vec3<i32>) -> u32 {
    for (var k = 0u; k < header.count; k++) {
        if in_work(k, p) {
            return k;
        }
    }
    return header.count;
}

fn is_body(j: u32, p: vec3<i32>) -> bool {
    let b = bodies[j];
    let q = p - b.mask_lo;
    if any(q < vec3<i32>(0)) || any(vec3<u32>(q) >= b.mask_extent) {
        return false;
    }
    let w = vec3<u32>(q);
    return masks[b.mask_offset + w.x + b.mask_extent.x * (w.y + b.mask_extent.y * w.z)] != 0u;
}

fn is_solid(p: vec3<i32>) -> bool {
    let q = vec3<u32>(p);
    let i = q.x + u.size.x * (q.y + u.size.y * q.z);
    return ((solid[i >> 5u] >> (i & 31u)) & 1u) != 0u;
}

fn is_free(p: vec3<i32>) -> bool {
    return in_grid(p, u.size) && !is_solid(p);
}

fn surface_velocity(j: u32, p: vec3<i32>) -> vec3<i32> {
    let b = bodies[j];
    return b.base + b.per_x * p.x + b.per_y * p.y + b.per_z * p.z;
}

fn acc_at(j: u32, p: vec3<i32>) -> u32 {
    let b = bodies[j];
    let q = vec3<u32>(p - b.work_lo);
    return (b.acc_offset + q.x + b.work_extent.x * (q.y + b.work_extent.y * q.z)) * BODY_ACC_WORDS;
}

// The axis step of v's largest component (ties: x, then y, then z); zero for v = 0.
fn dominant(v: vec3<i32>) -> vec3<i32> {
    let a = abs(v);
    if a.x == 0 && a.y == 0 && a.z == 0 {
        return vec3<i32>(0);
    }
    if a.x >= a.y && a.x >= a.z {
        return vec3<i32>(select(-1, 1, v.x > 0), 0, 0);
    }
    if a.y >= a.z {
        return vec3<i32>(0, select(-1, 1, v.y > 0), 0);
    }
    return vec3<i32>(0, 0, select(-1, 1, v.z > 0));
}

fn add_acc(at: u32, v: vec2<u32>) {
    let old = atomicAdd(&body_acc[at], v.x);
    let hi = v.y + select(0u, 1u, old > 0xFFFFFFFFu - v.x);
    if hi != 0u {
        atomicAdd(&body_acc[at + 1u], hi);
    }
}

fn add_force_word(at: u32, v: vec2<u32>) {
    let old = atomicAdd(&forces[at], v.x);
    let hi = v.y + select(0u, 1u, old > 0xFFFFFFFFu - v.x);
    if hi != 0u {
        atomicAdd(&forces[at + 1u], hi);
    }
}

// m * |r| * (sign(r) * dv): one term of a moment.
fn moment(m: u32, r: i32, dv: i32) -> vec2<u32> {
    return momentum(m * u32(abs(r)), select(dv, -dv, r < 0));
}

// Adds the sand's change of momentum m * dv at voxel x to body j's sums: the momentum, and its
// moment about the body's rounded centre with arms of twice (x + 1/2 - centre).
fn add_force(j: u32, x: vec3<i32>, m: u32, dv: vec3<i32>) {
    let at = j * FORCE_WORDS;
    if dv.x != 0 { add_force_word(at, momentum(m, dv.x)); }
    if dv.y != 0 { add_force_word(at + 2u, momentum(m, dv.y)); }
    if dv.z != 0 { add_force_word(at + 4u, momentum(m, dv.z)); }
    let r = 2 * x + vec3<i32>(1) - 2 * bodies[j].centre;
    add_force_word(at + 6u, add_wide(moment(m, r.y, dv.z), moment(m, r.z, -dv.y)));
    add_force_word(at + 8u, add_wide(moment(m, r.z, dv.x), moment(m, r.x, -dv.z)));
    add_force_word(at + 10u, add_wide(moment(m, r.x, dv.y), moment(m, r.y, -dv.x)));
}

fn mark(p: vec3<i32>, occupied_too: bool) {
    let c = vec3<u32>(p) / bricks.edge;
    let b = c.x + bricks.grid.x * (c.y + bricks.grid.y * c.z);
    if atomicLoad(&changed_next[b]) == 0u {
        atomicStore(&changed_next[b], 1u);
    }
    if occupied_too && atomicLoad(&occupied[b]) == 0u {
        atomicStore(&occupied[b], 1u);
    }
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn body_push(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = slice_of(gid);
    if !s.inside {
        return;
    }
    let j = s.body;
    let x = s.voxel;
    let b = bodies[j];
    if b.moved == 0u || !is_body(j, x) {
        return;
    }
    let m = load_u(mass_in, x).x;
    if m == 0u {
        return;
    }
    let v = load_i(velocity_in, x).xyz;
    let vs = surface_velocity(j, x);
    let arm = 2 * x + vec3<i32>(1) - 2 * b.centre;
    var dirs = array<vec3<i32>, 8>(
        dominant(vs),
        dominant(vec3<i32>(arm.x, 0, arm.z)),
        vec3<i32>(0, 1, 0),
        vec3<i32>(1, 0, 0),
        vec3<i32>(-1, 0, 0),
        vec3<i32>(0, 0, 1),
        vec3<i32>(0, 0, -1),
        vec3<i32>(0, -1, 0),
    );
    let reach = i32(max(b.mask_extent.x, max(b.mask_extent.y, b.mask_extent.z))) + 1;
    var found = false;
    var dest = x;
    // First a way to a voxel with room; failing that, to any free voxel (left over capacity).
    for (var round = 0u; round < 2u; round++) {
        for (var d = 0u; d < 8u; d++) {
            let e = dirs[d];
            if found || all(e == vec3<i32>(0)) {
                continue;
            }
            // Out through the body's own voxels to the first that is not: free, or a dead end.
            for (var t = 1; t <= reach; t++) {
                let p = x + e * t;
                if is_body(j, p) {
                    continue;
                }
                if is_free(p) {
                    // Into full sand, it goes up: a full voxel passes it up its column, within
                    // the work box, to the first with room (the surface by the body), as rock
                    // made over sand pushes it up. Sand pushed into the depth of a bed would
                    // leave voxels over capacity that the overflow passes spread through the
                    // whole bed before it could rest.
                    var q = p;
                    for (var c = 0u; c < b.work_extent.y; c++) {
                        let up = q + vec3<i32>(0, 1, 0);
                        if load_u(mass_in, q).x < MASS_ONE || !in_work(j, up) || !is_free(up) {
                            break;
                        }
                        q = up;
                    }
                    if round == 1u || load_u(mass_in, q).x < MASS_ONE {
                        found = true;
                        dest = q;
                    }
                }
                break;
            }
        }
    }
    // No way out (rock, the grid's faces or another body all round): the sand stays, and the
    // step's kernels move it as they move sand in a locked voxel.
    if !found {
        return;
    }
    let at = acc_at(j, dest);
    atomicAdd(&body_acc[at], m);
    if vs.x != 0 { add_acc(at + 1u, momentum(m, vs.x)); }
    if vs.y != 0 { add_acc(at + 3u, momentum(m, vs.y)); }
    if vs.z != 0 { add_acc(at + 5u, momentum(m, vs.z)); }
    atomicStore(&body_acc[acc_at(j, x) + 7u], 1u);
    add_force(j, x, m, vs - v);
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn body_settle(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = slice_of(gid);
    if !s.inside || owner(s.voxel) != s.body {
        return;
    }
    let x = s.voxel;
    let m = load_u(mass_in, x).x;
    let v = load_i(velocity_in, x);
    var total = 0u;
    var mom = array<vec2<u32>, 3>(vec2<u32>(0u), vec2<u32>(0u), vec2<u32>(0u));
    var left = false;
    var moved = false;
    for (var k = 0u; k < header.count; k++) {
        if !in_work(k, x) {
            continue;
        }
        moved = moved || bodies[k].moved != 0u;
        let at = acc_at(k, x);
        let w0 = atomicLoad(&body_acc[at]);
        if w0 != 0u {
            total += w0;
            atomicStore(&body_acc[at], 0u);
            for (var a = 0u; a < 3u; a++) {
                let lo = atomicLoad(&body_acc[at + 1u + 2u * a]);
                let hi = atomicLoad(&body_acc[at + 2u + 2u * a]);
                mom[a] = add_wide(mom[a], vec2<u32>(lo, hi));
                atomicStore(&body_acc[at + 1u + 2u * a], 0u);
                atomicStore(&body_acc[at + 2u + 2u * a], 0u);
            }
        }
        if atomicLoad(&body_acc[at + 7u]) != 0u {
            left = true;
            atomicStore(&body_acc[at + 7u], 0u);
        }
    }
    var m_new = m;
    var v_new = v;
    if left || total != 0u {
        let kept = select(m, 0u, left);
        m_new = kept + total;
        v_new = vec4<i32>(0);
        if m_new != 0u {
            for (var a = 0u; a < 3u; a++) {
                let sum = add_wide(mom[a], momentum(kept, v[a]));
                v_new[a] = mean_of(sum.x, sum.y, m_new);
            }
            v_new.w = select(0, v.w, kept != 0u);
        }
    }
    textureStore(mass_out, STORE_AT(x), vec4<u32>(m_new, 0u, 0u, 0u));
    textureStore(velocity_out, STORE_AT(x), v_new);
    if moved || m_new != m || any(v_new != v) {
        mark(x, m_new != 0u);
    }
}

@compute @workgroup_size(WORKGROUP_EDGE, WORKGROUP_EDGE, WORKGROUP_EDGE)
fn body_contact(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = slice_of(gid);
    if !s.inside || owner(s.voxel) != s.body {
        return;
    }
    let j = s.body;
    let x = s.voxel;
    let v = load_i(velocity_in, x);
    var v_new = v;
    let m = load_u(mass_in, x).x;
    if m != 0u && bodies[j].moving != 0u && !is_solid(x) {
        // The outward normal: away from the body's voxels beside x.
        var n = vec3<i32>(0);
        for (var f = 0u; f < 6u; f++) {
            var e = vec3<i32>(0);
            e[f >> 1u] = select(-1, 1, (f & 1u) == 1u);
            if is_body(j, x + e) {
                n -= e;
            }
        }
        let vs = surface_velocity(j, x);
        var rel = v.xyz - vs;
        let vn = dot(rel, n);
        // Sand on a body presses on it with its weight every step (the step's rest rule took
        // the speed that gravity gave it), besides any speed it had into the body.
        let load = select(0, max(0, u.gravity_step), n.y > 0);
        if any(n != vec3<i32>(0)) && (vn < 0 || load > 0) {
            let c = dot(n, n);
            // Split rel into its normal part (kept only when leaving the body) and the rest.
            let normal = n * (vn / c);
            var t = rel - normal;
            let press = u32(max(0, -vn)) + u32(load);
            // The normal speed lost is press / |n|: 1 / |n| for 1, 2 or 3 unit components.
            let inv_len = select(select(37837u, 46341u, c == 2), u32(FRAC_ONE), c == 1);
            var budget = mul_frac(mul_frac(press, header.friction), inv_len);
            // The sand model's slope friction held sand on a body still against the grid; give
            // that back, so friction acts relative to the body's surface.
            if u.model == MODEL_SAND && n.y > 0 {
                budget += u32(u.friction_step);
            }
            let a = abs(t);
            let sum = u32(a.x) + u32(a.y) + u32(a.z);
            if sum <= budget {
                t = vec3<i32>(0);
            } else {
                let shift = u32(max(0, i32(FRAC_BITS) - i32(countLeadingZeros(sum))));
                let s2 = sum >> shift;
                let b2 = budget >> shift;
                let q = ((s2 - b2) << FRAC_BITS) / s2;
                for (var i = 0u; i < 3u; i++) {
                    let kept = i32(mul_frac(u32(a[i]), q));
                    t[i] = select(kept, -kept, t[i] < 0);
                }
            }
            rel = t + select(vec3<i32>(0), normal, vn > 0);
            v_new = vec4<i32>(vs + rel, v.w);
            add_force(j, x, m, v_new.xyz - v.xyz);
        }
    }
    textureStore(velocity_out, STORE_AT(x), v_new);
    if any(v_new != v) {
        mark(x, false);
    }
}
