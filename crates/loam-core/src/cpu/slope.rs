//! CPU port of the sand model's slope stage: `slope_heights.wgsl` (`loam.slope_heights`),
//! `shaders/slope.wgsl` (shared), `slope_flux.wgsl` (`loam.slope_flux`) and `slope_apply.wgsl`
//! (`loam.slope_apply`). Same names, same steps; the CPU runs each over the whole grid where the
//! GPU runs it over the bricks its lists hold (the results agree wherever they are read).

use super::common::*;
use crate::model::{DEEP_GRADIENT_REACH, DEEP_GRADIENT_WEIGHTS, DEEP_WINDOW, LOCAL_HEIGHT_BITS, PULL_LIMIT_BITS, FLUX_PART_BITS, FLUX_PART_MAX, GRADIENT_WEIGHTS, HEIGHT_ONE, MASS_TO_HEIGHT, SLOPE_WINDOW, SUPPORT_DEPTH};
use crate::units::MASS_ONE;
use crate::{Solid, StepUniforms};

/// The mass, velocity and rock a kernel reads.
type Inputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a Solid);


/// What `slope_apply` reads: mass, velocity, the flux `slope_flux` wrote, the local heights.
pub type ApplyInputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a [Flux], &'a [u32], &'a Solid);

/// What `slope_flux` reads: mass, velocity, the local heights and the rock.
pub type FluxInputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a [u32], &'a Solid);

/// What `slope_flux` writes per voxel: four words of two 16-bit parts, direction 2w low, 2w+1 high.
pub type Flux = [u32; 4];

fn mass_at(mass_in: &[u32], u: &StepUniforms, p: V3) -> u32 {
    mass_in[index(p, u.size)]
}

fn velocity_at(velocity_in: &[[i32; 4]], u: &StepUniforms, p: V3) -> [i32; 4] {
    velocity_in[index(p, u.size)]
}

pub(crate) fn slope_direction(i: u32) -> V3 {
    let j = (i + u32::from(i >= 4)) as i32;
    [j % 3 - 1, 0, j / 3 - 1]
}

fn is_diagonal(i: u32) -> bool {
    let d = slope_direction(i);
    d[0] != 0 && d[2] != 0
}

fn column_in_grid(c: V3, u: &StepUniforms) -> bool {
    c[0] >= 0 && c[2] >= 0 && (c[0] as u32) < u.size[0] && (c[2] as u32) < u.size[2]
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `loam.slope_heights` over the whole grid: each voxel's local height, the sand its column
/// holds from SLOPE_WINDOW levels below to SLOPE_WINDOW above (below the floor and rock count
/// as full: both support sand), in mass units. The slope rule compares these heights between
/// neighbouring columns.
pub fn slope_heights(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), heights_out: &mut [u32]) {
    for_each_voxel(u, |p| heights_out[index(p, u.size)] = measure_height(u, (mass_in, solid), p));
}

fn measure_height(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), c: V3) -> u32 {
    let (mut h, mut deep) = (0u32, 0u32);
    // With flow the deep height too, packed above the local height; above the voxel it counts
    // the sand lying on it, up to the first empty voxel.
    let window = if u.flow != 0 { DEEP_WINDOW } else { SLOPE_WINDOW };
    let mut gap = false;
    for j in -window..=window {
        let y = c[1] + j;
        let level = if y < 0 || (y < u.size[1] as i32 && solid.at([c[0], y, c[2]])) {
            MASS_ONE
        } else if y < u.size[1] as i32 {
            mass_at(mass_in, u, [c[0], y, c[2]]).min(MASS_ONE)
        } else {
            0
        };
        gap = gap || (j > 0 && level == 0);
        // Above a gap and beyond the local height's levels nothing more counts (the WGSL stops
        // there: most voxels it runs on are air).
        if gap && j > SLOPE_WINDOW {
            break;
        }
        if !gap && u.flow != 0 {
            deep += level;
        }
        if j.abs() <= SLOPE_WINDOW {
            h += level;
        }
    }
    h | ((deep >> MASS_TO_HEIGHT) << LOCAL_HEIGHT_BITS)
}

/// The local height at `c`, as `slope_heights` measured it.
fn local_height(u: &StepUniforms, heights_in: &[u32], c: V3) -> u32 {
    heights_in[index(c, u.size)] & ((1 << LOCAL_HEIGHT_BITS) - 1)
}

