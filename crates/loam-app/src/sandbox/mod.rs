//! The desktop sandbox (`loam` with no arguments): a window showing a simulation running on a
//! fixed step, its surface extracted by GPU marching cubes every time the state changes and
//! drawn by `loam-render`, with an egui panel of switches and an overlay of timings and mass.
//!
//! - `app`: the window, its event loop and the frame, which only orchestrates the rest;
//! - `batches`: the simulation's batches of steps on a device of their own;
//! - `view`: the window device's copy of the mass and the surface extracted from it;
//! - `handoff`: how a batch's mass reaches the view (on the GPU when the devices are one);
//! - `tools`: pouring and digging, rock and sources, and the held button's edits over time;
//! - `pick`: the soil point under the cursor;
//! - `stats`: the overlay's figures; `ui`: the egui panel.
//!
//! Controls are listed in `docs/sandbox.md`.

mod app;
mod autosave;
mod batches;
mod capture;
mod history;
mod section;
#[cfg(test)]
mod gpu_tests;
mod handoff;
mod pick;
mod stats;
mod grip;
mod tools;
mod ui;
mod view;
#[cfg(target_arch = "wasm32")]
pub mod web;

use loam_core::{Exchange, Heuristic, SimParams, State};
#[cfg(not(target_arch = "wasm32"))]
use winit::event_loop::EventLoop;

#[cfg(not(target_arch = "wasm32"))]
use crate::error::{AppError, AppResult};

/// Grid sizes offered in the panel (cubes).
pub const GRID_SIZES: [u32; 4] = [32, 48, 64, 96];
/// The grid the sandbox opens with.
pub const DEFAULT_GRID: u32 = 64;
/// Most simulation steps in one batch.
pub const MAX_STEPS_PER_BATCH: u32 = 8;
/// The world file Ctrl+S saves to and Ctrl+O loads until another is named (current folder).
pub const DEFAULT_WORLD_FILE: &str = "world.loam";

/// `loam sandbox`'s options (the panel's switches they set can be changed there later).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SandboxArgs {
    /// The camera turns about the grid on its own (a turn in 30 s).
    #[arg(long)]
    pub turntable: bool,
    /// Draw a frame every time the loop wakes, not only when something visible changed.
    #[arg(long)]
    pub every_frame: bool,
    /// Run the simulation on the window's device rather than a second one (its mass is then
    /// copied on the GPU instead of through the host).
    #[arg(long)]
    pub one_device: bool,
    /// Open a scene (a built-in name such as `terrain`, `hourglass`, `silo`, or a TOML file)
    /// instead of the default drop: its grid, rock, sources, sinks and parameters.
    #[arg(long, conflicts_with = "world")]
    pub scene: Option<String>,
    /// Open paused (Space runs).
    #[arg(long)]
    pub paused: bool,
    /// A world file (.loam, saved by the sandbox or `loam simulate --out-world`) to open.
    pub world: Option<std::path::PathBuf>,
}

/// Opens the sandbox window and runs until it is closed. Without a display it returns an error
/// pointing to `loam render`.
#[cfg(not(target_arch = "wasm32"))]
pub fn run(args: SandboxArgs) -> AppResult<()> {
    let no_display = || AppError::run("no display to open the sandbox window on (DISPLAY / WAYLAND_DISPLAY unset or unusable); for headless frames use `loam render --scene drop --out frame.png`");
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(no_display());
    }
    let event_loop = EventLoop::new().map_err(|e| AppError::run(format!("{}: {e}", no_display())))?;
    let mut settings = Settings { turntable: args.turntable, every_frame: args.every_frame, paused: args.paused, ..Settings::default() };
    // Loaded before the window opens, so that a bad scene fails at once.
    let scene = args.scene.as_deref().map(crate::scene::load).transpose()?;
    if let Some(s) = &scene {
        settings.take_params(&s.params);
    }
    let world = args.world.map(|p| loam_core::WorldFile::read(&p).map(|w| (p, w))).transpose()?;
    if let Some((_, w)) = &world {
        settings.take_params(&w.params);
    }
    let mut app = app::App::new(settings, args.one_device, scene, world);
    event_loop.run_app(&mut app).map_err(|e| AppError::run(format!("event loop: {e}")))?;
    app.finish()
}

