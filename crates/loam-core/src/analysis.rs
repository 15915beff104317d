//! Measurements of a state against granular physics: the deposit's height field, its radial
//! profile about the vertical axis through the centre of mass, the runout radius and the flank
//! slope (angle of repose), and how much of a falling body stays inside its ballistic box.
//! Used by the tests and by `loam report fidelity`.

use crate::State;

/// Heights of the sand in each column (x, z), in voxels: the sum of its densities. Indexed
/// x fastest, `x + size[0] * z`.
pub fn height_field(state: &State) -> Vec<f64> {
    let [sx, sy, sz] = state.size();
    let mut h = vec![0.0; (sx * sz) as usize];
    for z in 0..sz {
        for y in 0..sy {
            for x in 0..sx {
                h[(x + sx * z) as usize] += state.mass[state.index([x, y, z])] as f64 / crate::units::MASS_ONE as f64;
            }
        }
    }
    h
}

/// A deposit seen from above: its height field and the vertical axis through its centre.
#[derive(Clone, Debug)]
pub struct Deposit {
    /// Columns along x and z.
    pub columns: [u32; 2],
    /// [`height_field`].
    pub height: Vec<f64>,
    /// The centre of mass in x and z (voxel centres at integers).
    pub centre: [f64; 2],
}

impl Deposit {
    /// The deposit of `state`.
    pub fn of(state: &State) -> Self {
        let [sx, _, sz] = state.size();
        let height = height_field(state);
        let (mut m, mut cx, mut cz) = (0.0, 0.0, 0.0);
        for z in 0..sz {
            for x in 0..sx {
                let h = height[(x + sx * z) as usize];
                m += h;
                cx += h * x as f64;
                cz += h * z as f64;
            }
        }
        let centre = if m > 0.0 { [cx / m, cz / m] } else { [sx as f64 / 2.0, sz as f64 / 2.0] };
        Self { columns: [sx, sz], height, centre }
    }

    /// The mean height in rings of width `ring` voxels about the centre: (ring's mid radius,
    /// mean height), innermost first, out to the farthest column.
    pub fn radial_profile(&self, ring: f64) -> Vec<(f64, f64)> {
        let [sx, sz] = self.columns;
        let mut sum: Vec<(f64, u32)> = Vec::new();
        for z in 0..sz {
            for x in 0..sx {
                let r = ((x as f64 - self.centre[0]).powi(2) + (z as f64 - self.centre[1]).powi(2)).sqrt();
                let bin = (r / ring) as usize;
                if sum.len() <= bin {
                    sum.resize(bin + 1, (0.0, 0));
                }
                sum[bin].0 += self.height[(x + sx * z) as usize];
                sum[bin].1 += 1;
            }
        }
        sum.iter().enumerate().filter(|(_, (_, n))| *n > 0).map(|(i, (h, n))| ((i as f64 + 0.5) * ring, h / *n as f64)).collect()
    }

    /// The runout radius: where the ring-averaged height (rings of one voxel) first falls below
    /// `edge` voxels, interpolated linearly between rings.
    pub fn radius(&self, edge: f64) -> f64 {
        let profile = self.radial_profile(1.0);
        let mut prev = (0.0, profile.first().map_or(0.0, |p| p.1));
        for &(r, h) in &profile {
            if h < edge {
                if prev.1 <= edge {
                    return r;
                }
                return prev.0 + (r - prev.0) * (prev.1 - edge) / (prev.1 - h);
            }
            prev = (r, h);
        }
        prev.0
    }

    /// The front: the outer edge of the outermost one-voxel ring about the centre whose mean
    /// height exceeds `edge` voxels (0 when none does). Unlike [`Deposit::radius`] it does not
    /// stop at the first thin ring: sand that ran out past a gap still counts.
    pub fn front(&self, edge: f64) -> f64 {
        self.radial_profile(1.0).iter().filter(|p| p.1 > edge).map(|p| p.0 + 0.5).fold(0.0, f64::max)
    }

    /// The radius about the centre within which `share` (0..=1) of the sand lies: the distance
    /// of the column at which the columns nearer than it, with it, first hold that share.
    pub fn radius_holding(&self, share: f64) -> f64 {
        let [sx, sz] = self.columns;
        let mut columns: Vec<(f64, f64)> = Vec::new();
        for z in 0..sz {
            for x in 0..sx {
                let h = self.height[(x + sx * z) as usize];
                if h > 0.0 {
                    columns.push(((x as f64 - self.centre[0]).hypot(z as f64 - self.centre[1]), h));
                }
            }
        }
        columns.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = columns.iter().map(|c| c.1).sum();
        let mut held = 0.0;
        for &(r, h) in &columns {
            held += h;
            if held >= share * total {
                return r;
            }
        }
        columns.last().map_or(0.0, |c| c.0)
    }

    /// The flank's angle in degrees: a least-squares line through the ring-averaged profile
    /// where it lies between `low` and `high` times the largest height (the cone's flank, not
    /// its rounded top or its thin foot). None when fewer than three rings lie there.
    pub fn flank_angle(&self, low: f64, high: f64) -> Option<f64> {
        let profile = self.radial_profile(1.0);
        let top = profile.iter().map(|p| p.1).fold(0.0, f64::max);
        let peak = profile.iter().position(|p| p.1 == top)?;
        let flank: Vec<(f64, f64)> = profile[peak..].iter().copied().filter(|&(_, h)| h >= low * top && h <= high * top).collect();
        let slope = least_squares_slope(&flank)?;
        Some((-slope).atan().to_degrees())
    }
}

