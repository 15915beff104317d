//! Picking the point of the soil under the cursor: a ray marched through a height field of
//! the host copy of the mass and of the rock.

use glam::Vec3;
use loam_core::units::MASS_ONE;
use loam_core::Solid;
#[cfg(test)]
use loam_core::State;

/// The top of the soil per column: for each (x, z), the height of the upper face of the highest
/// voxel denser than `iso` or of rock, or -0.5 (the floor) when the column is empty.
#[derive(Clone, Debug)]
pub struct HeightField {
    size: [u32; 3],
    top: Vec<f32>,
}

impl HeightField {
    /// The height field of `state` at density `iso`.
    #[cfg(test)]
    pub fn from_state(state: &State, iso: f32) -> Self {
        Self::from_mass(state.size(), &state.mass, state.solid(), iso)
    }

    /// The height field of a mass field (`MASS_ONE` per capacity, x fastest) at density `iso`
    /// with `solid` rock.
    pub fn from_mass(size: [u32; 3], mass: &[u32], solid: &Solid, iso: f32) -> Self {
        let threshold = (iso.max(0.0) as f64 * MASS_ONE as f64) as u64;
        let rock = !solid.is_empty();
        let at = |x: u32, y: u32, z: u32| {
            let i = (x + size[0] * (y + size[1] * z)) as usize;
            if rock && solid.contains(i) {
                u64::MAX
            } else {
                mass[i] as u64
            }
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sandbox::tools::tests::floor;
    use loam_render::OrbitCamera;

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
        // Rock counts as the top of its column, sand on it above it.
        let mut rock = State::new([8, 8, 8]).unwrap();
        rock.add_rock(&loam_core::Shape::Box { min: [0.0; 3], max: [7.0, 2.0, 3.0] }).unwrap();
        rock.fill(&loam_core::Shape::Box { min: [0.0, 3.0, 0.0], max: [0.0, 3.0, 0.0] }, 1.0).unwrap();
        let h = HeightField::from_state(&rock, 0.5);
        assert_eq!((h.top(5, 1), h.top(0, 0), h.top(5, 6)), (2.5, 3.5, -0.5));
    }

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
