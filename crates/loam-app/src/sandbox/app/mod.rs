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

use web_time::Instant;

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
    /// In a browser: the device being requested for the canvas (a page cannot wait for it).
    #[cfg(target_arch = "wasm32")]
    connecting: Option<std::rc::Rc<std::cell::RefCell<Option<AppResult<Opened>>>>>,
}

impl App {
    /// A sandbox that opens with `settings` on `scene` (the default drop without one); with
    /// `one_device`, the simulation shares the window's device (the mass is then copied on
    /// the GPU).
    pub fn new(settings: Settings, one_device: bool, scene: Option<Scene>, world: Option<(std::path::PathBuf, loam_core::WorldFile)>) -> Self {
        Self {
            initial: settings,
            one_device,
            scene,
            world,
            running: None,
            error: None,
            #[cfg(target_arch = "wasm32")]
            connecting: None,
        }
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
        #[cfg(not(target_arch = "wasm32"))]
        {
            let opened = window::open(event_loop, self.one_device);
            self.start(event_loop, opened);
        }
        #[cfg(target_arch = "wasm32")]
        if self.connecting.is_none() {
            let slot = std::rc::Rc::new(std::cell::RefCell::new(None));
            match window::create_canvas(event_loop) {
                Ok(canvas) => {
                    let (filled, one_device) = (slot.clone(), self.one_device);
                    wasm_bindgen_futures::spawn_local(async move {
                        let opened = window::connect(canvas.clone(), one_device).await;
                        *filled.borrow_mut() = Some(opened);
                        canvas.request_redraw();
                    });
                    self.connecting = Some(slot);
                }
                Err(e) => self.start(event_loop, Err(e)),
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        #[cfg(target_arch = "wasm32")]
        self.connected(event_loop);
        let Some(r) = self.running.as_mut() else { return };
        if let Some(e) = r.window_event(event_loop, event).err().and_then(|e| r.fatal(e)) {
            self.stop(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        #[cfg(target_arch = "wasm32")]
        self.connected(event_loop);
        let Some(r) = self.running.as_mut() else { return };
        if let Some(e) = r.tick(event_loop).err().and_then(|e| r.fatal(e)) {
            self.stop(event_loop, e);
        }
    }
}

impl App {
    /// The sandbox starts on the window just `opened` (or stops, saying why).
    fn start(&mut self, event_loop: &ActiveEventLoop, opened: AppResult<Opened>) {
        match opened.and_then(|o| Running::new(o, self.initial.clone(), self.scene.take(), self.world.take())) {
            Ok(r) => self.running = Some(r),
            Err(e) => self.stop(event_loop, e),
        }
    }

    /// The sandbox stops on `e` (`finish` returns it; a page shows it in `#status`).
    fn stop(&mut self, event_loop: &ActiveEventLoop, e: AppError) {
        // Natively `loam` prints it as it exits; a page has no exit.
        #[cfg(target_arch = "wasm32")]
        {
            log::error!("{}", e.one_line());
            super::web::set_status(&format!("error: {}", e.one_line()));
        }
        self.error = Some(e);
        event_loop.exit();
    }

    /// In a browser: starts once the canvas's device has come.
    #[cfg(target_arch = "wasm32")]
    fn connected(&mut self, event_loop: &ActiveEventLoop) {
        let ready = self.connecting.as_ref().and_then(|slot| slot.borrow_mut().take());
        if let Some(opened) = ready {
            self.connecting = None;
            self.start(event_loop, opened);
            if let Some(r) = &self.running {
                r.screen.window.request_redraw();
            }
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
    /// Actions on the whole world (save, load, undo, redo) asked for and not done yet: in a
    /// page they wait for the world to be read back.
    owed: worlds::OwedActions,
    /// The tool's edit that waits for the world to be read back (in a page), done first.
    owed_edit: Option<super::tools::Action>,
}

impl Running {
    fn new(opened: Opened, settings: Settings, scene: Option<Scene>, world: Option<(std::path::PathBuf, loam_core::WorldFile)>) -> AppResult<Self> {
        let Opened { screen, adapter_line, sim_device, sim_queue } = opened;
        let (device, queue) = (&screen.device, &screen.queue);
        let renderer = Renderer::new(device, screen.view_format()).map_err(AppError::run)?;
        let egui = ui::EguiLayer::new(&screen.window, device, screen.view_format());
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
            owed: Default::default(),
            owed_edit: None,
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

    /// `e`, if it ends the sandbox. In a browser what would wait for the GPU says so in the
    /// overlay, and the sandbox goes on.
    fn fatal(&mut self, e: AppError) -> Option<AppError> {
        let waits = matches!(&e, AppError::Core(loam_core::Error::WouldBlock(_)) | AppError::CoreAt { source: loam_core::Error::WouldBlock(_), .. });
        if cfg!(target_arch = "wasm32") && waits {
            self.stats.overlay.message = Some(format!("not in the browser yet: {}", e.one_line()));
            self.pacing.redraw = true;
            return None;
        }
        Some(e)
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
        let moving = self.batches.busy() || (!self.settings.paused && !self.batches.asleep()) || self.tools.is_held() || self.waiting();
        let wake = self.pacing.wake_at(now, moving || self.settings.turntable, self.stats.next_due());
        event_loop.set_control_flow(ControlFlow::WaitUntil(wake));
        Ok(())
    }
}
