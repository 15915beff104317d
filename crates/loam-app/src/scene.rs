//! Scenes: a grid, shapes of soil and simulation parameters, from a TOML file or by name.
//!
//! ```toml
//! name = "drop"
//! size = [48, 48, 48]          # X, Y, Z voxels; y is up
//! steps = 240                  # default step count for `simulate` / `render`
//! [params]                     # all optional; the same names, ranges and defaults as the flags of
//!                              # `loam simulate` (one definition: `params::ParamArgs`)
//! dt = 0.0166667               # seconds
//! gravity = 9.81               # voxels/s^2, along -y
//! k = 1                        # neighbourhood 1..=16
//! heuristic = "1"              # 1..4 (a string or a number), or a per-pass sequence "2,1,2,1"
//! passes = 4                   # 0..=64
//! wind = [0.0, 0.0, 0.0]       # voxels/s^2
//! [[shape]]                    # any number, added in order
//! kind = "sphere"              # sphere: centre, radius
//! centre = [24, 30, 24]
//! radius = 8
//! density = 1.0                # fraction of capacity
//! velocity = [0.0, 0.0, 0.0]   # optional, voxels/s, set where the shape adds soil
//! [[shape]]
//! kind = "box"                 # box: min, max (voxel centres, inclusive)
//! min = [0, 0, 0]
//! max = [47, 3, 47]
//! [[shape]]
//! kind = "height_field"        # height = base + amplitude * sin(x / wavelength) * cos(z / wavelength)
//! base = 6.0
//! amplitude = 5.0
//! wavelength = 10.0
//! [[shape]]
//! kind = "cylinder"            # upright: centre (of the bottom face), radius, height; wall > 0: a tube
//! material = "rock"            # "sand" (the default), "rock", or "empty" (clears rock and sand)
//! centre = [24, 0, 24]
//! radius = 10
//! height = 30
//! wall = 2
//! [[shape]]
//! kind = "plate"               # a box (min, max) with an upright round hole (hole_centre = [x, z], hole_radius)
//! [[shape]]
//! kind = "hopper"              # a funnel: centre, bottom_radius, top_radius, height, wall (0: the solid cone)
//! [[source]]                   # pours sand: kind "sphere" (centre, radius) or "box" (min, max)
//! kind = "sphere"
//! centre = [24, 44, 24]
//! radius = 2
//! rate = 20                    # voxels of sand per second
//! velocity = [0, -5, 0]        # optional, voxels/s
//! [[sink]]                     # drains what enters a box of voxels (min, max inclusive)
//! min = [0, 0, 0]
//! max = [47, 1, 47]
//! [[body]]                     # a kinematic body moving through the sand (at most 8)
//! kind = "box"                 # box: half_extents; sphere: radius; capsule: radius, half_height (axis y)
//! centre = [6, 8, 24]
//! half_extents = [1, 5, 12]
//! velocity = [8, 0, 0]         # optional, voxels/s, constant
//! angular_velocity = [0, 0, 0] # optional, rad/s about its centre, constant
//! rotation = [0, 0, 0, 1]      # optional, a quaternion [x, y, z, w]
//! ```
//!
//! Rock shapes pushes sand already there up its column; sand shapes fill only open voxels.

use std::path::Path;

use loam_core::{Body, BodyShape, Exchange, Shape, SimParams, Sink, Source, State};
use serde::Deserialize;

use crate::error::{AppError, AppResult};
use crate::params::ParamArgs;

