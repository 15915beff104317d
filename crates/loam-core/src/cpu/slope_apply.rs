//! CPU port of `slope_apply.wgsl` (`loam.slope_apply`), the second half of the sand model's
//! slope rule (the heights and the flux it reads: [`super::slope`]) and sand's contact: the
//! move, sliding, Coulomb friction, and with flow gravity's pull down the deep gradient. Same
//! names, same steps as the WGSL.

use super::common::*;
use super::slope::{add, column_in_grid, deep_height, is_diagonal, local_height, rests, slope_direction, velocity_at, mass_at, Flux};
use crate::model::{DEEP_GRADIENT_REACH, DEEP_GRADIENT_WEIGHTS, FLUX_PART_BITS, FLUX_PART_MAX, GRADIENT_WEIGHTS, HEIGHT_ONE, MASS_TO_HEIGHT, PULL_LIMIT_BITS};
use crate::{Solid, StepUniforms};

/// What `slope_apply` reads: mass, velocity, the flux `slope_flux` wrote, the local heights.
pub type ApplyInputs<'a> = (&'a [u32], &'a [[i32; 4]], &'a [Flux], &'a [u32], &'a Solid);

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
    let open = |c: V3| is_open(solid, c, u.size);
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
    use crate::model::LOCAL_HEIGHT_BITS;
    use crate::SimParams;

    /// Heights whose deep part is `deep(x, z)` voxels (height units) at every level.
    fn deep_heights(size: [u32; 3], deep: impl Fn(i32, i32) -> f64) -> Vec<u32> {
        let mut h = vec![0u32; (size[0] * size[1] * size[2]) as usize];
        for z in 0..size[2] as i32 {
            for y in 0..size[1] as i32 {
                for x in 0..size[0] as i32 {
                    h[index([x, y, z], size)] = ((deep(x, z) * HEIGHT_ONE as f64) as u32) << LOCAL_HEIGHT_BITS;
                }
            }
        }
        h
    }

    #[test]
    fn the_deep_gradient_is_exact_for_a_plane_and_reads_a_staircase_at_its_mean_slope() {
        let size = [12, 3, 12];
        let u = SimParams { flow: true, ..SimParams::default() }.uniforms(size);
        let solid = Solid::empty(size);
        // A plane falling 0.5 voxel per column along x and 0.25 along z: downhill (0.5, 0.25).
        let plane = deep_heights(size, |x, z| 10.0 - 0.5 * x as f64 - 0.25 * z as f64);
        let g = deep_downhill(&u, &plane, &solid, [6, 1, 6]);
        assert_eq!(g, [HEIGHT_ONE as i32 / 2, HEIGHT_ONE as i32 / 4]);
        // A staircase of whole voxels down along x, one step every two columns (a mean slope of
        // 0.5): Sobel's 3 × 3 reads 0 on a tread and 1 at a step; the 5 × 5 fit 0.4–0.6 at both.
        let stairs = deep_heights(size, |x, _| 10.0 - (x / 2) as f64);
        for x in 4..8 {
            let g = deep_downhill(&u, &stairs, &solid, [x, 1, 6]);
            let tan = g[0] as f64 / HEIGHT_ONE as f64;
            assert!((0.4..=0.6).contains(&tan) && g[1] == 0, "x = {x}: {g:?}");
        }
        // Rock on the way counts as a wall: behind it the columns read as high as the voxel's.
        let mut walled = Solid::empty(size);
        for z in 0..12 {
            for y in 0..3 {
                walled.set(index([7, y, z], size), true).unwrap();
            }
        }
        let g = deep_downhill(&u, &plane, &walled, [6, 1, 6]);
        assert!(g[0] < HEIGHT_ONE as i32 / 2 && g[0] > 0, "the wall's side reads no drop: {g:?}");
    }

    #[test]
    fn a_landing_on_a_slope_gentler_than_the_friction_angle_stops_and_on_a_steeper_one_slides() {
        let size = [8, 8, 8];
        let u = SimParams { flow: true, repose: 25.0, ..SimParams::default() }.uniforms(size);
        let mu = u.flow_friction_step as f64 / u.gravity_step as f64;
        let landing = 20 * u.gravity_step as u32;
        for tan in [0.3, 0.5, mu - 0.05, mu + 0.05, 1.2, 2.0] {
            let g = [(tan * HEIGHT_ONE as f64) as i32, 0];
            let norm = slope_norm(g);
            let s = slide(landing, g, norm);
            let left = friction(s, landing_friction(&u, landing, norm));
            if tan < mu {
                assert_eq!(left, [0, 0], "tan {tan}: the landing stops (μ = {mu:.3})");
            } else {
                // What is left is landing cos² a (tan a − μ), within the integer rounding.
                let cos2 = 1.0 / (1.0 + tan * tan);
                let expected = landing as f64 * cos2 * (tan - mu);
                assert!((left[0] as f64 - expected).abs() <= 0.01 * landing as f64 && left[1] == 0, "tan {tan}: {left:?} against {expected:.0}");
            }
        }
        assert_eq!(landing_friction(&u, 0, slope_norm([0, 0])), 0);
        let weightless = SimParams { flow: true, gravity: 0.0, ..SimParams::default() }.uniforms(size);
        assert_eq!(landing_friction(&weightless, landing, slope_norm([0, 0])), 0, "no gravity, no μ to take");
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