/// The deep height at `c` (with flow: DEEP_WINDOW levels, height units; else 0).
fn deep_height(u: &StepUniforms, heights_in: &[u32], c: V3) -> u32 {
    heights_in[index(c, u.size)] >> LOCAL_HEIGHT_BITS
}

/// Whether the sand at `p` rests, so that the slope rule may move it: it is not falling, and it
/// lies on the floor, on rock or on full sand that is not falling either, nor is the full sand
/// under that for SUPPORT_DEPTH voxels.
fn rests(u: &StepUniforms, (mass_in, velocity_in, solid): Inputs<'_>, p: V3) -> bool {
    if velocity_at(velocity_in, u, p)[1] < 0 {
        return false;
    }
    if p[1] == 0 {
        return true;
    }
    let below = [p[0], p[1] - 1, p[2]];
    if solid.at(below) {
        return true;
    }
    if mass_at(mass_in, u, below) < MASS_ONE || velocity_at(velocity_in, u, below)[1] < 0 {
        return false;
    }
    for j in 2..=SUPPORT_DEPTH {
        let q = [p[0], p[1] - j, p[2]];
        if q[1] < 0 || solid.at(q) || mass_at(mass_in, u, q) < MASS_ONE {
            break;
        }
        if velocity_at(velocity_in, u, q)[1] < 0 {
            return false;
        }
    }
    true
}

/// How much steeper than the angle of repose the surface at a voxel is, toward each of its eight
/// neighbour columns, in height units, with their sum and the largest.
#[derive(Default)]
struct Excess {
    e: [u32; 8],
    sum: u32,
    most: u32,
}

fn slope_excess(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), heights_in: &[u32], p: V3) -> Excess {
    let mut x = Excess::default();
    let hp = local_height(u, heights_in, p);
    for i in 0..8u32 {
        let n = add(p, slope_direction(i));
        x.e[i as usize] = 0;
        // Sand can only go where there is room: a neighbour inside the grid, not rock, not full.
        if column_in_grid(n, u) && !solid.at(n) && mass_at(mass_in, u, n) < MASS_ONE {
            // The neighbour column, raised by the rise the angle of repose allows over the
            // distance to it (one voxel, or √2 along a diagonal): what stands above that fails.
            let rise = if is_diagonal(i) { u.repose_rise_diagonal } else { u.repose_rise };
            let hn = local_height(u, heights_in, n) + rise;
            if hp > hn {
                x.e[i as usize] = (hp - hn) >> MASS_TO_HEIGHT;
            }
        }
        x.sum += x.e[i as usize];
        x.most = x.most.max(x.e[i as usize]);
    }
    x
}

/// Whether the voxel at `p` is at the surface: the top of the grid, or neither full sand nor
/// rock above.
fn exposed(u: &StepUniforms, (mass_in, solid): (&[u32], &Solid), p: V3) -> bool {
    let above = [p[0], p[1] + 1, p[2]];
    p[1] + 1 >= u.size[1] as i32 || (!solid.at(above) && mass_at(mass_in, u, above) < MASS_ONE)
}

/// `loam.slope_flux` over the whole grid: what each voxel sends in each direction.
#[allow(clippy::needless_range_loop, clippy::manual_checked_ops)] // the WGSL's loop, as written there
pub fn slope_flux(u: &StepUniforms, (mass_in, velocity_in, heights_in, solid): FluxInputs<'_>, flux_out: &mut [Flux]) {
    for_each_voxel(u, |p| {
        let mut out = [0u32; 8];
        let m = mass_at(mass_in, u, p);
        // Only resting sand at the surface fails: buried sand is held by what lies on it, and
        // falling sand is advection's.
        if m != 0 && exposed(u, (mass_in, solid), p) && rests(u, (mass_in, velocity_in, solid), p) {
            let x = slope_excess(u, (mass_in, solid), heights_in, p);
            if x.sum != 0 {
                // Half the steepest excess moves (in mass units): enough to bring the slope back
                // toward the angle of repose in one step without overshooting it.
                let moved = m.min(x.most << (MASS_TO_HEIGHT - 1));
                for i in 0..8 {
                    if x.e[i] != 0 {
                        // Shared in proportion to the excess toward each neighbour, and never more
                        // than the neighbour has room for (mass exact, nothing above capacity).
                        let room = MASS_ONE - mass_at(mass_in, u, add(p, slope_direction(i as u32)));
                        out[i] = (moved * x.e[i] / x.sum).min(room.min(FLUX_PART_MAX));
                    }
                }
            }
        }
        flux_out[index(p, u.size)] = [0, 2, 4, 6].map(|i| out[i] | (out[i + 1] << FLUX_PART_BITS));
    });
}

