//! The sandbox's window and event loop: input goes to the camera, the tools and the panel;
//! between events a tick collects and launches the simulation's batches and applies the tools'
//! edits; a frame is drawn when something visible changed (a batch landed, an edit, input, the
//! camera, the panel's figures), or every frame when asked: it extracts the surface when the
//! mass changed and draws it under the panel.
//!
//! - `window`: the window, its surface and device, and the simulation's device;
//! - `input`: window events, keys and the mouse, to the camera, the tools and the settings;
//! - `stepping`: the simulation's side of a tick: batches, the tools' edits, new settings, and
//!   the mass each brings to the host and to the view;
//! - `frame`: one frame (panel, surface, picture, present) and the refresh of the figures;
//! - `pacing`: when a frame is drawn and when the loop wakes.

mod frame;
mod input;
mod pacing;
mod stepping;
mod window;
mod worlds;

use std::time::Instant;

use loam_render::{OrbitCamera, Renderer};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::window::WindowId;

use self::input::Pointer;
use self::pacing::Pacing;
use self::stepping::HostMass;
use self::window::{Opened, Screen};
use super::autosave::{Autosave, Recovery};
use super::batches::Batches;
use super::capture::Recording;
use super::history::History;
use super::handoff::Handoff;
use super::stats::Stats;
use super::grip::Grip;
use super::tools::ToolState;
use super::view::GridView;
use super::{ui, Opening, Settings};
use crate::error::{AppError, AppResult};
use crate::scene::Scene;

/// The event loop's handler: the running sandbox once the window is open, or why it stopped.
pub struct App {
    /// The settings the window opens with.
    initial: Settings,
    /// Whether the simulation runs on the window's device instead of a device of its own.
    one_device: bool,
    /// The scene it opens, when not the default drop.
    scene: Option<Scene>,
    /// The world file it opens (its path and world), when given.
    world: Option<(std::path::PathBuf, loam_core::WorldFile)>,
    running: Option<Running>,
    error: Option<AppError>,
}

impl App {
    /// A sandbox that opens with `settings` on `scene` (the default drop without one); with
    /// `one_device`, the simulation shares the window's device (the mass is then copied on
    /// the GPU).
    pub fn new(settings: Settings, one_device: bool, scene: Option<Scene>, world: Option<(std::path::PathBuf, loam_core::WorldFile)>) -> Self {
        Self { initial: settings, one_device, scene, world, running: None, error: None }
    }

