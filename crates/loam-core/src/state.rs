//! The simulation state on the host: grid size, mass and velocity per voxel, in fixed point.

pub(crate) use crate::memory::{filled, voxel_count};
use crate::memory::available_host_memory;
use crate::shape::Shape;
use crate::solid::Solid;
use crate::units::{density_to_mass, mass_to_density, speed_to_units, units_to_speed, MASS_ONE, MAX_INITIAL_DENSITY};
use crate::{Error, Result};

/// Largest grid dimension accepted at all; an adapter's own texture limits are checked when a
/// GPU world is made.
pub const MAX_GRID_DIMENSION: u32 = 16384;

/// A voxel grid's state. Fields are laid out x fastest, then y, then z: `index = x + X*(y + Y*z)`,
/// the order of a 3D texture's texels. y is up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct State {
    size: [u32; 3],
    /// Mass per voxel in units of 1/`MASS_ONE` capacity.
    pub mass: Vec<u32>,
    /// Velocity per voxel (x, y, z, unused) in units of 1/`VEL_ONE` voxel per second.
    pub velocity: Vec<[i32; 4]>,
    /// Which voxels are rock (none unless set): static, and never holding sand.
    solid: Solid,
}

/// Summary statistics of a state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Stats {
    /// Total mass in mass units (exact).
    pub mass_units: u64,
    /// Total mass in voxels (capacities).
    pub mass: f64,
    /// Voxels holding more than their capacity.
    pub overflowed_voxels: u64,
    /// Mass above capacity summed over all voxels, in voxels.
    pub overflow_mass: f64,
    /// Largest density.
    pub max_density: f32,
    /// Largest speed (Euclidean) of a non-empty voxel, in voxels per second.
    pub max_speed: f32,
    /// Non-empty voxels.
    pub occupied_voxels: u64,
}

impl State {
    /// An empty grid. Fails on a zero or oversized dimension.
    pub fn new(size: [u32; 3]) -> Result<Self> {
        check_size(size)?;
        let n = voxel_count(size);
        // Checked before allocating: on an overcommitting host a too-large allocation would not
        // fail but be killed later, while touching the pages.
        let bytes = n as u64 * Self::BYTES_PER_VOXEL;
        if let Some(available) = available_host_memory().filter(|&a| bytes > a) {
            return Err(Error::HostMemory { what: "the grid's state", bytes, available: Some(available) });
        }
        Ok(Self { size, mass: filled(n, 0, "the mass field")?, velocity: filled(n, [0; 4], "the velocity field")?, solid: Solid::empty(size) })
    }

    /// Host bytes per voxel of a state: mass (u32) and velocity (4 × i32).
    pub const BYTES_PER_VOXEL: u64 = (std::mem::size_of::<u32>() + std::mem::size_of::<[i32; 4]>()) as u64;

    /// A state from fields already in fixed point (x fastest), e.g. read back from the GPU:
    /// takes them as they are, without allocating a zeroed grid first.
    pub fn from_fields(size: [u32; 3], mass: Vec<u32>, velocity: Vec<[i32; 4]>) -> Result<Self> {
        check_size(size)?;
        let n = voxel_count(size);
        if mass.len() != n {
            return Err(Error::FieldLength { field: "mass", got: mass.len(), expected: n });
        }
        if velocity.len() != n {
            return Err(Error::FieldLength { field: "velocity", got: velocity.len(), expected: n });
        }
        Ok(Self { size, mass, velocity, solid: Solid::empty(size) })
    }

    /// A grid from densities (fractions of capacity), x fastest. Rejects NaN, infinities,
    /// negative values and values above [`MAX_INITIAL_DENSITY`].
    pub fn from_densities(size: [u32; 3], density: &[f32]) -> Result<Self> {
        let mut state = Self::new(size)?;
        if density.len() != state.mass.len() {
            return Err(Error::FieldLength { field: "density", got: density.len(), expected: state.mass.len() });
        }
        for (i, &d) in density.iter().enumerate() {
            let p = state.position(i);
            if !d.is_finite() {
                return Err(Error::NonFinite(format!("density at {p:?} ({d})")));
            }
            if d < 0.0 {
                return Err(Error::OutOfRange(format!("density at {p:?} is negative ({d})")));
            }
            if d > MAX_INITIAL_DENSITY {
                return Err(Error::OutOfRange(format!("density at {p:?} ({d}) exceeds {MAX_INITIAL_DENSITY}")));
            }
            state.mass[i] = density_to_mass(d);
        }
        Ok(state)
    }