/// The scenes built into the binary (also in `examples/scenes/`).
pub const BUILT_IN: [(&str, &str); 8] = [
    ("drop", include_str!("../../../examples/scenes/drop.toml")),
    ("column", include_str!("../../../examples/scenes/column.toml")),
    ("dunes", include_str!("../../../examples/scenes/dunes.toml")),
    ("blob", include_str!("../../../examples/scenes/blob.toml")),
    ("hourglass", include_str!("../../../examples/scenes/hourglass.toml")),
    ("silo", include_str!("../../../examples/scenes/silo.toml")),
    ("terrain", include_str!("../../../examples/scenes/terrain.toml")),
    ("blade", include_str!("../../../examples/scenes/blade.toml")),
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    size: [u32; 3],
    steps: Option<u32>,
    #[serde(default)]
    params: ParamArgs,
    #[serde(default)]
    shape: Vec<ShapeFile>,
    #[serde(default)]
    source: Vec<SourceFile>,
    #[serde(default)]
    sink: Vec<SinkFile>,
    #[serde(default)]
    body: Vec<BodyFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyFile {
    kind: String,
    centre: [f32; 3],
    half_extents: Option<[f32; 3]>,
    radius: Option<f32>,
    half_height: Option<f32>,
    velocity: Option<[f32; 3]>,
    angular_velocity: Option<[f32; 3]>,
    rotation: Option<[f32; 4]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceFile {
    kind: String,
    centre: Option<[f32; 3]>,
    radius: Option<f32>,
    min: Option<[f32; 3]>,
    max: Option<[f32; 3]>,
    rate: f32,
    velocity: Option<[f32; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SinkFile {
    min: [u32; 3],
    max: [u32; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeFile {
    kind: String,
    centre: Option<[f32; 3]>,
    radius: Option<f32>,
    min: Option<[f32; 3]>,
    max: Option<[f32; 3]>,
    base: Option<f32>,
    amplitude: Option<f32>,
    wavelength: Option<f32>,
    density: Option<f32>,
    velocity: Option<[f32; 3]>,
    material: Option<String>,
    height: Option<f32>,
    wall: Option<f32>,
    hole_centre: Option<[f32; 2]>,
    hole_radius: Option<f32>,
    bottom_radius: Option<f32>,
    top_radius: Option<f32>,
}

/// A scene ready to simulate.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Its name.
    pub name: String,
    /// Initial state.
    pub state: State,
    /// Parameters.
    pub params: SimParams,
    /// Sources and sinks.
    pub exchange: Exchange,
    /// Bodies moving through the sand.
    pub bodies: Vec<Body>,
    /// Default number of steps.
    pub steps: u32,
}

/// Loads a built-in scene by name, or a scene file by path.
pub fn load(name_or_path: &str) -> AppResult<Scene> {
    if let Some((_, text)) = BUILT_IN.iter().find(|(n, _)| *n == name_or_path) {
        return parse(name_or_path, text);
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = BUILT_IN.iter().map(|(n, _)| *n).collect();
        return Err(AppError::input(format!(
            "scene '{name_or_path}' is neither a built-in scene ({}) nor a file",
            names.join(", ")
        )));
    }
    let text = std::fs::read_to_string(path).map_err(|source| AppError::Read { path: path.into(), source })?;
    parse(&path.display().to_string(), &text)
}

/// Parses scene TOML (`origin` names it in errors).
pub fn parse(origin: &str, text: &str) -> AppResult<Scene> {
    let file: SceneFile = toml::from_str(text).map_err(|source| AppError::SceneSyntax { origin: origin.into(), source })?;
    let scene_err = |message: String| AppError::Scene { origin: origin.into(), message };
    let mut state = State::new(file.size).map_err(|e| AppError::core_at(origin, e))?;
    let mut params = SimParams::default();
    file.params.apply(&mut params).map_err(|e| AppError::core_at(origin, e))?;
    for (i, s) in file.shape.iter().enumerate() {
        add_shape(&mut state, s).map_err(|e| scene_err(format!("shape {}: {e}", i + 1)))?;
    }
    let mut exchange = Exchange::default();
    for (i, s) in file.source.iter().enumerate() {
        let region = match s.kind.as_str() {
            "sphere" => Shape::Sphere { centre: need(s.centre, "centre", "sphere source").map_err(&scene_err)?, radius: need(s.radius, "radius", "sphere source").map_err(&scene_err)? },
            "box" => Shape::Box { min: need(s.min, "min", "box source").map_err(&scene_err)?, max: need(s.max, "max", "box source").map_err(&scene_err)? },
            other => return Err(scene_err(format!("source {}: unknown kind '{other}' (sphere, box)", i + 1))),
        };
        exchange.sources.push(Source { region, rate: s.rate, velocity: s.velocity.unwrap_or([0.0; 3]) });
    }
    exchange.sinks = file.sink.iter().map(|s| Sink { min: s.min, max: s.max }).collect();
    // Checked against the grid and the rock now, so that a bad source fails as the scene loads.
    exchange.strokes(state.size(), state.solid(), &params).map_err(|e| scene_err(e.to_string()))?;
    let mut bodies = Vec::new();
    for (i, b) in file.body.iter().enumerate() {
        bodies.push(body_of(b).map_err(|e| scene_err(format!("body {}: {e}", i + 1)))?);
    }
    // Checked against the grid now, as the sources are.
    loam_core::cpu::CpuWorld::new(State::new(state.size()).map_err(|e| AppError::core_at(origin, e))?, params.clone())
        .and_then(|mut w| w.set_bodies(&bodies))
        .map_err(|e| scene_err(e.to_string()))?;
    Ok(Scene { name: file.name.unwrap_or_else(|| origin.to_string()), state, params, exchange, bodies, steps: file.steps.unwrap_or(240) })
}

fn body_of(b: &BodyFile) -> Result<Body, String> {
    let kind = b.kind.as_str();
    let what = format!("{kind} body");
    let shape = match kind {
        "box" => BodyShape::Box { half_extents: need(b.half_extents, "half_extents", &what)? },
        "sphere" => BodyShape::Sphere { radius: need(b.radius, "radius", &what)? },
        "capsule" => BodyShape::Capsule { radius: need(b.radius, "radius", &what)?, half_height: need(b.half_height, "half_height", &what)? },
        other => return Err(format!("unknown kind '{other}' (box, sphere, capsule)")),
    };
    Ok(Body {
        shape,
        centre: b.centre,
        rotation: b.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]),
        velocity: b.velocity.unwrap_or([0.0; 3]),
        angular_velocity: b.angular_velocity.unwrap_or([0.0; 3]),
    })
}

fn need<T: Copy>(v: Option<T>, what: &str, kind: &str) -> Result<T, String> {
    v.ok_or_else(|| format!("a {kind} needs '{what}'"))
}

/// The shape of a `[[shape]]` entry whose kind is one of `Shape`'s.
fn shape_of(s: &ShapeFile) -> Result<Option<Shape>, String> {
    let kind = s.kind.as_str();
    Ok(Some(match kind {
        "sphere" => Shape::Sphere { centre: need(s.centre, "centre", kind)?, radius: need(s.radius, "radius", kind)? },
        "box" => Shape::Box { min: need(s.min, "min", kind)?, max: need(s.max, "max", kind)? },
        "cylinder" => Shape::Cylinder {
            centre: need(s.centre, "centre", kind)?,
            radius: need(s.radius, "radius", kind)?,
            height: need(s.height, "height", kind)?,
            wall: s.wall.unwrap_or(0.0),
        },
        "plate" => Shape::Plate {
            min: need(s.min, "min", kind)?,
            max: need(s.max, "max", kind)?,
            hole_centre: need(s.hole_centre, "hole_centre", kind)?,
            hole_radius: need(s.hole_radius, "hole_radius", kind)?,
        },
        "hopper" => Shape::Hopper {
            centre: need(s.centre, "centre", kind)?,
            bottom_radius: need(s.bottom_radius, "bottom_radius", kind)?,
            top_radius: need(s.top_radius, "top_radius", kind)?,
            height: need(s.height, "height", kind)?,
            wall: s.wall.unwrap_or(0.0),
        },
        _ => return Ok(None),
    }))
}

fn add_shape(state: &mut State, s: &ShapeFile) -> Result<(), String> {
    let density = s.density.unwrap_or(1.0);
    let before = state.mass.clone();
    let material = s.material.as_deref().unwrap_or("sand");
    if material != "sand" {
        let shape = shape_of(s)?.ok_or_else(|| format!("a {} shape cannot be {material}: use sphere, box, cylinder, plate or hopper", s.kind))?;
        return match material {
            "rock" => state.add_rock(&shape).map_err(|e| e.to_string()),
            "empty" => {
                state.clear_rock(&shape).map_err(|e| e.to_string())?;
                let inside: Vec<usize> = (0..state.len()).filter(|&i| shape.contains(state.position(i).map(|c| c as f32))).collect();
                for i in inside {
                    state.mass[i] = 0;
                    state.velocity[i] = [0; 4];
                }
                Ok(())
            }
            other => Err(format!("unknown material '{other}' (sand, rock, empty)")),
        };
    }
    match s.kind.as_str() {
        "cylinder" | "plate" | "hopper" => {
            let shape = shape_of(s)?.expect("a kind of Shape");
            state.fill(&shape, density).map_err(|e| e.to_string())?;
        }
        "sphere" => {
            let c = need(s.centre, "centre", "sphere")?;
            let r = need(s.radius, "radius", "sphere")?;
            state.add_sphere(c, r, density).map_err(|e| e.to_string())?;
        }
        "box" => {
            let lo = need(s.min, "min", "box")?;
            let hi = need(s.max, "max", "box")?;
            state.add_box(lo, hi, density).map_err(|e| e.to_string())?;
        }
        "height_field" => {
            let base = need(s.base, "base", "height_field")?;
            let amp = s.amplitude.unwrap_or(0.0);
            let wl = s.wavelength.unwrap_or(1.0);
            if !(wl.is_finite() && wl > 0.0) {
                return Err(format!("wavelength {wl} must be positive"));
            }
            state.add_height_field(density, |x, z| base + amp * (x / wl).sin() * (z / wl).cos()).map_err(|e| e.to_string())?;
        }
        other => return Err(format!("unknown shape kind '{other}' (sphere, box, cylinder, plate, hopper, height_field)")),
    }
    if let Some(v) = s.velocity {
        if v.iter().any(|c| !c.is_finite()) {
            return Err("velocity is not finite".into());
        }
        let units = v.map(loam_core::units::speed_to_units);
        for ((m, old), vel) in state.mass.iter().zip(&before).zip(state.velocity.iter_mut()) {
            if m != old {
                *vel = [units[0], units[1], units[2], 0];
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_scenes_parse_and_hold_soil() {
        for (name, _) in BUILT_IN {
            let s = load(name).unwrap();
            assert!(s.state.total_mass() > 0, "{name}");
            s.params.validate().unwrap();
        }
    }

    #[test]
    fn bad_scenes_name_the_problem() {
        let e = parse("t", "size = [0, 4, 4]").unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let e = parse("t", "size = [4, 4, 4]\n[[shape]]\nkind = \"cone\"").unwrap_err().to_string();
        assert!(e.contains("unknown shape kind 'cone'"), "{e}");
        let e = parse("t", "size = [4, 4, 4]\n[params]\nk = 17").unwrap_err().to_string();
        assert!(e.contains("K = 17"), "{e}");
        let e = parse("t", "size = [4, 4, 4]\nbogus = 1").unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
        assert!(load("no-such-scene").is_err());
        let e = parse("t", "size = [100000, 100000, 100000]").unwrap_err();
        assert!(e.to_string().contains("exceeds Loam's largest dimension") && e.exit_code() == 2, "{e}");
        let e = parse("t", "size = [4, 4, 4]\n[params]\nheuristic = \"2,7\"").unwrap_err().to_string();
        assert!(e.contains("heuristic 7"), "{e}");
        let e = parse("t", "size = [8, 8, 8]\n[[body]]\nkind = \"box\"\ncentre = [4, 4, 4]").unwrap_err().to_string();
        assert!(e.contains("body 1: a box body needs 'half_extents'"), "{e}");
        let e = parse("t", "size = [8, 8, 8]\n[[body]]\nkind = \"sphere\"\ncentre = [4, 40, 4]\nradius = 2").unwrap_err().to_string();
        assert!(e.contains("body 1: a sphere body's centre") && e.contains("outside"), "{e}");
        let e = parse("t", "size = [8, 8, 8]\n[[body]]\nkind = \"cone\"\ncentre = [4, 4, 4]").unwrap_err().to_string();
        assert!(e.contains("unknown kind 'cone'"), "{e}");
    }
}