    /// How the event loop ended.
    pub fn finish(self) -> AppResult<()> {
        self.error.map_or(Ok(()), Err)
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match Running::new(event_loop, self.initial.clone(), self.one_device, self.scene.take(), self.world.take()) {
            Ok(r) => self.running = Some(r),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else { return };
        if let Err(e) = r.window_event(event_loop, event) {
            self.error = Some(e);
            event_loop.exit();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(r) = self.running.as_mut() else { return };
        if let Err(e) = r.tick(event_loop) {
            self.error = Some(e);
            event_loop.exit();
        }
    }
}

/// The scene's line in the panel: its name and grid.
fn scene_line(name: &str, size: [u32; 3]) -> String {
    format!("{name} ({}×{}×{})", size[0], size[1], size[2])
}

/// The open sandbox: what it draws with, what it simulates, and what the user set and holds.
struct Running {
    screen: Screen,
    egui: ui::EguiLayer,
    renderer: Renderer,
    /// The simulation, on a device of its own (the window's when a second one cannot be had).
    batches: Batches,
    view: GridView,
    /// How a batch's mass reaches the view: on the GPU when the two devices are one.
    handoff: Handoff,
    tools: ToolState,
    stats: Stats,
    settings: Settings,
    /// The settings the simulation and the view run with.
    applied: Settings,
    /// A reset was asked for and not applied yet.
    reset: bool,
    /// The scene a reset starts again from (dropped for the default drop when the grid size
    /// is changed in the panel).
    scene: Option<Scene>,
    /// The sources are to be cleared (between batches).
    clear_sources: bool,
    camera: OrbitCamera,
    pointer: Pointer,
    host: HostMass,
    pacing: Pacing,
    /// The Body tool's body (the world's last), while dragged or falling.
    grip: Option<Grip>,
    /// The worlds before the last edits, for undo and redo.
    history: History,
    /// The held button's edits are already kept for undo (one undo step per press).
    hold_kept: bool,
    /// The world file a reset goes back to (its name and world), once one was loaded.
    opened: Option<(String, loam_core::WorldFile)>,
    /// The path in the panel's world file field: what Ctrl+S saves to and Ctrl+O loads.
    world_path: String,
    /// The autosave, when its folder could be used.
    autosave: Option<Autosave>,
    /// An autosave a crashed sandbox left, offered until answered.
    recovery: Option<Recovery>,
    /// The world changed since the last autosave.
    changed: bool,
    /// F12 asked for a screenshot of the next frame.
    screenshot: bool,
    /// A recording in progress.
    recording: Option<Recording>,
    /// The steps between recorded frames (the panel's).
    record_every: u32,
    /// The help overlay is shown (H, F1).
    help: bool,
    /// The velocity and the awake bricks the cross-section shows, as of the last refresh.
    section_velocity: Option<Vec<[i32; 4]>>,
    section_awake: Option<Vec<u32>>,
    /// The velocity was read again since the speed volume was made.
    speed_changed: bool,
}

impl Running {
    fn new(event_loop: &ActiveEventLoop, settings: Settings, one_device: bool, scene: Option<Scene>, world: Option<(std::path::PathBuf, loam_core::WorldFile)>) -> AppResult<Self> {
        let Opened { screen, adapter_line, sim_device, sim_queue } = window::open(event_loop, one_device)?;
        let (device, queue) = (&screen.device, &screen.queue);
        let renderer = Renderer::new(device, screen.config.format).map_err(AppError::run)?;
        let egui = ui::EguiLayer::new(&screen.window, device, screen.config.format);
        let params = settings.params().map_err(AppError::run)?;
        let Opening { name, state, exchange, bodies } = Opening::of(scene.as_ref(), settings.grid);
        let handoff = Handoff::between(&sim_device, device);
        let mut batches = Batches::new(sim_device, sim_queue, &state, params, settings.max_steps)?;
        let sources = exchange.sources.len();
        batches.set_exchange(exchange)?;
        batches.set_bodies(&bodies)?;
        let mut view = GridView::new(device, queue, batches.world().texture_layout(), state.size(), &state.mass)?;
        view.set_rock(device, queue, state.solid());
        view.set_bodies(device, queue, &bodies);
        log::info!("sandbox on {adapter_line}; {}", handoff.describe());
        let mut stats = Stats::new(adapter_line, batches.timestamps(), state.total_mass());
        stats.overlay.sources = sources;
        stats.overlay.scene = name.map(|n| scene_line(&n, state.size()));
        let (autosave, recovery, note) = Autosave::start(super::autosave::folder());
        if let Some(note) = note {
            log::warn!("{note}");
            stats.overlay.message = Some(note);
        }
        let mut running = Self {
            screen,
            egui,
            renderer,
            batches,
            view,
            handoff,
            tools: ToolState::default(),
            stats,
            camera: OrbitCamera::framing(state.size()),
            applied: settings.clone(),
            settings,
            reset: false,
            scene,
            clear_sources: false,
            grip: None,
            pointer: Pointer::default(),
            host: HostMass::new(state.mass),
            pacing: Pacing::new(),
            history: History::default(),
            hold_kept: false,
            opened: None,
            world_path: super::DEFAULT_WORLD_FILE.to_string(),
            autosave,
            recovery,
            changed: false,
            screenshot: false,
            recording: None,
            record_every: super::capture::DEFAULT_RECORD_EVERY,
            help: false,
            section_velocity: None,
            section_awake: None,
            speed_changed: false,
        };
        if let Some((path, file)) = world {
            running.restore(&file)?;
            let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            running.stats.overlay.scene = Some(scene_line(&name, file.state.size()));
            running.world_path = path.display().to_string();
            running.opened = Some((name, file));
            running.scene = None;
        }
        Ok(running)
    }

    /// Between events: the simulation and the tools, the turntable, then a frame when
    /// something visible changed (or every time, when the panel asks for it), and when to wake.
    fn tick(&mut self, event_loop: &ActiveEventLoop) -> AppResult<()> {
        let now = Instant::now();
        let tick_s = self.pacing.tick(now);
        self.simulate(tick_s)?;
        self.autosave_tick(now)?;
        self.stats.overlay.asleep = self.batches.asleep();
        if self.settings.turntable {
            self.camera.orbit(pacing::TURNTABLE_RAD_PER_S * tick_s as f32, 0.0);
            self.pacing.redraw = true;
        }
        let record_due = self.recording.as_ref().is_some_and(|r| self.batches.idle() && self.batches.world().steps() == r.next_step);
        let wanted = self.settings.every_frame || self.stats.due() || record_due || self.screenshot;
        let costly = self.batches.busy() && self.stats.overlay.submit_to_idle_ms > pacing::COSTLY_DRAW_MS;
        if self.pacing.frame_due(now, wanted, costly) {
            self.screen.window.request_redraw();
        }
        // Ticks go on while steps are owed or a tool is held; otherwise the loop sleeps until
        // an event, egui's next repaint or the next refresh of the figures.
        let moving = self.batches.busy() || (!self.settings.paused && !self.batches.asleep()) || self.tools.is_held();
        let wake = self.pacing.wake_at(now, moving || self.settings.turntable, self.stats.next_due());
        event_loop.set_control_flow(ControlFlow::WaitUntil(wake));
        Ok(())
    }
}
