//! The sandbox's window and event loop: input goes to the camera, the tools and the panel;
//! between events a tick collects and launches the simulation's batches and applies the tools'
//! edits; a frame is drawn when something visible changed (a batch landed, an edit, input, the
//! camera, the panel's figures), or every frame when asked: it extracts the surface when the
//! mass changed and draws it under the panel.

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use loam_core::wgpu;
use loam_render::{Frame, OrbitCamera, Renderer};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::batches::{Batches, Landed};
use super::pick::HeightField;
use super::stats::Stats;
use super::tools::{Brush, ToolState};
use super::view::{GridView, ISO};
use super::{default_scene, ui, Settings, Tool};
use crate::error::{AppError, AppResult};

/// The event loop's handler: the running sandbox once the window is open, or why it stopped.
pub struct App {
    /// The settings the window opens with.
    initial: Settings,
    running: Option<Running>,
    error: Option<AppError>,
}

impl App {
    /// A sandbox that opens with `settings`.
    pub fn new(settings: Settings) -> Self {
        Self { initial: settings, running: None, error: None }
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
        match Running::new(event_loop, self.initial.clone()) {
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

/// The window's surface and device.
struct WindowGpu {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

/// The mouse: where it is, what it points at, which buttons are down.
#[derive(Default)]
struct Pointer {
    cursor: Option<(f32, f32)>,
    /// The soil point under the cursor.
    hover: Option<Vec3>,
    right_down: bool,
    last_drag: Option<(f32, f32)>,
}

struct Running {
    window: Arc<Window>,
    gpu: WindowGpu,
    egui: ui::EguiLayer,
    renderer: Renderer,
    /// The simulation, on a device of its own (the window's when a second one cannot be had).
    batches: Batches,
    view: GridView,
    tools: ToolState,
    stats: Stats,
    settings: Settings,
    applied: Settings,
    camera: OrbitCamera,
    pointer: Pointer,
    /// The latest mass on the host (a batch landed or an edit), for statistics and picking.
    mass: Vec<u32>,
    heights: Option<HeightField>,
    reset: bool,
    last_tick: Instant,
    /// Something visible changed since the last frame.
    redraw: bool,
    /// When egui asked to be drawn again (an animation, a tooltip), if it did.
    egui_repaint_at: Option<Instant>,
    /// When the last frame was drawn.
    last_frame: Instant,
}

/// How often the event loop wakes while the simulation runs or a tool is held, to collect and
/// launch batches (a tick only polls: it never waits for the GPU).
const TICK: Duration = Duration::from_millis(4);
/// The turntable's turn rate, radians per second (a turn in 30 s).
const TURNTABLE_RAD_PER_S: f32 = std::f32::consts::TAU / 30.0;
/// While steps run and a frame costs more than [`COSTLY_DRAW_MS`] to draw (a software
/// adapter: frames and steps share the CPU cores), frames are at least this far apart, so
/// that orbiting keeps 30 fps and the steps get the rest (lavapipe, orbiting the falling
/// ball: 42 fps drawn left it 5.6-7.6 steps/s).
const MIN_FRAME_INTERVAL_WHILE_STEPPING: Duration = Duration::from_millis(31);
/// See [`MIN_FRAME_INTERVAL_WHILE_STEPPING`]; a hardware GPU draws a frame in well under this.
const COSTLY_DRAW_MS: f64 = 8.0;

/// A window just opened: its device, the adapter's name, and the simulation's device.
struct Opened {
    window: Arc<Window>,
    gpu: WindowGpu,
    adapter_line: String,
    sim_device: wgpu::Device,
    sim_queue: wgpu::Queue,
}

/// Opens the window and its device, and a second device on the same adapter for the
/// simulation.
fn open_window(event_loop: &ActiveEventLoop) -> AppResult<Opened> {
    let attrs = Window::default_attributes().with_title("Loam sandbox").with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
    let window = Arc::new(event_loop.create_window(attrs).map_err(|e| AppError::run(format!("cannot open a window: {e}")))?);
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(window.clone())));
    let surface = instance.create_surface(window.clone()).map_err(|e| AppError::run(format!("cannot make a wgpu surface: {e}")))?;
    let adapter = pollster::block_on(loam_core::gpu::device::select_adapter(&instance, Some(&surface)))?;
    let (device, queue) = pollster::block_on(loam_core::gpu::device::request_device(&adapter))?;
    let size = window.inner_size();
    let mut config = surface
        .get_default_config(&adapter, size.width.max(1), size.height.max(1))
        .ok_or_else(|| AppError::run("the adapter cannot present to this window"))?;
    if let Some(f) = surface.get_capabilities(&adapter).formats.iter().find(|f| f.is_srgb()) {
        config.format = *f;
    }
    config.present_mode = wgpu::PresentMode::AutoVsync;
    surface.configure(&device, &config);
    let (sim_device, sim_queue) = match pollster::block_on(loam_core::gpu::device::request_device(&adapter)) {
        Ok(dq) => dq,
        Err(e) => {
            log::warn!("no second device for the simulation ({e}); sharing the window's");
            (device.clone(), queue.clone())
        }
    };
    let adapter_line = loam_core::adapter_line(&adapter.get_info());
    Ok(Opened { window, gpu: WindowGpu { surface, config, device, queue }, adapter_line, sim_device, sim_queue })
}

impl Running {
    fn new(event_loop: &ActiveEventLoop, settings: Settings) -> AppResult<Self> {
        let Opened { window, gpu, adapter_line, sim_device, sim_queue } = open_window(event_loop)?;
        let renderer = Renderer::new(&gpu.device, gpu.config.format).map_err(AppError::run)?;
        let egui = ui::EguiLayer::new(&window, &gpu.device, gpu.config.format);
        let params = settings.params().map_err(AppError::run)?;
        let state = default_scene(settings.grid);
        let batches = Batches::new(sim_device, sim_queue, &state, params, settings.max_steps)?;
        let layout = batches.world().texture_layout();
        let view = GridView::new(&gpu.device, &gpu.queue, layout, state.size(), &state.mass)?;
        log::info!("sandbox on {adapter_line}");
        let stats = Stats::new(adapter_line, batches.timestamps(), state.total_mass());
        Ok(Self {
            window,
            gpu,
            egui,
            renderer,
            batches,
            view,
            tools: ToolState::default(),
            stats,
            camera: OrbitCamera::framing(state.size()),
            applied: settings.clone(),
            settings,
            pointer: Pointer::default(),
            mass: state.mass,
            heights: None,
            reset: false,
            last_tick: Instant::now(),
            redraw: true,
            egui_repaint_at: None,
            last_frame: Instant::now(),
        })
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> AppResult<()> {
        let response = self.egui.on_window_event(&self.window, &event);
        // Input, a resize or exposure may change the picture; a frame itself does not.
        if !matches!(event, WindowEvent::RedrawRequested) {
            self.redraw = true;
        }
        let egui_keys = self.egui.ctx.egui_wants_keyboard_input();
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                self.gpu.config.width = size.width;
                self.gpu.config.height = size.height;
                self.gpu.surface.configure(&self.gpu.device, &self.gpu.config);
            }
            WindowEvent::KeyboardInput { event, .. }
                if !egui_keys && !response.consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                self.key(event_loop, &event.logical_key);
            }
            WindowEvent::MouseInput { state, button, .. } => self.mouse_button(state == ElementState::Pressed, button, response.consumed),
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x as f32, position.y as f32);
                let p = &mut self.pointer;
                let orbiting = p.right_down || (self.tools.is_held() && self.settings.tool == Tool::Orbit);
                if let (true, Some((lx, ly))) = (orbiting, p.last_drag) {
                    self.camera.orbit(-(x - lx) * 0.008, (y - ly) * 0.008);
                }
                p.cursor = Some((x, y));
                p.last_drag = Some((x, y));
            }
            WindowEvent::CursorLeft { .. } => (self.pointer.cursor, self.pointer.hover) = (None, None),
            WindowEvent::MouseWheel { delta, .. } if !self.egui.ctx.egui_wants_pointer_input() => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom(0.9f32.powf(lines));
            }
            WindowEvent::RedrawRequested => self.frame()?,
            _ => {}
        }
        Ok(())
    }

    /// A mouse button went down or up; a press egui takes is not the sandbox's.
    fn mouse_button(&mut self, down: bool, button: MouseButton, egui_consumed: bool) {
        if down && (egui_consumed || self.egui.ctx.egui_wants_pointer_input()) {
            return;
        }
        let p = &mut self.pointer;
        match button {
            MouseButton::Left => {
                if down {
                    self.tools.press(Instant::now());
                } else {
                    self.tools.release();
                }
            }
            MouseButton::Right | MouseButton::Middle => p.right_down = down,
            _ => {}
        }
        p.last_drag = p.cursor;
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) {
        let s = &mut self.settings;
        match key {
            Key::Named(NamedKey::Space) => s.paused = !s.paused,
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            Key::Character(c) => match c.to_lowercase().as_str() {
                "s" | "n" => {
                    s.paused = true;
                    self.batches.single_step();
                }
                "r" => self.reset = true,
                "c" => self.camera = OrbitCamera::framing(self.view.size()),
                "1" => s.tool = Tool::Orbit,
                "2" | "p" => s.tool = Tool::Pour,
                "3" | "d" => s.tool = Tool::Dig,
                "w" => s.wind_strength = if s.wind_strength > 0.0 { 0.0 } else { 12.0 },
                "t" => s.turntable = !s.turntable,
                _ => {}
            },
            _ => {}
        }
    }

    /// Between events: the simulation and the tools, the turntable, then a frame when
    /// something visible changed (or every time, when the panel asks for it), and when to wake.
    fn tick(&mut self, event_loop: &ActiveEventLoop) -> AppResult<()> {
        let now = Instant::now();
        let tick_s = (now - self.last_tick).as_secs_f64();
        self.last_tick = now;
        self.simulate(tick_s)?;
        self.stats.overlay.asleep = self.batches.asleep();
        if self.settings.turntable {
            self.camera.orbit(TURNTABLE_RAD_PER_S * tick_s as f32, 0.0);
            self.redraw = true;
        }
        let egui_due = self.egui_repaint_at.is_some_and(|t| t <= now);
        let wanted = self.redraw || egui_due || self.settings.every_frame || self.stats.due();
        let costly = self.batches.busy() && self.stats.overlay.submit_to_idle_ms > COSTLY_DRAW_MS;
        let too_soon = costly && now < self.last_frame + MIN_FRAME_INTERVAL_WHILE_STEPPING;
        if wanted && !too_soon {
            self.window.request_redraw();
        }
        // Ticks go on while steps are owed or a tool is held; otherwise the loop sleeps until
        // an event, egui's next repaint or the next refresh of the figures.
        let running = self.batches.busy() || (!self.settings.paused && !self.batches.asleep()) || self.tools.is_held();
        let wake = if running || self.settings.turntable {
            now + TICK
        } else {
            let refresh = self.stats.next_due();
            self.egui_repaint_at.map_or(refresh, |t| t.min(refresh))
        };
        event_loop.set_control_flow(ControlFlow::WaitUntil(wake.max(now + Duration::from_millis(1))));
        Ok(())
    }

    /// One frame: the panel and its settings, then the picture.
    fn frame(&mut self) -> AppResult<()> {
        self.redraw = false;
        self.last_frame = Instant::now();
        self.stats.frame();
        // The window's texture first: without one there is no frame (and no egui pass to run).
        let Some(frame_tex) = self.acquire() else { return Ok(()) };
        let panel = self.egui.run(&self.window, &mut self.settings, &self.stats.overlay, self.pointer.hover, self.batches.world().steps());
        let delay = panel.output.viewport_output.get(&egui::ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        self.egui_repaint_at = (delay < Duration::from_secs(3600)).then(|| Instant::now() + delay);
        self.act(panel.actions)?;
        self.aim(panel.output.pixels_per_point);
        self.draw(frame_tex, panel.output)
    }

    /// The window's next texture, or `None` (after reconfiguring when it was outdated).
    fn acquire(&mut self) -> Option<wgpu::SurfaceTexture> {
        match self.gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.gpu.surface.configure(&self.gpu.device, &self.gpu.config);
                None
            }
            _ => None,
        }
    }

    /// The panel's buttons, then its changed settings.
    fn act(&mut self, actions: ui::Actions) -> AppResult<()> {
        self.reset |= actions.reset;
        if actions.step {
            self.settings.paused = true;
            self.batches.single_step();
        }
        if actions.reset_camera {
            self.camera = OrbitCamera::framing(self.view.size());
        }
        self.apply_settings()
    }

    /// Applies changed settings: new parameters, or a new world for a reset or a new grid size.
    fn apply_settings(&mut self) -> AppResult<()> {
        if self.settings == self.applied && !self.reset {
            return Ok(());
        }
        let params = match self.settings.params() {
            Ok(p) => p,
            Err(e) => {
                self.stats.overlay.message = Some(e);
                return Ok(());
            }
        };
        self.stats.overlay.message = None;
        let new_grid = self.settings.grid != self.applied.grid;
        if new_grid || std::mem::take(&mut self.reset) {
            let state = default_scene(self.settings.grid);
            self.batches.restart(&state, params.clone())?;
            self.view.restart(&self.gpu.device, &self.gpu.queue, state.size(), &state.mass)?;
            self.stats.restart(state.total_mass());
            if new_grid {
                self.camera = OrbitCamera::framing(state.size());
            }
            (self.mass, self.heights) = (state.mass, None);
        }
        self.batches.set_params(params, self.settings.max_steps)?;
        self.applied = self.settings.clone();
        Ok(())
    }

    /// Centres the picture right of the panel and finds the soil point under the cursor.
    fn aim(&mut self, pixels_per_point: f32) {
        let (w, h) = (self.gpu.config.width as f32, self.gpu.config.height as f32);
        self.camera.shift = glam::Vec2::new((ui::PANEL_WIDTH * pixels_per_point / w).min(0.5), 0.0);
        self.pointer.hover = match (self.pointer.cursor, &self.heights) {
            (Some((x, y)), Some(hf)) => {
                let (o, d) = self.camera.ray(x, y, w, h);
                hf.ray_hit(o, d)
            }
            _ => None,
        };
    }

    /// Collects the batch in flight when it landed; between batches, applies the held tool's
    /// edit; then launches the steps the fixed step asks for.
    fn simulate(&mut self, frame_s: f64) -> AppResult<()> {
        if let Some(landed) = self.batches.collect()? {
            self.land(landed);
        }
        if self.batches.idle() {
            self.use_tool()?;
        }
        self.batches.schedule(frame_s, self.settings.paused, self.settings.max_steps);
        self.batches.launch_due();
        Ok(())
    }

    /// A batch landed: its mass goes to the view and the statistics.
    fn land(&mut self, landed: Landed) {
        self.stats.batch(&landed, self.batches.step_wall_ms());
        self.redraw |= self.view.update(&self.gpu.queue, &self.mass, &landed.mass);
        self.mass = landed.mass;
    }

    /// The held tool's edit, when one is owed: a brush stroke on the GPU (nothing is read
    /// back), applied alike to the host's copy of the mass, which counts the mass it moved.
    fn use_tool(&mut self) -> AppResult<()> {
        let s = &self.settings;
        let brush = Brush { tool: s.tool, radius: s.brush_radius, strength: s.brush_amount };
        let hit = if self.egui.ctx.egui_wants_pointer_input() { None } else { self.pointer.hover };
        let Some(edit) = self.tools.tick(Instant::now(), brush, hit, self.view.size()[1]) else { return Ok(()) };
        let Some(stroke) = edit.stroke(self.view.size()) else { return Ok(()) };
        self.batches.brush(&stroke)?;
        let old = self.mass.clone();
        let moved = loam_core::cpu::brush::brush_fields(&stroke, self.view.size(), &mut self.mass, None);
        self.stats.edit(super::tools::Moved { poured: moved.poured, dug: moved.dug });
        self.view.update(&self.gpu.queue, &old, &self.mass);
        self.heights = Some(HeightField::from_mass(self.view.size(), &self.mass, ISO));
        self.redraw = true;
        Ok(())
    }

    /// Extracts the surface when the mass changed, draws it and the panel, presents; on the
    /// timed frame, times the stages and refreshes the statistics.
    fn draw(&mut self, frame_tex: wgpu::SurfaceTexture, output: egui::FullOutput) -> AppResult<()> {
        let timed = self.stats.due();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (w, h) = (self.gpu.config.width, self.gpu.config.height);
        let view = frame_tex.texture.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.frame") });
        if let Some(t) = self.view.extract(device, queue, &mut encoder, timed)? {
            (self.stats.overlay.surface_wall_ms, self.stats.overlay.surface_ms) = (t.wall_ms, t.gpu_ms);
        }
        let mut frame = Frame::new(self.view.size(), self.camera);
        frame.bounding_box = true;
        self.renderer.render(device, queue, &mut encoder, &view, [w, h], &frame, Some(self.view.mesh())).map_err(AppError::run)?;
        let extra = self.egui.paint(device, queue, &mut encoder, &view, [w, h], output);
        let submitted = Instant::now();
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        self.window.pre_present_notify();
        queue.present(frame_tex);
        if timed {
            self.refresh(submitted)?;
        }
        Ok(())
    }

    /// Twice a second: timings, mass and overflow, the height field for picking, and whether
    /// the surface outgrew its buffers.
    fn refresh(&mut self, submitted: Instant) -> AppResult<()> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
        self.stats.overlay.submit_to_idle_ms = submitted.elapsed().as_secs_f64() * 1e3;
        let triangles = self.view.check_capacity(device, queue)?;
        let host = Instant::now();
        self.heights = Some(HeightField::from_mass(self.view.size(), &self.mass, ISO));
        self.stats.refresh(&self.mass, self.batches.world().steps(), triangles, host);
        Ok(())
    }
}