    /// Sets velocities (voxels per second, x fastest) from `[vx, vy, vz]` per voxel.
    pub fn set_velocities(&mut self, velocity: &[[f32; 3]]) -> Result<()> {
        if velocity.len() != self.mass.len() {
            return Err(Error::FieldLength { field: "velocity", got: velocity.len(), expected: self.mass.len() });
        }
        for (i, v) in velocity.iter().enumerate() {
            if let Some(c) = v.iter().find(|c| !c.is_finite()) {
                return Err(Error::NonFinite(format!("velocity at {:?} ({c})", self.position(i))));
            }
        }
        for (dst, v) in self.velocity.iter_mut().zip(velocity) {
            *dst = [speed_to_units(v[0]), speed_to_units(v[1]), speed_to_units(v[2]), 0];
        }
        Ok(())
    }

    /// Grid size `[X, Y, Z]`.
    pub fn size(&self) -> [u32; 3] {
        self.size
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// Never true: a grid has at least one voxel.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Index of voxel `p`.
    pub fn index(&self, p: [u32; 3]) -> usize {
        p[0] as usize + self.size[0] as usize * (p[1] as usize + self.size[1] as usize * p[2] as usize)
    }

    /// Position of voxel `i`.
    pub fn position(&self, i: usize) -> [u32; 3] {
        let (x, y) = (self.size[0] as usize, self.size[1] as usize);
        [(i % x) as u32, ((i / x) % y) as u32, (i / (x * y)) as u32]
    }

    /// Densities, x fastest.
    pub fn densities(&self) -> Vec<f32> {
        self.mass.iter().map(|&m| mass_to_density(m)).collect()
    }

    /// Velocities in voxels per second, x fastest.
    pub fn velocities(&self) -> Vec<[f32; 3]> {
        self.velocity.iter().map(|v| [units_to_speed(v[0]), units_to_speed(v[1]), units_to_speed(v[2])]).collect()
    }

    /// Total mass in mass units.
    pub fn total_mass(&self) -> u64 {
        self.mass.iter().map(|&m| m as u64).sum()
    }

    /// Mass-weighted centre of the soil, in voxel coordinates (voxel centres at integers).
    pub fn centre_of_mass(&self) -> Option<[f64; 3]> {
        let total = self.total_mass();
        if total == 0 {
            return None;
        }
        let mut c = [0f64; 3];
        for (i, &m) in self.mass.iter().enumerate() {
            if m != 0 {
                let p = self.position(i);
                for a in 0..3 {
                    c[a] += m as f64 * p[a] as f64;
                }
            }
        }
        Some(c.map(|v| v / total as f64))
    }

    /// Summary statistics.
    pub fn stats(&self) -> Stats {
        let mut s = Stats {
            mass_units: 0,
            mass: 0.0,
            overflowed_voxels: 0,
            overflow_mass: 0.0,
            max_density: 0.0,
            max_speed: 0.0,
            occupied_voxels: 0,
        };
        let mut excess = 0u64;
        let mut max_mass = 0u32;
        let mut max_speed2 = 0f64;
        for (m, v) in self.mass.iter().zip(&self.velocity) {
            s.mass_units += *m as u64;
            max_mass = max_mass.max(*m);
            if *m > MASS_ONE {
                s.overflowed_voxels += 1;
                excess += (*m - MASS_ONE) as u64;
            }
            if *m != 0 {
                s.occupied_voxels += 1;
                let sp2: f64 = v[..3].iter().map(|&c| (units_to_speed(c) as f64).powi(2)).sum();
                max_speed2 = max_speed2.max(sp2);
            }
        }
        s.mass = s.mass_units as f64 / MASS_ONE as f64;
        s.overflow_mass = excess as f64 / MASS_ONE as f64;
        s.max_density = mass_to_density(max_mass);
        s.max_speed = max_speed2.sqrt() as f32;
        s
    }

    /// Adds `density` to every voxel whose centre lies inside the sphere.
    pub fn add_sphere(&mut self, centre: [f32; 3], radius: f32, density: f32) -> Result<()> {
        check_shape_value("sphere", &[centre[0], centre[1], centre[2], radius], density)?;
        self.add_where(density, |p| {
            let d2: f32 = (0..3).map(|a| (p[a] - centre[a]).powi(2)).sum();
            d2 <= radius * radius
        })
    }

    /// Adds `density` to every voxel whose centre lies in the box `min..=max` (voxel coordinates).
    pub fn add_box(&mut self, min: [f32; 3], max: [f32; 3], density: f32) -> Result<()> {
        check_shape_value("box", &[min[0], min[1], min[2], max[0], max[1], max[2]], density)?;
        self.add_where(density, |p| (0..3).all(|a| p[a] >= min[a] && p[a] <= max[a]))
    }

    /// Fills each column (x, z) from the floor up to `height(x, z)` voxels with `density`; the
    /// topmost voxel gets the fractional remainder, so the soil's surface follows the height.
    pub fn add_height_field(&mut self, density: f32, height: impl Fn(f32, f32) -> f32) -> Result<()> {
        check_shape_value("height field", &[], density)?;
        let [sx, sy, sz] = self.size;
        for z in 0..sz {
            for x in 0..sx {
                let h = height(x as f32, z as f32);
                if !h.is_finite() {
                    return Err(Error::NonFinite(format!("height at ({x}, {z})")));
                }
                let h = h.clamp(0.0, sy as f32);
                for y in 0..sy {
                    let fill = (h - y as f32).clamp(0.0, 1.0);
                    let i = self.index([x, y, z]);
                    if fill > 0.0 && !self.solid.contains(i) {
                        self.mass[i] = self.mass[i].saturating_add(density_to_mass(density * fill));
                    }
                }
            }
        }
        Ok(())
    }

    /// Adds `density` to every open voxel (not rock) whose centre lies inside `shape`.
    pub fn fill(&mut self, shape: &Shape, density: f32) -> Result<()> {
        shape.check()?;
        check_shape_value(shape.kind(), &[], density)?;
        self.add_where(density, |p| shape.contains(p))
    }

    /// Which voxels are rock.
    pub fn solid(&self) -> &Solid {
        &self.solid
    }

    /// Replaces the rock. Fails, changing nothing, on another grid size or where a voxel that
    /// would be rock holds sand (the message says how many).
    pub fn set_solid(&mut self, solid: Solid) -> Result<()> {
        if solid.size() != self.size {
            return Err(Error::SizeMismatch { got: solid.size(), expected: self.size });
        }
        let inside = self.mass.iter().enumerate().filter(|&(i, &m)| m != 0 && solid.contains(i)).count() as u64;
        if inside != 0 {
            return Err(Error::SandInRock { voxels: inside });
        }
        self.solid = solid;
        Ok(())
    }

    /// The rock of a state read back from a world, which never puts sand in it.
    pub(crate) fn set_solid_unchecked(&mut self, solid: Solid) {
        self.solid = solid;
    }

    /// Makes every voxel whose centre lies inside `shape` rock. Sand already there is pushed up
    /// its column to the first open voxel (down, where rock reaches the top), never deleted:
    /// the total mass is unchanged. Fails, changing nothing, where a column has no open voxel.
    pub fn add_rock(&mut self, shape: &Shape) -> Result<()> {
        shape.check()?;
        self.set_rock_where(|p| shape.contains(p))
    }

    /// [`State::add_rock`] for any predicate of a voxel's centre.
    pub fn set_rock_where(&mut self, inside: impl Fn([f32; 3]) -> bool) -> Result<()> {
        let mut solid = self.solid.clone();
        for i in 0..self.mass.len() {
            if inside(self.position(i).map(|c| c as f32)) {
                solid.set(i, true)?;
            }
        }
        let mut mass = self.mass.clone();
        let mut velocity = self.velocity.clone();
        push_out_of_rock(self.size, &solid, &mut mass, &mut velocity)?;
        self.solid = solid;
        self.mass = mass;
        self.velocity = velocity;
        Ok(())
    }

    /// Makes voxels open again (no longer rock) where `shape` holds their centre; their mass is 0.
    pub fn clear_rock(&mut self, shape: &Shape) -> Result<()> {
        shape.check()?;
        for i in 0..self.mass.len() {
            if shape.contains(self.position(i).map(|c| c as f32)) {
                self.solid.set(i, false)?;
            }
        }
        Ok(())
    }

    fn add_where(&mut self, density: f32, inside: impl Fn([f32; 3]) -> bool) -> Result<()> {
        let m = density_to_mass(density);
        for i in 0..self.mass.len() {
            let p = self.position(i).map(|c| c as f32);
            if inside(p) && !self.solid.contains(i) {
                self.mass[i] = self.mass[i].saturating_add(m);
            }
        }
        Ok(())
    }
}

/// Moves the sand of every rock voxel up its column to the first open voxel (else down to the
/// nearest one), adding to what is there: the overflow heuristics spread what ends above
/// capacity. Fails where a column holding sand in rock is rock from top to bottom.
pub(crate) fn push_out_of_rock(size: [u32; 3], solid: &Solid, mass: &mut [u32], velocity: &mut [[i32; 4]]) -> Result<()> {
    if solid.is_empty() {
        return Ok(());
    }
    let [sx, sy, _] = size.map(|d| d as usize);
    let index = |x: usize, y: usize, z: usize| x + sx * (y + sy * z);
    for i in 0..mass.len() {
        if mass[i] == 0 || !solid.contains(i) {
            continue;
        }
        let (x, y, z) = (i % sx, (i / sx) % sy, i / (sx * sy));
        let above = (y + 1..sy).map(|y| index(x, y, z)).find(|&j| !solid.contains(j));
        let Some(to) = above.or_else(|| (0..y).rev().map(|y| index(x, y, z)).find(|&j| !solid.contains(j))) else {
            return Err(Error::OutOfRange(format!("column ({x}, {z}) is rock from floor to top: its sand has nowhere to go")));
        };
        if mass[to] == 0 {
            velocity[to] = [0; 4];
        }
        mass[to] = mass[to].saturating_add(mass[i]);
        mass[i] = 0;
        velocity[i] = [0; 4];
    }
    Ok(())
}

fn check_shape_value(shape: &str, coords: &[f32], density: f32) -> Result<()> {
    if coords.iter().any(|c| !c.is_finite()) || !density.is_finite() {
        return Err(Error::NonFinite(format!("{shape} parameters")));
    }
    if !(0.0..=MAX_INITIAL_DENSITY).contains(&density) {
        return Err(Error::OutOfRange(format!("{shape} density {density} must be in 0..={MAX_INITIAL_DENSITY}")));
    }
    Ok(())
}

/// Checks a grid size for zero and for [`MAX_GRID_DIMENSION`].
pub fn check_size(size: [u32; 3]) -> Result<()> {
    if size.contains(&0) {
        return Err(Error::EmptyGrid { size });
    }
    if size.iter().any(|&d| d > MAX_GRID_DIMENSION) {
        return Err(Error::GridTooLarge { size, what: "Loam's largest dimension", limit: MAX_GRID_DIMENSION as u64 });
    }
    if size.iter().map(|&d| d as u64).product::<u64>() > 1 << 30 {
        return Err(Error::GridTooLarge { size, what: "Loam's voxel limit", limit: 1 << 30 });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_allocation_the_host_cannot_make_is_an_error_not_an_abort() {
        let e = filled(usize::MAX / 4, 0u64, "a field").unwrap_err();
        assert!(matches!(e, Error::HostMemory { what: "a field", .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("not enough host memory for a field") && msg.contains("MiB") && !msg.contains('\n'), "{msg}");
        let mut s = State::new([3, 4, 5]).unwrap();
        s.mass[7] = 3 * MASS_ONE;
        assert_eq!(State::from_fields([3, 4, 5], s.mass.clone(), s.velocity.clone()).unwrap(), s);
        let short = State::from_fields([3, 4, 5], vec![0; 59], s.velocity.clone()).unwrap_err();
        assert!(matches!(short, Error::FieldLength { field: "mass", got: 59, expected: 60 }), "{short}");
        assert_eq!(State::BYTES_PER_VOXEL, 20);
    }
}
