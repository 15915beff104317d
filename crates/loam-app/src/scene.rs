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
//! ```

use std::path::Path;

use loam_core::{SimParams, State};
use serde::Deserialize;

use crate::error::{AppError, AppResult};
use crate::params::ParamArgs;

/// The scenes built into the binary (also in `examples/scenes/`).
pub const BUILT_IN: [(&str, &str); 4] = [
    ("drop", include_str!("../../../examples/scenes/drop.toml")),
    ("column", include_str!("../../../examples/scenes/column.toml")),
    ("dunes", include_str!("../../../examples/scenes/dunes.toml")),
    ("blob", include_str!("../../../examples/scenes/blob.toml")),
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
    Ok(Scene { name: file.name.unwrap_or_else(|| origin.to_string()), state, params, steps: file.steps.unwrap_or(240) })
}

fn need<T: Copy>(v: Option<T>, what: &str, kind: &str) -> Result<T, String> {
    v.ok_or_else(|| format!("a {kind} needs '{what}'"))
}

fn add_shape(state: &mut State, s: &ShapeFile) -> Result<(), String> {
    let density = s.density.unwrap_or(1.0);
    let before = state.mass.clone();
    match s.kind.as_str() {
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
        other => return Err(format!("unknown shape kind '{other}' (sphere, box, height_field)")),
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
    }
}
