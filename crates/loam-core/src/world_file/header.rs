//! The world file's header as written: names and units spelled out, independent of the Rust
//! types' layout, and its conversion to and from a [`WorldFile`].

use serde::{Deserialize, Serialize};

use super::{WorldFile, MAX_COUNTED};
use crate::body::{Body, BodyShape};
use crate::exchange::{Exchange, Sink, Source, Exchanged};
use crate::shape::Shape;
use crate::{Error, Heuristic, Model, Reach, Result, SimParams, State};

/// The header as written: names and units spelled out, independent of the Rust types' layout.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Header {
    /// The Loam that wrote it (for people; the format version is what is checked).
    written_by: String,
    pub(super) size: [u32; 3],
    steps: u64,
    mass_units_per_voxel: u32,
    velocity_units_per_voxel_per_second: i32,
    /// The fields' total, checked on reading.
    pub(super) mass_units: u64,
    rock_voxels: u64,
    params: ParamsRecord,
    bodies: Vec<BodyRecord>,
    sources: Vec<SourceRecord>,
    sinks: Vec<SinkRecord>,
    poured_units: u64,
    drained_units: u64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamsRecord {
    dt: f32,
    gravity: f32,
    k: u32,
    heuristics: Vec<u32>,
    passes: u32,
    wind: [f32; 3],
    model: String,
    repose: f32,
    flow: bool,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyRecord {
    shape: BodyShapeRecord,
    centre: [f32; 3],
    rotation: [f32; 4],
    velocity: [f32; 3],
    angular_velocity: [f32; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum BodyShapeRecord {
    Box { half_extents: [f32; 3] },
    Sphere { radius: f32 },
    Capsule { radius: f32, half_height: f32 },
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum ShapeRecord {
    Sphere { centre: [f32; 3], radius: f32 },
    Box { min: [f32; 3], max: [f32; 3] },
    Cylinder { centre: [f32; 3], radius: f32, height: f32, wall: f32 },
    Plate { min: [f32; 3], max: [f32; 3], hole_centre: [f32; 2], hole_radius: f32 },
    Hopper { centre: [f32; 3], bottom_radius: f32, top_radius: f32, height: f32, wall: f32 },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceRecord {
    region: ShapeRecord,
    rate: f32,
    velocity: [f32; 3],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SinkRecord {
    min: [u32; 3],
    max: [u32; 3],
}

impl Header {
    /// Its sources and sinks, counted.
    pub(super) fn exchanges(&self) -> usize {
        self.sources.len() + self.sinks.len()
    }

    pub(super) fn of(w: &WorldFile) -> Self {
        let p = &w.params;
        Self {
            written_by: format!("loam-core {}", env!("CARGO_PKG_VERSION")),
            size: w.state.size(),
            steps: w.steps,
            mass_units_per_voxel: crate::units::MASS_ONE,
            velocity_units_per_voxel_per_second: crate::units::VEL_ONE,
            mass_units: w.state.total_mass(),
            rock_voxels: w.state.solid().count(),
            params: ParamsRecord {
                dt: p.dt,
                gravity: p.gravity,
                k: p.k.get(),
                heuristics: p.heuristics.iter().map(|h| h.number()).collect(),
                passes: p.passes,
                wind: p.wind,
                model: model_name(p.model).into(),
                repose: p.repose,
                flow: p.flow,
            },
            bodies: w.bodies.iter().map(BodyRecord::of).collect(),
            sources: w.exchange.sources.iter().map(|s| SourceRecord { region: ShapeRecord::of(&s.region), rate: s.rate, velocity: s.velocity }).collect(),
            sinks: w.exchange.sinks.iter().map(|s| SinkRecord { min: s.min, max: s.max }).collect(),
            poured_units: w.exchanged.poured,
            drained_units: w.exchanged.drained,
        }
    }

    pub(super) fn into_world(self, state: State) -> Result<WorldFile> {
        let bad = |m: String| Error::WorldFile(m);
        if self.mass_units_per_voxel != crate::units::MASS_ONE || self.velocity_units_per_voxel_per_second != crate::units::VEL_ONE {
            return Err(bad(format!(
                "its units ({} mass, {} velocity) are not this Loam's ({}, {})",
                self.mass_units_per_voxel,
                self.velocity_units_per_voxel_per_second,
                crate::units::MASS_ONE,
                crate::units::VEL_ONE
            )));
        }
        if state.solid().count() != self.rock_voxels {
            return Err(bad(format!("its fields hold {} rock voxels, but its header says {}", state.solid().count(), self.rock_voxels)));
        }
        if self.poured_units > MAX_COUNTED || self.drained_units > MAX_COUNTED {
            return Err(bad(format!("its poured and drained counts ({}, {}) are beyond {MAX_COUNTED}", self.poured_units, self.drained_units)));
        }
        let p = self.params;
        let model = match p.model.as_str() {
            "seed" => Model::Seed,
            "sand" => Model::Sand,
            other => return Err(bad(format!("model {other:?} is not \"seed\" or \"sand\""))),
        };
        let heuristics = p.heuristics.iter().map(|&h| Heuristic::from_number(h)).collect::<Result<Vec<_>>>()?;
        let params = SimParams { dt: p.dt, gravity: p.gravity, k: Reach::new(p.k)?, heuristics, passes: p.passes, wind: p.wind, model, repose: p.repose, flow: p.flow };
        Ok(WorldFile {
            state,
            params,
            steps: self.steps,
            bodies: self.bodies.into_iter().map(BodyRecord::into_body).collect(),
            exchange: Exchange {
                sources: self.sources.into_iter().map(|s| Source { region: s.region.into_shape(), rate: s.rate, velocity: s.velocity }).collect(),
                sinks: self.sinks.into_iter().map(|s| Sink { min: s.min, max: s.max }).collect(),
            },
            exchanged: Exchanged { poured: self.poured_units, drained: self.drained_units },
        })
    }
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Seed => "seed",
        Model::Sand => "sand",
    }
}

impl BodyRecord {
    fn of(b: &Body) -> Self {
        let shape = match b.shape {
            BodyShape::Box { half_extents } => BodyShapeRecord::Box { half_extents },
            BodyShape::Sphere { radius } => BodyShapeRecord::Sphere { radius },
            BodyShape::Capsule { radius, half_height } => BodyShapeRecord::Capsule { radius, half_height },
        };
        Self { shape, centre: b.centre, rotation: b.rotation, velocity: b.velocity, angular_velocity: b.angular_velocity }
    }

    fn into_body(self) -> Body {
        let shape = match self.shape {
            BodyShapeRecord::Box { half_extents } => BodyShape::Box { half_extents },
            BodyShapeRecord::Sphere { radius } => BodyShape::Sphere { radius },
            BodyShapeRecord::Capsule { radius, half_height } => BodyShape::Capsule { radius, half_height },
        };
        Body { shape, centre: self.centre, rotation: self.rotation, velocity: self.velocity, angular_velocity: self.angular_velocity }
    }
}

impl ShapeRecord {
    fn of(s: &Shape) -> Self {
        match *s {
            Shape::Sphere { centre, radius } => Self::Sphere { centre, radius },
            Shape::Box { min, max } => Self::Box { min, max },
            Shape::Cylinder { centre, radius, height, wall } => Self::Cylinder { centre, radius, height, wall },
            Shape::Plate { min, max, hole_centre, hole_radius } => Self::Plate { min, max, hole_centre, hole_radius },
            Shape::Hopper { centre, bottom_radius, top_radius, height, wall } => Self::Hopper { centre, bottom_radius, top_radius, height, wall },
        }
    }

    fn into_shape(self) -> Shape {
        match self {
            Self::Sphere { centre, radius } => Shape::Sphere { centre, radius },
            Self::Box { min, max } => Shape::Box { min, max },
            Self::Cylinder { centre, radius, height, wall } => Shape::Cylinder { centre, radius, height, wall },
            Self::Plate { min, max, hole_centre, hole_radius } => Shape::Plate { min, max, hole_centre, hole_radius },
            Self::Hopper { centre, bottom_radius, top_radius, height, wall } => Shape::Hopper { centre, bottom_radius, top_radius, height, wall },
        }
    }
}