/// The slope of the least-squares line through `points`; None for fewer than three.
pub fn least_squares_slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The least-squares fit y = c * x^p through points with x, y > 0 (a line in log-log): (c, p).
pub fn power_law_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let logs: Vec<(f64, f64)> = points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.ln(), p.1.ln())).collect();
    let p = least_squares_slope(&logs)?;
    let n = logs.len() as f64;
    let (mx, my) = (logs.iter().map(|l| l.0).sum::<f64>() / n, logs.iter().map(|l| l.1).sum::<f64>() / n);
    Some(((my - p * mx).exp(), p))
}

/// The share of `state`'s mass inside the box `min..=max` (voxel coordinates, clamped).
pub fn mass_share_in_box(state: &State, min: [i64; 3], max: [i64; 3]) -> f64 {
    let total = state.total_mass();
    if total == 0 {
        return 0.0;
    }
    let mut inside = 0u64;
    for (i, &m) in state.mass.iter().enumerate() {
        let p = state.position(i);
        if (0..3).all(|a| (p[a] as i64) >= min[a] && (p[a] as i64) <= max[a]) {
            inside += m as u64;
        }
    }
    inside as f64 / total as f64
}

/// The lowest and highest levels (y) holding mass, and the largest density, of `state`.
pub fn vertical_extent(state: &State) -> Option<(u32, u32, f32)> {
    let mut out: Option<(u32, u32, f32)> = None;
    for (i, &m) in state.mass.iter().enumerate() {
        if m != 0 {
            let y = state.position(i)[1];
            let d = crate::units::mass_to_density(m);
            out = Some(match out {
                None => (y, y, d),
                Some((lo, hi, top)) => (lo.min(y), hi.max(y), top.max(d)),
            });
        }
    }
    out
}

/// Voxels whose mass differs from their mirror under x ↔ −x, z ↔ −z and x ↔ z (the last only on
/// a square grid; 0 otherwise), about the grid's centre: a symmetric scene must keep all three 0.
pub fn mirror_asymmetry(s: &State) -> [usize; 3] {
    let [sx, sy, sz] = s.size();
    let mut broken = [0; 3];
    for z in 0..sz {
        for y in 0..sy {
            for x in 0..sx {
                let m = s.mass[s.index([x, y, z])];
                broken[0] += usize::from(m != s.mass[s.index([sx - 1 - x, y, z])]);
                broken[1] += usize::from(m != s.mass[s.index([x, y, sz - 1 - z])]);
                broken[2] += usize::from(sx == sz && m != s.mass[s.index([z, y, x])]);
            }
        }
    }
    broken
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cone_measures_its_own_slope_and_radius() {
        // A cone of radius 20 and slope 33° on a 64² floor.
        let mut s = State::new([64, 24, 64]).unwrap();
        let tan = 33f32.to_radians().tan();
        s.add_height_field(1.0, |x, z| (20.0 - ((x - 32.0).powi(2) + (z - 32.0).powi(2)).sqrt()).max(0.0) * tan).unwrap();
        let d = Deposit::of(&s);
        assert!((d.centre[0] - 32.0).abs() < 0.01 && (d.centre[1] - 32.0).abs() < 0.01, "{:?}", d.centre);
        let angle = d.flank_angle(0.2, 0.8).unwrap();
        assert!((angle - 33.0).abs() < 1.0, "{angle}");
        let r = d.radius(0.5);
        assert!((r - (20.0 - 0.5 / tan as f64)).abs() < 1.0, "{r}");
    }

    #[test]
    fn the_front_is_the_outermost_ring_above_the_edge_and_counts_sand_past_a_gap() {
        // A disc of radius 6 and height 2, and a ring of height 0.5 from radius 9 to 11 past a gap.
        let mut s = State::new([40, 4, 40]).unwrap();
        s.add_height_field(1.0, |x, z| {
            let r = ((x - 20.0).powi(2) + (z - 20.0).powi(2)).sqrt();
            if r <= 6.0 {
                2.0
            } else if (9.0..=11.0).contains(&r) {
                0.5
            } else {
                0.0
            }
        })
        .unwrap();
        let d = Deposit::of(&s);
        let (front, first) = (d.front(0.25), d.radius(0.25));
        assert!((10.5..=12.0).contains(&front), "the ring past the gap sets the front: {front}");
        assert!(first < 8.0, "the first thin ring ends radius(): {first}");
        assert_eq!(d.front(3.0), 0.0, "no ring stands 3 voxels high");
        // The disc holds 2·π·6² ≈ 226 voxels and the ring 0.5·π·(11² − 9²) ≈ 63: 99% lies past 9.
        let r99 = d.radius_holding(0.99);
        assert!((9.0..=11.5).contains(&r99), "{r99}");
        let r50 = d.radius_holding(0.5);
        assert!(r50 > 3.0 && r50 < 6.5, "{r50}");
    }

    #[test]
    fn power_law_fit_recovers_its_law() {
        let pts: Vec<(f64, f64)> = [2.0, 3.0, 4.0, 6.0, 8.0].iter().map(|&a: &f64| (a, 1.6 * a.sqrt())).collect();
        let (c, p) = power_law_fit(&pts).unwrap();
        assert!((c - 1.6).abs() < 1e-9 && (p - 0.5).abs() < 1e-9);
    }
}