/// The tool under the left mouse button.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Tool {
    /// Left drag orbits the camera.
    Orbit,
    /// Left button pours sand above the soil under the cursor.
    Pour,
    /// Left button digs the soil under the cursor away.
    Dig,
    /// Left button makes a ball of rock at the soil under the cursor (the sand there is pushed
    /// up, never deleted); with Shift held, it clears rock instead.
    Rock,
    /// A click places a source of sand ([`SOURCE_RADIUS`], [`SOURCE_RATE`]) above the soil
    /// under the cursor.
    Source,
    /// Left drag pulls a ball body (a box with Shift held) through the sand under the cursor;
    /// let go, it drops and comes to rest pressed into the sand.
    Body,
}

/// Radius of a source the Source tool places, voxels.
pub const SOURCE_RADIUS: f32 = 2.0;
/// What a source the Source tool places pours, voxels per second.
pub const SOURCE_RATE: f32 = 20.0;

/// Everything the panel can change.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Grid edge (cube).
    pub grid: u32,
    /// Neighbourhood K.
    pub k: u32,
    /// Overflow heuristic sequence text ("1", "2,1,2,1").
    pub heuristic: String,
    /// Overflow passes per step.
    pub passes: u32,
    /// Wind direction in the xz plane, degrees from +x towards +z.
    pub wind_dir_deg: f32,
    /// Wind strength, voxels/s².
    pub wind_strength: f32,
    /// Paused.
    pub paused: bool,
    /// The left-button tool.
    pub tool: Tool,
    /// Brush radius, voxels.
    pub brush_radius: f32,
    /// Brush strength: capacity added or removed per edit at the brush centre.
    pub brush_amount: f32,
    /// The brush (and the rock tool's ball) is a cube of half side `brush_radius`.
    pub brush_cube: bool,
    /// Most steps per batch.
    pub max_steps: u32,
    /// The camera turns about the grid on its own.
    pub turntable: bool,
    /// A frame is drawn every time the loop wakes, not only when something visible changed.
    pub every_frame: bool,
    /// The rules (seed or sand).
    pub model: loam_core::Model,
    /// The sand model's angle of repose, degrees.
    pub repose: f32,
    /// Flow with inertia in the sand model ([`SimParams::flow`]).
    pub flow: bool,
    /// The parameters the panel does not set (dt, gravity): the scene's, or the defaults.
    pub base: SimParams,
    /// The cross-section's axis (or off).
    pub section: section::SectionAxis,
    /// Where its plane lies along the axis, 0 (the lowest layer) to 1 (the highest).
    pub section_at: f32,
    /// What its plane shows.
    pub section_shows: section::SectionShows,
    /// The sand's surface is coloured by speed rather than altitude.
    pub colour_by_speed: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            grid: DEFAULT_GRID,
            k: 1,
            heuristic: "1".into(),
            passes: 4,
            wind_dir_deg: 0.0,
            wind_strength: 0.0,
            paused: false,
            tool: Tool::Orbit,
            brush_radius: 3.0,
            brush_amount: 0.5,
            brush_cube: false,
            max_steps: 2,
            turntable: false,
            every_frame: false,
            model: loam_core::Model::Sand,
            repose: loam_core::params::DEFAULT_REPOSE,
            flow: false,
            base: SimParams::default(),
            section: section::SectionAxis::Off,
            section_at: 0.5,
            section_shows: section::SectionShows::Density,
            colour_by_speed: false,
        }
    }
}

impl Settings {
    /// The simulation parameters these settings ask for.
    pub fn params(&self) -> Result<SimParams, String> {
        let heuristics = Heuristic::parse_sequence(&self.heuristic).map_err(|e| e.to_string())?;
        // The wind the panel shows for the base parameters is theirs, to the bit (and with
        // their vertical part, which the panel does not set).
        let (s, c) = self.wind_dir_deg.to_radians().sin_cos();
        let b = self.base.wind;
        let base_wind = (b[0] * b[0] + b[2] * b[2]).sqrt() == self.wind_strength && b[2].atan2(b[0]).to_degrees() == self.wind_dir_deg;
        let wind = if base_wind { b } else { [self.wind_strength * c, b[1], self.wind_strength * s] };
        let p = SimParams {
            k: loam_core::Reach::new(self.k).map_err(|e| e.to_string())?,
            heuristics,
            passes: self.passes,
            wind,
            model: self.model,
            repose: self.repose,
            flow: self.flow && self.model == loam_core::Model::Sand,
            ..self.base.clone()
        };
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }
}