/// The part of the flux `words` sent toward direction `i`.
fn flux_part(words: Flux, i: u32) -> u32 {
    (words[(i >> 1) as usize] >> ((i & 1) * FLUX_PART_BITS)) & FLUX_PART_MAX
}

fn sent_total(words: Flux) -> u32 {
    (0..8).map(|i| flux_part(words, i)).sum()
}

fn isqrt(n: u32) -> u32 {
    let mut x = n;
    let mut r = 0u32;
    for i in 0..16u32 {
        let bit = 1u32 << (30 - 2 * i);
        if x >= r + bit {
            x -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
    }
    r
}

fn norm2(a: u32, b: u32) -> u32 {
    let s = (17 - a.max(b).leading_zeros() as i32).max(0) as u32;
    let (sa, sb) = (a >> s, b >> s);
    isqrt(sa * sa + sb * sb) << s
}

fn scale(v: i32, n: u32, d: u32) -> i32 {
    let q = div_wide(mul_wide(v.unsigned_abs(), n), d) as i32;
    if v < 0 {
        q.wrapping_neg()
    } else {
        q
    }
}

#[derive(Default)]
struct Momentum {
    pos: [[u32; 2]; 3],
    neg: [[u32; 2]; 3],
}

#[allow(clippy::needless_range_loop)] // the WGSL's loop, as written there
fn add_momentum(acc: &mut Momentum, part: u32, v: [i32; 4]) {
    for a in 0..3 {
        let p = mul_wide(part, v[a].unsigned_abs());
        if v[a] >= 0 {
            acc.pos[a] = add_wide(acc.pos[a], p);
        } else {
            acc.neg[a] = add_wide(acc.neg[a], p);
        }
    }
}

/// The surface's downhill gradient at `q` (x, z) in height units per voxel, so tan of its slope
/// is |g| / HEIGHT_ONE: Sobel weights over the eight neighbour columns' local heights, exact for
/// a plane. A column outside the grid, or rock at q's level, counts as high as q's (a wall).
/// Divided toward zero, so mirrored scenes stay mirrored.
fn downhill(u: &StepUniforms, heights_in: &[u32], solid: &Solid, q: V3) -> [i32; 2] {
    let hq = local_height(u, heights_in, q) as i32;
    let mut g = [0i32; 2];
    for i in 0..8u32 {
        let d = slope_direction(i);
        let n = add(q, d);
        let h = if column_in_grid(n, u) && !solid.at(n) { local_height(u, heights_in, n) as i32 } else { hq };
        let w = if is_diagonal(i) { 1 } else { 2 };
        g[0] += d[0] * ((hq - h) * w);
        g[1] += d[2] * ((hq - h) * w);
    }
    g.map(|c| c / (GRADIENT_WEIGHTS << MASS_TO_HEIGHT))
}

/// With flow: the downhill gradient of the deep heights at `q` (x, z), in height units per voxel,
/// fitted as a plane over the 5 × 5 columns about `q` (least squares: each column's offset times
/// its drop, over Σ offset² = DEEP_GRADIENT_WEIGHTS). A voxel surface is a staircase: over three
/// columns the partial voxels at its steps read a slope a level steeper than the flank's, and the
/// pull kept them sliding for seconds after a heap's supply stopped; over five the steps average
/// out. A column outside the grid or rock at q's level, or behind such a column on the way from
/// q, counts as high as q's (a wall). Divided toward zero, so mirrored scenes stay mirrored.
fn deep_downhill(u: &StepUniforms, heights_in: &[u32], solid: &Solid, q: V3) -> [i32; 2] {
    let dq = deep_height(u, heights_in, q) as i32;
    let open = |c: V3| column_in_grid(c, u) && !solid.at(c);
    let mut gd = [0i32; 2];
    for dz in -DEEP_GRADIENT_REACH..=DEEP_GRADIENT_REACH {
        for dx in -DEEP_GRADIENT_REACH..=DEEP_GRADIENT_REACH {
            let n = add(q, [dx, 0, dz]);
            let on_the_way = add(q, [dx / 2, 0, dz / 2]);
            let hd = if open(n) && open(on_the_way) { deep_height(u, heights_in, n) as i32 } else { dq };
            gd[0] += dx * (dq - hd);
            gd[1] += dz * (dq - hd);
        }
    }
    gd.map(|c| c / DEEP_GRADIENT_WEIGHTS)
}

/// HEIGHT_ONE² (1 + tan² of the slope): the normal of a slope of gradient g is HEIGHT_ONE over
/// its square root.
fn slope_norm(g: [i32; 2]) -> u32 {
    HEIGHT_ONE * HEIGHT_ONE + (g[0] * g[0]) as u32 + (g[1] * g[1]) as u32
}

/// The impact speed turned along the surface: a grain that lands (or that gravity pulls, one
/// step's worth) on a slope keeps the tangential part of its speed, sin a, whose horizontal part
/// is sin a cos a = tan a / (1 + tan² a) of it, downhill.
fn slide(impact: u32, g: [i32; 2], norm: u32) -> [i32; 2] {
    if impact == 0 {
        return [0, 0];
    }
    let s = impact as i32;
    g.map(|c| scale(s, c.unsigned_abs() * HEIGHT_ONE, norm) * c.signum())
}

/// What of the impact slides: all of it on a slope steeper than the angle of repose; none on a
/// gentler one, where static friction holds the grains that land and gravity's pull alike.
fn sliding_impact(u: &StepUniforms, impact: u32, g: [i32; 2]) -> u32 {
    let rise = u.repose_rise >> MASS_TO_HEIGHT;
    if (g[0] * g[0]) as u32 + (g[1] * g[1]) as u32 > rise * rise {
        impact
    } else {
        0
    }
}

/// Coulomb friction on the horizontal speed (vx, vz): takes `f` of it, stopped rather than
/// reversed. Without flow `f` is [`slope_friction`]; with flow, flow_friction_step.
fn friction(v: [i32; 2], f: u32) -> [i32; 2] {
    let speed = norm2(v[0].unsigned_abs(), v[1].unsigned_abs());
    if speed <= f {
        return [0, 0];
    }
    [scale(v[0], speed - f, speed), scale(v[1], speed - f, speed)]
}

/// The friction of a step on a slope of normal `norm`: the horizontal part of tan(repose) g cos a
/// along the slope, friction_step cos² a. At the angle of repose it balances the pull of `slide`
/// exactly.
fn slope_friction(u: &StepUniforms, norm: u32) -> u32 {
    div_wide(mul_wide(u.friction_step as u32, HEIGHT_ONE * HEIGHT_ONE), norm)
}

/// With flow: the friction of a landing, Coulomb's on its impulse. Sand that lands with speed
/// `landing` on a slope of normal `norm` loses the normal part of it, landing cos a; friction
/// takes up to μ times that along the surface, whose horizontal part is μ landing cos² a
/// (μ = flow_friction_step / gravity_step). So a grain that lands on a slope gentler than the
/// friction angle stops there, and one that lands on a steeper slope keeps only
/// landing cos a (sin a − μ cos a) of its speed along it.
fn landing_friction(u: &StepUniforms, landing: u32, norm: u32) -> u32 {
    if landing == 0 || u.gravity_step <= 0 {
        return 0;
    }
    let mu_landing = div_wide(mul_wide(landing, u.flow_friction_step.max(0) as u32), u.gravity_step as u32);
    div_wide(mul_wide(mu_landing, HEIGHT_ONE * HEIGHT_ONE), norm)
}

/// With flow: gravity's push on sand that rests or touches sand below it, one step's worth, down
/// the gradient `g` of the deep heights (slope_apply.wgsl's `pull`).
fn pull(u: &StepUniforms, g: [i32; 2]) -> [i32; 2] {
    let s = u.gravity_step.clamp(0, u.max_speed >> PULL_LIMIT_BITS);
    g.map(|c| scale(s, c.unsigned_abs().min(HEIGHT_ONE << PULL_LIMIT_BITS), HEIGHT_ONE) * c.signum())
}

/// `loam.slope_apply` over the whole grid: moves what `slope_flux` sends, then sand's contact.
pub fn slope_apply(
    u: &StepUniforms,
    (mass_in, velocity_in, flux_in, heights_in, solid): ApplyInputs<'_>,
    mass_out: &mut [u32],
    velocity_out: &mut [[i32; 4]],
) {
    for_each_voxel(u, |q| {
        let i = index(q, u.size);
        let m = mass_in[i];
        let v_all = velocity_in[i];
        // What the voxel keeps, plus what its neighbours send it (direction 7 - d is the
        // opposite of d): mass moves exactly, each part once.
        let kept = m - sent_total(flux_in[i]);
        let mut total = kept;
        let mut moved = kept != m;
        let mut acc = Momentum::default();
        add_momentum(&mut acc, kept, v_all);
        for d in 0..8u32 {
            let s = add(q, slope_direction(d));
            if column_in_grid(s, u) {
                let part = flux_part(flux_in[index(s, u.size)], 7 - d);
                if part != 0 {
                    total += part;
                    moved = true;
                    add_momentum(&mut acc, part, velocity_at(velocity_in, u, s));
                }
            }
        }
        // Where sand moved, its velocity is the mass-weighted mean of what arrived.
        let mut v = [v_all[0], v_all[1], v_all[2]];
        if moved {
            v = [0, 1, 2].map(|a| weighted_mean(acc.pos[a], acc.neg[a], total));
        }
        // Resting sand slides with the impact it brings (the fall advection stopped, or one
        // step of gravity) where the slope is steep enough, then friction slows it.
        let mut w = v_all[3].max(0);
        let resting = total != 0 && rests(u, (mass_in, velocity_in, solid), q);
        // With flow, sand touching sand below it (or the floor, or rock) is pushed too.
        let flow = u.flow != 0;
        let below = [q[0], q[1] - 1, q[2]];
        let touching = flow && !resting && total != 0 && (q[1] == 0 || solid.at(below) || mass_at(mass_in, u, below) != 0);
        if touching {
            let p = pull(u, deep_downhill(u, heights_in, solid, q));
            let h = friction([v[0].wrapping_add(p[0]), v[2].wrapping_add(p[1])], u.flow_friction_step.max(0) as u32);
            v = [h[0], v[1], h[1]];
        }
        if resting {
            let g = downhill(u, heights_in, solid, q);
            let norm = slope_norm(g);
            let h = if flow {
                let landing = v_all[3].wrapping_neg().max(0) as u32;
                let s = slide(sliding_impact(u, landing, g), g, norm);
                let p = pull(u, deep_downhill(u, heights_in, solid, q));
                let f = (u.flow_friction_step.max(0) as u32).saturating_add(landing_friction(u, landing, norm));
                friction([v[0].wrapping_add(s[0]).wrapping_add(p[0]), v[2].wrapping_add(s[1]).wrapping_add(p[1])], f)
            } else {
                let impact = (v_all[3].wrapping_neg().max(0) + u.gravity_step.max(0)) as u32;
                let s = slide(sliding_impact(u, impact, g), g, norm);
                friction([v[0].wrapping_add(s[0]), v[2].wrapping_add(s[1])], slope_friction(u, norm))
            };
            v = [h[0], v[1], h[1]];
            w = 0;
        }
        if total == 0 {
            w = 0;
        }
        let v = v.map(|c| c.clamp(-u.max_speed, u.max_speed));
        mass_out[i] = total;
        velocity_out[i] = [v[0], v[1], v[2], w];
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_pair_with_their_opposites() {
        for i in 0..8 {
            let (d, o) = (slope_direction(i), slope_direction(7 - i));
            assert_eq!(d.map(|c| -c), o, "{i}");
            assert_ne!(d, [0, 0, 0]);
        }
    }

    #[test]
    fn isqrt_is_the_floor_of_the_square_root() {
        for n in [0u32, 1, 2, 3, 4, 15, 16, 17, 99, 1 << 20, (1 << 31) - 1, u32::MAX] {
            let r = isqrt(n) as u64;
            assert!(r * r <= n as u64 && (r + 1) * (r + 1) > n as u64, "{n}");
        }
    }

    #[test]
    fn norm2_is_close_to_the_length() {
        for (a, b) in [(3u32, 4u32), (0, 7), (1 << 30, 1 << 30), (123_456, 654_321), (65536, 1)] {
            let exact = ((a as f64).powi(2) + (b as f64).powi(2)).sqrt();
            let got = norm2(a, b) as f64;
            assert!(got <= exact + 1e-9 && got >= exact * (1.0 - 1e-4) - 1.0, "{a} {b}: {got} vs {exact}");
        }
    }
}
