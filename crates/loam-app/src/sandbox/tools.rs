//! The sandbox's tools on a host copy of the state: picking a point of the soil under the
//! cursor (a ray marched through a height field) and pouring or digging sand around it, with
//! the mass each edit adds or removes counted exactly.

use glam::Vec3;
use loam_core::units::MASS_ONE;
use loam_core::State;

/// The top of the soil per column: for each (x, z), the height of the upper face of the highest
/// voxel denser than `iso`, or -0.5 (the floor) when the column is empty.
#[derive(Clone, Debug)]
pub struct HeightField {
    size: [u32; 3],
    top: Vec<f32>,
}

impl HeightField {
    /// The height field of `state` at density `iso`.
    pub fn from_state(state: &State, iso: f32) -> Self {
        Self::from_mass(state.size(), &state.mass, iso)
    }

    /// The height field of a mass field (`MASS_ONE` per capacity, x fastest) at density `iso`.
    pub fn from_mass(size: [u32; 3], mass: &[u32], iso: f32) -> Self {
        let threshold = (iso.max(0.0) as f64 * MASS_ONE as f64) as u64;
        let at = |x: u32, y: u32, z: u32| mass[(x + size[0] * (y + size[1] * z)) as usize] as u64;
        let mut top = vec![-0.5f32; (size[0] * size[2]) as usize];
        for z in 0..size[2] {
            for x in 0..size[0] {
                for y in (0..size[1]).rev() {
                    if at(x, y, z) > threshold {
                        top[(x + size[0] * z) as usize] = y as f32 + 0.5;
                        break;
                    }
                }
            }
        }
        Self { size, top }
    }

    /// Height of the soil's top in column (x, z).
    pub fn top(&self, x: u32, z: u32) -> f32 {
        self.top[(x + self.size[0] * z) as usize]
    }

    /// The first point where the ray `origin + t * dir` (t >= 0) meets the soil or the floor of
    /// the domain, or `None` when it misses the domain.
    pub fn ray_hit(&self, origin: Vec3, dir: Vec3) -> Option<Vec3> {
        let lo = Vec3::splat(-0.5);
        let hi = Vec3::new(self.size[0] as f32, self.size[1] as f32, self.size[2] as f32) - 0.5;
        let (t0, t1) = ray_box(origin, dir, lo, hi)?;
        let step = 0.2;
        let mut t = t0.max(0.0);
        while t <= t1 + step {
            let p = origin + dir * t.min(t1);
            let x = (p.x + 0.5).floor().clamp(0.0, self.size[0] as f32 - 1.0) as u32;
            let z = (p.z + 0.5).floor().clamp(0.0, self.size[2] as f32 - 1.0) as u32;
            if p.y <= self.top(x, z) + 1e-4 {
                return Some(p);
            }
            t += step;
        }
        None
    }
}

/// Entry and exit parameters of a ray through an axis-aligned box.
fn ray_box(origin: Vec3, dir: Vec3, lo: Vec3, hi: Vec3) -> Option<(f32, f32)> {
    let inv = dir.recip();
    let a = (lo - origin) * inv;
    let b = (hi - origin) * inv;
    let t0 = a.min(b).max_element();
    let t1 = a.max(b).min_element();
    (t1 >= t0.max(0.0)).then_some((t0, t1))
}

/// Adds up to `amount` of capacity to each voxel within `radius` of `centre` (less towards
/// the rim), never filling a voxel beyond its capacity. New soil starts at rest. Returns the
/// mass added, in mass units.
pub fn pour(state: &mut State, centre: Vec3, radius: f32, amount: f32) -> u64 {
    let mut added = 0u64;
    each_voxel_in_sphere(state.size(), centre, radius, |p, w| {
        let i = state.index(p);
        let room = MASS_ONE.saturating_sub(state.mass[i]);
        let add = ((amount * w) as f64 * MASS_ONE as f64).round().min(room as f64) as u32;
        if add > 0 {
            if state.mass[i] == 0 {
                state.velocity[i] = [0; 4];
            }
            state.mass[i] += add;
            added += add as u64;
        }
    });
    added
}

/// Removes up to `amount` of capacity from each voxel within `radius` of `centre` (less
/// towards the rim). Returns the mass removed, in mass units.
pub fn dig(state: &mut State, centre: Vec3, radius: f32, amount: f32) -> u64 {
    let mut removed = 0u64;
    each_voxel_in_sphere(state.size(), centre, radius, |p, w| {
        let i = state.index(p);
        let take = (((amount * w) as f64 * MASS_ONE as f64).round() as u64).min(state.mass[i] as u64) as u32;
        if take > 0 {
            state.mass[i] -= take;
            if state.mass[i] == 0 {
                state.velocity[i] = [0; 4];
            }
            removed += take as u64;
        }
    });
    removed
}