impl Settings {
    /// Takes a scene's parameters: the panel's switches where it has them, the rest as `base`.
    pub fn take_params(&mut self, p: &SimParams) {
        self.k = p.k.get();
        self.heuristic = p.heuristics.iter().map(|h| h.number().to_string()).collect::<Vec<_>>().join(",");
        self.passes = p.passes;
        self.wind_strength = (p.wind[0] * p.wind[0] + p.wind[2] * p.wind[2]).sqrt();
        self.wind_dir_deg = p.wind[2].atan2(p.wind[0]).to_degrees();
        self.model = p.model;
        self.repose = p.repose;
        self.flow = p.flow;
        self.base = p.clone();
    }
}

/// What a world starts from: a scene's state and sources and sinks, or the default drop.
#[derive(Clone, Debug)]
pub struct Opening {
    /// The scene's name, or `None` for the default drop.
    pub name: Option<String>,
    /// The state.
    pub state: State,
    /// Its sources and sinks.
    pub exchange: Exchange,
    /// Its bodies.
    pub bodies: Vec<loam_core::Body>,
}

impl Opening {
    /// `scene`'s opening, or the default drop in a cube of `grid`.
    pub fn of(scene: Option<&crate::scene::Scene>, grid: u32) -> Self {
        match scene {
            Some(s) => Self { name: Some(s.name.clone()), state: s.state.clone(), exchange: s.exchange.clone(), bodies: s.bodies.clone() },
            None => Self { name: None, state: default_scene(grid), exchange: Exchange::default(), bodies: Vec::new() },
        }
    }
}

/// The sandbox's opening scene for a cube of `n`: a floor of sand four voxels deep and a ball
/// of sand above it, about to drop.
pub fn default_scene(n: u32) -> State {
    let mut s = State::new([n, n, n]).expect("grid sizes offered are valid");
    let f = n as f32;
    s.add_box([0.0, 0.0, 0.0], [f - 1.0, 3.0, f - 1.0], 1.0).expect("box in range");
    s.add_sphere([f * 0.5 - 0.5, f * 0.45, f * 0.5 - 0.5], f / 7.0, 1.0).expect("sphere in range");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_map_to_valid_parameters_or_name_the_problem() {
        let mut s = Settings::default();
        let p = s.params().unwrap();
        assert_eq!((p.k.get(), p.passes, p.wind), (1, 4, [0.0, 0.0, 0.0]));
        s.wind_dir_deg = 90.0;
        s.wind_strength = 10.0;
        s.heuristic = "2,1".into();
        let p = s.params().unwrap();
        assert!(p.wind[0].abs() < 1e-5 && (p.wind[2] - 10.0).abs() < 1e-5);
        assert_eq!(p.heuristics, vec![Heuristic::Spread, Heuristic::PushUp]);
        s.heuristic = "7".into();
        assert!(s.params().unwrap_err().contains('7'));
    }

    #[test]
    fn a_scenes_parameters_come_back_from_the_settings_that_take_them() {
        for name in ["terrain", "hourglass", "silo"] {
            let scene = crate::scene::load(name).unwrap();
            let mut s = Settings::default();
            s.take_params(&scene.params);
            let p = s.params().unwrap();
            assert_eq!((p.k, &p.heuristics, p.passes, p.model, p.repose, p.dt, p.gravity), (scene.params.k, &scene.params.heuristics, scene.params.passes, scene.params.model, scene.params.repose, scene.params.dt, scene.params.gravity), "{name}");
            assert!((0..3).all(|a| (p.wind[a] - scene.params.wind[a]).abs() < 1e-4), "{name}");
        }
    }

    #[test]
    fn a_loaded_worlds_wind_survives_the_panel_to_the_bit_until_it_is_changed() {
        let mut s = Settings::default();
        let loaded = SimParams { wind: [1.3, 0.7, -2.1], ..SimParams::default() };
        s.take_params(&loaded);
        s.paused = true;
        assert_eq!(s.params().unwrap().wind, loaded.wind, "vertical part and all");
        s.wind_strength += 1.0;
        let w = s.params().unwrap().wind;
        assert_eq!(w[1], 0.7, "the panel sets the horizontal wind only");
        assert!((w[0].hypot(w[2]) - s.wind_strength).abs() < 1e-5);
    }

    #[test]
    fn the_default_scene_has_a_floor_and_a_ball_above_it() {
        let s = default_scene(32);
        let full = loam_core::units::MASS_ONE;
        assert_eq!(s.mass[s.index([5, 2, 5])], full);
        assert_eq!(s.mass[s.index([5, 10, 5])], 0);
        assert_eq!(s.mass[s.index([15, 14, 15])], full);
        assert!(s.total_mass() > 32 * 32 * 4 * full as u64);
    }
}
