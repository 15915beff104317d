//! Sources and sinks: sand a world pours in and drains out every step, counted exactly.
//!
//! Each is a brush stroke ([`Stroke`], `loam.brush`) that the world applies at the end of every
//! step, after its stages: a source pours a fixed number of mass units a step, shared over its
//! open voxels, and never fills a voxel beyond capacity (a source buried in sand pours less;
//! what it pours is what is counted); a sink digs everything its box holds. Their counters
//! ([`Exchanged`]) keep `start + poured − drained = now` exact, step by step.

use crate::shape::Shape;
use crate::solid::Solid;
use crate::stroke::Stroke;
use crate::units::{speed_to_units, MASS_ONE};
use crate::{Error, Result, SimParams};

/// Where sand pours in.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// The region it pours into: any [`Shape`] (a scene uses a sphere or a box).
    pub region: Shape,
    /// Voxels of sand (capacities) per second.
    pub rate: f32,
    /// The velocity of the sand it pours, voxels per second: an empty voxel takes it, sand
    /// already there joins it mass-weighted.
    pub velocity: [f32; 3],
}

/// Where sand drains out: a box of voxels `min..=max` (inclusive, inside the grid).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sink {
    /// The box's first voxel.
    pub min: [u32; 3],
    /// Its last voxel (inclusive).
    pub max: [u32; 3],
}

/// Mass units the sources poured and the sinks drained since a world was made (or its
/// exchange last set).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Exchanged {
    /// Poured by the sources.
    pub poured: u64,
    /// Drained by the sinks.
    pub drained: u64,
}

/// Sources and sinks of a world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Exchange {
    /// Sources, applied in order.
    pub sources: Vec<Source>,
    /// Sinks, applied after the sources.
    pub sinks: Vec<Sink>,
}

impl Exchange {
    /// Whether there is nothing to pour or drain.
    pub fn is_empty(&self) -> bool {
        self.sources.is_empty() && self.sinks.is_empty()
    }

    /// The strokes one step applies in a `size` grid with `solid` rock under `params`: sources
    /// then sinks. Fails on a negative or non-finite rate or velocity, a source with no open
    /// voxel in the grid, or a sink outside the grid.
    pub fn strokes(&self, size: [u32; 3], solid: &Solid, params: &SimParams) -> Result<Vec<Stroke>> {
        let mut strokes = Vec::new();
        for (i, s) in self.sources.iter().enumerate() {
            strokes.push(source_stroke(size, solid, params.dt, s).map_err(|e| Error::OutOfRange(format!("source {}: {e}", i + 1)))?);
        }
        for (i, s) in self.sinks.iter().enumerate() {
            strokes.push(sink_stroke(size, s).map_err(|e| Error::OutOfRange(format!("sink {}: {e}", i + 1)))?);
        }
        Ok(strokes)
    }
}

/// Mass units a source pours in one step of `dt` seconds: rate × dt capacities, rounded.
pub fn units_per_step(rate: f32, dt: f32) -> u64 {
    (rate as f64 * dt as f64 * MASS_ONE as f64).round() as u64
}

fn source_stroke(size: [u32; 3], solid: &Solid, dt: f32, s: &Source) -> std::result::Result<Stroke, String> {
    if !(s.rate.is_finite() && s.rate >= 0.0) {
        return Err(format!("rate {} must be a finite number of voxels per second, at least 0", s.rate));
    }
    if s.velocity.iter().any(|c| !c.is_finite()) {
        return Err("velocity is not finite".into());
    }
    s.region.check().map_err(|e| e.to_string())?;
    let index = |p: [u32; 3]| (p[0] + size[0] * (p[1] + size[1] * p[2])) as usize;
    let inside: Vec<[u32; 3]> = (0..size[2])
        .flat_map(|z| (0..size[1]).flat_map(move |y| (0..size[0]).map(move |x| [x, y, z])))
        .filter(|&p| s.region.contains(p.map(|c| c as f32)) && !solid.contains(index(p)))
        .collect();
    if inside.is_empty() {
        return Err(format!("its {} holds no open voxel of the {size:?} grid", s.region.kind()));
    }
    let lo = [0, 1, 2].map(|a| inside.iter().map(|p| p[a]).min().unwrap_or(0));
    let hi = [0, 1, 2].map(|a| inside.iter().map(|p| p[a]).max().unwrap_or(0));
    let extent = [0, 1, 2].map(|a| hi[a] - lo[a] + 1);
    // The step's units shared over the open voxels: each the quotient, the first ones (x
    // fastest) one more, so the stroke asks for exactly units_per_step.
    let total = units_per_step(s.rate, dt);
    let n = inside.len() as u64;
    let (base, extra) = (total / n, total % n);
    if base >= MASS_ONE as u64 {
        return Err(format!("rate {} pours more than a voxel a step into each of its {n} voxels", s.rate));
    }
    let mut amounts = vec![0u32; (extent[0] * extent[1] * extent[2]) as usize];
    for (j, p) in inside.iter().enumerate() {
        let local = (p[0] - lo[0]) + extent[0] * ((p[1] - lo[1]) + extent[1] * (p[2] - lo[2]));
        amounts[local as usize] = (base + u64::from((j as u64) < extra)) as u32;
    }
    Ok(Stroke { pour: true, origin: lo, extent, amounts, velocity: s.velocity.map(speed_to_units) })
}

fn sink_stroke(size: [u32; 3], s: &Sink) -> std::result::Result<Stroke, String> {
    if (0..3).any(|a| s.min[a] > s.max[a] || s.max[a] >= size[a]) {
        return Err(format!("box {:?}..={:?} is not inside the {size:?} grid", s.min, s.max));
    }
    let extent = [0, 1, 2].map(|a| s.max[a] - s.min[a] + 1);
    let n = (extent[0] * extent[1] * extent[2]) as usize;
    Ok(Stroke { pour: false, origin: s.min, extent, amounts: vec![u32::MAX; n], velocity: [0; 3] })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_source_asks_for_its_rate_exactly_and_skips_rock() {
        let size = [8, 8, 8];
        let mut solid = Solid::empty(size);
        solid.set(3 + 8 * (3 + 8 * 3), true).unwrap();
        let params = SimParams::default();
        let source = Source { region: Shape::Sphere { centre: [3.0, 3.0, 3.0], radius: 1.5 }, rate: 10.0, velocity: [0.0, -2.0, 0.0] };
        let ex = Exchange { sources: vec![source.clone()], sinks: vec![Sink { min: [0, 0, 0], max: [7, 0, 7] }] };
        let strokes = ex.strokes(size, &solid, &params).unwrap();
        let asked: u64 = strokes[0].amounts.iter().map(|&a| a as u64).sum();
        assert_eq!(asked, units_per_step(10.0, params.dt));
        assert_eq!(strokes[0].outside_rock(&solid), strokes[0], "nothing asked of rock");
        assert!(!strokes[1].pour && strokes[1].amounts.len() == 64);
        let bad = |ex: Exchange| ex.strokes(size, &solid, &params).unwrap_err().to_string();
        assert!(bad(Exchange { sources: vec![Source { rate: -1.0, ..source.clone() }], sinks: vec![] }).contains("source 1: rate -1"));
        let outside = Source { region: Shape::Sphere { centre: [30.0, 3.0, 3.0], radius: 1.0 }, ..source };
        assert!(bad(Exchange { sources: vec![outside], sinks: vec![] }).contains("no open voxel"));
        assert!(bad(Exchange { sources: vec![], sinks: vec![Sink { min: [0, 0, 0], max: [8, 1, 1] }] }).contains("sink 1: box"));
    }
}