/// Calls `f(voxel, weight)` for each voxel centre within `radius` of `centre`; the weight falls
/// from 1 at the centre to 0.25 at the rim.
fn each_voxel_in_sphere(size: [u32; 3], centre: Vec3, radius: f32, mut f: impl FnMut([u32; 3], f32)) {
    if !(radius.is_finite() && radius > 0.0 && centre.is_finite()) {
        return;
    }
    let lo = (centre - radius).floor().max(Vec3::ZERO);
    let hi = (centre + radius).ceil().min(Vec3::new(size[0] as f32 - 1.0, size[1] as f32 - 1.0, size[2] as f32 - 1.0));
    if lo.cmpgt(hi).any() {
        return;
    }
    for z in lo.z as u32..=hi.z as u32 {
        for y in lo.y as u32..=hi.y as u32 {
            for x in lo.x as u32..=hi.x as u32 {
                let d = Vec3::new(x as f32, y as f32, z as f32).distance(centre);
                if d <= radius {
                    f([x, y, z], 1.0 - 0.75 * d / radius);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor(size: [u32; 3], layers: u32) -> State {
        let mut s = State::new(size).unwrap();
        s.add_box([0.0, 0.0, 0.0], [size[0] as f32 - 1.0, layers as f32 - 1.0, size[2] as f32 - 1.0], 1.0).unwrap();
        s
    }

    #[test]
    fn a_ray_from_above_hits_the_top_of_the_soil() {
        let s = floor([16, 16, 16], 4);
        let h = HeightField::from_state(&s, 0.5);
        assert_eq!(h.top(3, 7), 3.5);
        let hit = h.ray_hit(Vec3::new(8.0, 40.0, 8.0), Vec3::NEG_Y).unwrap();
        assert!((hit.y - 3.5).abs() <= 0.21 && (hit.x - 8.0).abs() < 1e-4, "{hit}");
        // A slanted ray lands on the soil too, not under it.
        let hit = h.ray_hit(Vec3::new(-20.0, 30.0, 8.0), Vec3::new(1.0, -1.0, 0.0).normalize()).unwrap();
        assert!(hit.y <= 3.5 + 1e-4 && hit.y >= 3.0, "{hit}");
        // Missing the domain.
        assert!(h.ray_hit(Vec3::new(-20.0, 30.0, 8.0), Vec3::new(-1.0, 0.0, 0.0)).is_none());
        // An empty column: the floor.
        let empty = HeightField::from_state(&State::new([8, 8, 8]).unwrap(), 0.5);
        let hit = empty.ray_hit(Vec3::new(4.0, 20.0, 4.0), Vec3::NEG_Y).unwrap();
        assert!((hit.y + 0.5).abs() <= 0.21, "{hit}");
    }

    #[test]
    fn pour_and_dig_count_the_mass_they_move_exactly() {
        let mut s = floor([16, 16, 16], 4);
        let before = s.total_mass();
        let added = pour(&mut s, Vec3::new(8.0, 8.0, 8.0), 2.5, 0.5);
        assert!(added > 0);
        assert_eq!(s.total_mass(), before + added);
        assert!(s.mass.iter().all(|&m| m <= MASS_ONE), "pour never overfills");
        // Pouring into full soil adds nothing.
        assert_eq!(pour(&mut s, Vec3::new(8.0, 1.0, 8.0), 1.0, 1.0), 0);
        let removed = dig(&mut s, Vec3::new(8.0, 3.0, 8.0), 3.0, 1.0);
        assert!(removed > 0);
        assert_eq!(s.total_mass(), before + added - removed);
        // Digging where nothing is removes nothing; the brush clips to the grid.
        assert_eq!(dig(&mut State::new([4, 4, 4]).unwrap(), Vec3::new(2.0, 2.0, 2.0), 3.0, 1.0), 0);
        assert_eq!(pour(&mut s, Vec3::new(-50.0, 8.0, 8.0), 2.0, 1.0), 0);
    }
}

#[cfg(test)]
mod pick_tests {
    use super::*;
    use loam_render::OrbitCamera;

    #[test]
    fn the_cursor_over_the_floor_picks_the_floor_top() {
        let mut s = State::new([64, 64, 64]).unwrap();
        s.add_box([0.0, 0.0, 0.0], [63.0, 3.0, 63.0], 1.0).unwrap();
        let h = HeightField::from_state(&s, 0.5);
        let cam = OrbitCamera::framing([64, 64, 64]);
        // The pixel where a point of the floor's top projects, and back: the same point.
        let target = Vec3::new(40.0, 3.5, 20.0);
        let ndc = cam.view_proj(1280.0 / 800.0).project_point3(target);
        let (px, py) = ((ndc.x + 1.0) * 0.5 * 1280.0, (1.0 - ndc.y) * 0.5 * 800.0);
        let (o, d) = cam.ray(px, py, 1280.0, 800.0);
        let hit = h.ray_hit(o, d).unwrap();
        assert!(hit.distance(target) < 0.5, "{hit} vs {target}");
        assert!((hit.y - 3.5).abs() < 0.25, "{hit}");
    }
}
