//! Brush strokes: pouring or digging in a sphere or a cube of the grid, on the GPU
//! ([`crate::World::encode_brush`], `loam.brush`) or on the CPU ([`crate::cpu::brush`]), with the
//! same bits. The host turns a sphere or cube into the mass
//! units each voxel of its box is to gain or lose; the kernel applies them against the state,
//! so nothing is read back, and wakes the bricks it changed.

use crate::units::MASS_ONE;
use crate::{Error, Result};

/// Mass a stroke moved, in mass units.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Moved {
    /// Added by pouring.
    pub poured: u64,
    /// Removed by digging.
    pub dug: u64,
}

/// A brush stroke: mass units to add (pour) or take (dig) per voxel of a box.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// True to pour, false to dig.
    pub pour: bool,
    /// First voxel of the box.
    pub origin: [u32; 3],
    /// Voxels of the box per axis.
    pub extent: [u32; 3],
    /// Mass units per voxel of the box, x fastest: at most the amount asked, less towards the rim.
    pub amounts: Vec<u32>,
    /// The velocity (velocity units) of the sand poured: 0 for a brush, a source's own
    /// ([`crate::exchange::Source`]). An empty voxel takes it; sand already there joins it
    /// mass-weighted (momentum is kept).
    pub velocity: [i32; 3],
}

/// Largest brush radius, voxels.
pub const MAX_BRUSH_RADIUS: f32 = 64.0;
/// Largest amount of one stroke, in capacities at its centre.
pub const MAX_BRUSH_AMOUNT: f32 = 64.0;

impl Stroke {
    /// A stroke of `amount` capacity at `centre` (voxel units), falling to a quarter of it at
    /// `radius`, clipped to a grid of `size`. `None` when the sphere misses the grid.
    pub fn sphere(size: [u32; 3], centre: [f32; 3], radius: f32, amount: f32, pour: bool) -> Result<Option<Self>> {
        Self::shaped(size, centre, radius, amount, pour, |d| (d[0].powi(2) + d[1].powi(2) + d[2].powi(2)).sqrt())
    }

    /// [`Stroke::sphere`] in a cube of half side `radius` (its distance the largest of the
    /// three offsets, so the amount falls off towards the cube's faces).
    pub fn cube(size: [u32; 3], centre: [f32; 3], radius: f32, amount: f32, pour: bool) -> Result<Option<Self>> {
        Self::shaped(size, centre, radius, amount, pour, |d| d[0].abs().max(d[1].abs()).max(d[2].abs()))
    }

    /// A stroke whose weight at offset `d` from the centre is 1 − 0.75 · distance(d) / radius
    /// within the radius.
    fn shaped(size: [u32; 3], centre: [f32; 3], radius: f32, amount: f32, pour: bool, distance: fn([f32; 3]) -> f32) -> Result<Option<Self>> {
        if !(radius.is_finite() && radius > 0.0 && radius <= MAX_BRUSH_RADIUS) {
            return Err(Error::OutOfRange(format!("brush radius {radius} must be above 0 and at most {MAX_BRUSH_RADIUS}")));
        }
        if !(amount.is_finite() && (0.0..=MAX_BRUSH_AMOUNT).contains(&amount)) || centre.iter().any(|c| !c.is_finite()) {
            return Err(Error::OutOfRange(format!("brush amount {amount} must be within 0..={MAX_BRUSH_AMOUNT} at a finite centre")));
        }
        let lo = [0, 1, 2].map(|a| (centre[a] - radius).floor().max(0.0));
        let hi = [0, 1, 2].map(|a| (centre[a] + radius).ceil().min(size[a] as f32 - 1.0));
        if (0..3).any(|a| lo[a] > hi[a]) {
            return Ok(None);
        }
        let origin = lo.map(|v| v as u32);
        let extent = [0, 1, 2].map(|a| hi[a] as u32 - origin[a] + 1);
        let mut amounts = Vec::with_capacity((extent[0] * extent[1] * extent[2]) as usize);
        for z in 0..extent[2] {
            for y in 0..extent[1] {
                for x in 0..extent[0] {
                    let p = [origin[0] + x, origin[1] + y, origin[2] + z].map(|v| v as f32);
                    let d = distance([p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]]);
                    let w = if d <= radius { 1.0 - 0.75 * d / radius } else { 0.0 };
                    amounts.push(((amount * w) as f64 * MASS_ONE as f64).round() as u32);
                }
            }
        }
        Ok(Some(Self { pour, origin, extent, amounts, velocity: [0; 3] }))
    }

    /// The stroke with nothing for the voxels that are rock: sand is never poured into rock, and
    /// rock holds none to dig. A world applies it to every stroke it is given.
    pub fn outside_rock(&self, solid: &crate::Solid) -> Stroke {
        let mut stroke = self.clone();
        if solid.is_empty() {
            return stroke;
        }
        let [sx, sy, _] = solid.size().map(|d| d as usize);
        let e = self.extent.map(|d| d as usize);
        for (j, amount) in stroke.amounts.iter_mut().enumerate() {
            let (x, y, z) = (j % e[0], (j / e[0]) % e[1], j / (e[0] * e[1]));
            let p = [self.origin[0] as usize + x, self.origin[1] as usize + y, self.origin[2] as usize + z];
            if p[0] < sx && p[1] < sy && solid.contains(p[0] + sx * (p[1] + sy * p[2])) {
                *amount = 0;
            }
        }
        stroke
    }

    /// The stroke's uniforms (`BrushUniforms` in `shaders/brush.wgsl`).
    pub fn uniforms(&self) -> BrushUniforms {
        let v = self.velocity;
        BrushUniforms { origin: self.origin, pour: self.pour as u32, extent: self.extent, _pad: 0, velocity: [v[0], v[1], v[2], 0] }
    }
}

/// `BrushUniforms` of `shaders/brush.wgsl`.
#[repr(C)]
#[derive(Copy, Clone, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BrushUniforms {
    /// First voxel of the box.
    pub origin: [u32; 3],
    /// 1 to pour, 0 to dig.
    pub pour: u32,
    /// Voxels per axis.
    pub extent: [u32; 3],
    /// Padding to the WGSL struct size.
    pub _pad: u32,
    /// The velocity of the sand poured (x, y, z, 0): an empty voxel takes it, sand already there
    /// joins it mass-weighted.
    pub velocity: [i32; 4],
}
