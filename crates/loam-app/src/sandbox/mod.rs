//! The desktop sandbox (`loam` with no arguments): a window showing a simulation running on a
//! fixed step, its surface extracted by GPU marching cubes every time the state changes and
//! drawn by `loam-render`, with an egui panel of switches and an overlay of timings and mass.
//!
//! Controls are listed in `docs/sandbox.md`.

mod tools;
mod ui;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use loam_core::surface::{Surface, SurfacePipelines};
use loam_core::wgpu;
use loam_core::units::MASS_ONE;
use loam_core::{FixedStep, GpuTimer, Heuristic, SimParams, SimPipelines, State, World};
use loam_render::{Frame, MeshBuffers, OrbitCamera, Renderer};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::error::{AppError, AppResult};
pub use tools::HeightField;

/// Grid sizes offered in the panel (cubes).
pub const GRID_SIZES: [u32; 4] = [32, 48, 64, 96];
/// The grid the sandbox opens with.
pub const DEFAULT_GRID: u32 = 64;
/// How often the state and timings are read back for the overlay, seconds.
const READBACK_PERIOD: f64 = 0.5;
/// How often a held pour/dig tool edits the state, seconds.
const TOOL_PERIOD: f64 = 0.1;
/// Most simulation steps in one frame.
const MAX_STEPS_PER_FRAME: u32 = 8;
/// A batch of steps slower than this is followed by as long without steps.
const SLOW_BATCH: Duration = Duration::from_millis(40);
/// Iso value of the drawn surface.
const ISO: f32 = 0.5;

/// Opens the sandbox window and runs until it is closed. Without a display it returns an error
/// pointing to `loam render`.
pub fn run() -> AppResult<()> {
    let no_display = || AppError::run("no display to open the sandbox window on (DISPLAY / WAYLAND_DISPLAY unset or unusable); for headless frames use `loam render --scene drop --out frame.png`");
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(no_display());
    }
    let event_loop = EventLoop::new().map_err(|e| AppError::run(format!("{}: {e}", no_display())))?;
    let mut app = App { running: None, error: None };
    event_loop.run_app(&mut app).map_err(|e| AppError::run(format!("event loop: {e}")))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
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
}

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
    /// Most steps per frame.
    pub max_steps: u32,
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
            max_steps: 2,
        }
    }
}

impl Settings {
    /// The simulation parameters these settings ask for.
    pub fn params(&self) -> Result<SimParams, String> {
        let heuristics = Heuristic::parse_sequence(&self.heuristic).map_err(|e| e.to_string())?;
        let (s, c) = self.wind_dir_deg.to_radians().sin_cos();
        let p = SimParams {
            k: loam_core::Reach::new(self.k).map_err(|e| e.to_string())?,
            heuristics,
            passes: self.passes,
            wind: [self.wind_strength * c, 0.0, self.wind_strength * s],
            ..SimParams::default()
        };
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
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

/// Live figures for the overlay.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// Frames per second (over the last readback period).
    pub fps: f64,
    /// Mean frame time, ms.
    pub frame_ms: f64,
    /// Simulation steps per second of wall time.
    pub steps_per_s: f64,
    /// GPU time per pass of the last timed frame, ms, by label.
    pub passes_ms: Vec<(&'static str, f64)>,
    /// GPU time of one step (sum of its passes), ms.
    pub step_ms: f64,
    /// GPU time of one surface extraction, ms (0: not timed; the timer lives on the simulation's device).
    pub surface_ms: f64,
    /// Wall time of drawing the last timed frame (3D + egui), submit to GPU idle, ms.
    pub submit_to_idle_ms: f64,
    /// Wall time of one step on the last timed frame (submit to idle), ms.
    pub step_wall_ms: f64,
    /// Wall time of one surface extraction on the last timed frame, ms.
    pub surface_wall_ms: f64,
    /// Host time of the last readback (state copy, statistics, height field), ms.
    pub readback_ms: f64,
    /// Total mass, voxels.
    pub mass: f64,
    /// Total mass, units.
    pub mass_units: u64,
    /// Mass expected from the start and the tools' edits, units.
    pub expected_units: i128,
    /// Voxels above capacity.
    pub overflowed: u64,
    /// Triangles drawn.
    pub triangles: u32,
    /// Steps run.
    pub steps: u64,
    /// The adapter.
    pub adapter: String,
    /// Whether GPU timestamps are available.
    pub timestamps: bool,
    /// A message for the user (bad setting).
    pub message: Option<String>,
}

struct App {
    running: Option<Running>,
    error: Option<AppError>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match Running::new(event_loop) {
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

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}

/// A world (on the simulation's device) and what the window's device draws of it: a copy of
/// its mass texture, refreshed after each batch of steps, and the surface extracted from it.
struct Sim {
    world: World,
    surface: Surface,
    /// The window device's copy of the world's mass (R32Uint, the world's texture layout).
    mass: wgpu::Texture,
    mass_view: wgpu::TextureView,
    /// On the simulation's device: where each batch of steps copies the mass to.
    readback: wgpu::Buffer,
    padded_row: u32,
    /// The mass of the latest batch, for statistics and picking.
    last_mass: Vec<u32>,
    start_units: u64,
    /// Net mass the tools added (poured minus dug), units.
    tool_units: i128,
    poured_units: u64,
    dug_units: u64,
}

struct Running {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The simulation's own device (the window's when a second one cannot be had): its steps
    /// run beside the frames instead of in front of them on one queue.
    sim_device: wgpu::Device,
    sim_queue: wgpu::Queue,
    in_flight: Option<InFlight>,
    pending_steps: u32,
    /// No batch is launched before this: after a batch slower than `SLOW_BATCH`, as long again
    /// is left to the frames (on a software adapter the two share the same CPU cores).
    next_launch: Instant,
    pipelines: Arc<SimPipelines>,
    surface_pipelines: SurfacePipelines,
    renderer: Renderer,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    timer: Option<GpuTimer>,
    sim: Sim,
    settings: Settings,
    applied: Settings,
    camera: OrbitCamera,
    fixed: FixedStep,
    /// The surface needs extracting (state changed).
    dirty: bool,
    single_step: bool,
    reset: bool,
    heights: Option<HeightField>,
    cursor: Option<(f32, f32)>,
    hover: Option<Vec3>,
    left_down: bool,
    right_down: bool,
    last_drag: Option<(f32, f32)>,
    last_frame: Instant,
    last_tool: Instant,
    last_readback: Instant,
    last_step: Instant,
    frames_since_readback: u32,
    steps_since_readback: u64,
    overlay: Overlay,
}

impl Running {
    fn new(event_loop: &ActiveEventLoop) -> AppResult<Self> {
        let attrs = Window::default_attributes()
            .with_title("Loam sandbox")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0));
        let window = Arc::new(event_loop.create_window(attrs).map_err(|e| AppError::run(format!("cannot open a window: {e}")))?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(window.clone())));
        let surface = instance.create_surface(window.clone()).map_err(|e| AppError::run(format!("cannot make a wgpu surface: {e}")))?;
        let adapter = pollster::block_on(loam_core::gpu::device::select_adapter(&instance, Some(&surface)))?;
        let (device, queue) = pollster::block_on(loam_core::gpu::device::request_device(&adapter))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| AppError::run("the adapter cannot present to this window"))?;
        let caps = surface.get_capabilities(&adapter);
        if let Some(f) = caps.formats.iter().find(|f| f.is_srgb()) {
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
        let pipelines = Arc::new(SimPipelines::new(&sim_device));
        let surface_pipelines = SurfacePipelines::new(&device, pipelines.layout());
        let renderer = Renderer::new(&device, config.format).map_err(AppError::run)?;
        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &*window,
            Some(window.scale_factor() as f32),
            None,
            Some(device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(&device, config.format, egui_wgpu::RendererOptions::default());
        let settings = Settings::default();
        let params = settings.params().map_err(AppError::run)?;
        let sim = make_sim(&device, &queue, &sim_device, &sim_queue, &pipelines, settings.grid, params.clone())?;
        let timer = GpuTimer::new(&sim_device, &sim_queue, 4 + MAX_STEPS_PER_FRAME * (2 + ui::MAX_PASSES));
        let overlay = Overlay {
            adapter: loam_core::adapter_line(&adapter.get_info()),
            timestamps: timer.is_some(),
            ..Default::default()
        };
        log::info!("sandbox on {}", overlay.adapter);
        let now = Instant::now();
        Ok(Self {
            camera: OrbitCamera::framing([settings.grid; 3]),
            fixed: FixedStep::new(params.dt as f64, settings.max_steps),
            applied: settings.clone(),
            settings,
            window,
            surface,
            config,
            device,
            queue,
            sim_device,
            sim_queue,
            in_flight: None,
            pending_steps: 0,
            next_launch: now,
            pipelines,
            surface_pipelines,
            renderer,
            egui_ctx,
            egui_state,
            egui_renderer,
            timer,
            sim,
            dirty: true,
            single_step: false,
            reset: false,
            heights: None,
            cursor: None,
            hover: None,
            left_down: false,
            right_down: false,
            last_drag: None,
            last_frame: now,
            last_tool: now,
            last_readback: now - Duration::from_secs(1),
            last_step: now,
            frames_since_readback: 0,
            steps_since_readback: 0,
            overlay,
        })
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> AppResult<()> {
        let response = self.egui_state.on_window_event(&self.window, &event);
        let egui_pointer = self.egui_ctx.egui_wants_pointer_input();
        let egui_keys = self.egui_ctx.egui_wants_keyboard_input();
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                self.config.width = size.width;
                self.config.height = size.height;
                self.surface.configure(&self.device, &self.config);
            }
            WindowEvent::KeyboardInput { event, .. }
                if !egui_keys && !response.consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                self.key(event_loop, &event.logical_key);
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                if down && (egui_pointer || response.consumed) {
                    return Ok(());
                }
                match button {
                    MouseButton::Left => self.left_down = down,
                    MouseButton::Right | MouseButton::Middle => self.right_down = down,
                    _ => {}
                }
                self.last_drag = self.cursor;
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x as f32, position.y as f32);
                let orbiting = self.right_down || (self.left_down && self.settings.tool == Tool::Orbit);
                if let (true, Some((lx, ly))) = (orbiting, self.last_drag) {
                    self.camera.orbit(-(x - lx) * 0.008, (y - ly) * 0.008);
                }
                self.cursor = Some((x, y));
                self.last_drag = Some((x, y));
            }
            WindowEvent::CursorLeft { .. } => {
                self.cursor = None;
                self.hover = None;
            }
            WindowEvent::MouseWheel { delta, .. } if !egui_pointer => {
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

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) {
        match key {
            Key::Named(NamedKey::Space) => self.settings.paused = !self.settings.paused,
            Key::Named(NamedKey::Escape) => event_loop.exit(),
            Key::Character(c) => match c.to_lowercase().as_str() {
                "s" | "n" => {
                    self.settings.paused = true;
                    self.single_step = true;
                }
                "r" => self.reset = true,
                "c" => self.camera = OrbitCamera::framing(self.sim.world.size()),
                "1" => self.settings.tool = Tool::Orbit,
                "2" | "p" => self.settings.tool = Tool::Pour,
                "3" | "d" => self.settings.tool = Tool::Dig,
                "w" => self.settings.wind_strength = if self.settings.wind_strength > 0.0 { 0.0 } else { 12.0 },
                _ => {}
            },
            _ => {}
        }
    }

    /// Applies changed settings: new parameters, or a new world for a new grid size.
    fn apply_settings(&mut self) -> AppResult<()> {
        if self.settings == self.applied && !self.reset {
            return Ok(());
        }
        let params = match self.settings.params() {
            Ok(p) => p,
            Err(e) => {
                self.overlay.message = Some(e);
                return Ok(());
            }
        };
        self.overlay.message = None;
        if self.settings.grid != self.applied.grid || self.reset {
            let new_grid = self.settings.grid != self.applied.grid;
            self.wait_for_steps()?;
            self.sim = make_sim(&self.device, &self.queue, &self.sim_device, &self.sim_queue, &self.pipelines, self.settings.grid, params.clone())?;
            if new_grid {
                self.camera = OrbitCamera::framing([self.settings.grid; 3]);
            }
            self.heights = None;
            self.dirty = true;
            self.reset = false;
            self.last_readback = Instant::now() - Duration::from_secs(1);
        } else if params != *self.sim.world.params() {
            self.sim.world.set_params(&self.sim_queue, params.clone())?;
        }
        self.fixed = FixedStep::new(params.dt as f64, self.settings.max_steps.clamp(1, MAX_STEPS_PER_FRAME));
        self.applied = self.settings.clone();
        Ok(())
    }

    /// How many steps the fixed step asks for this frame (one after a single-step request).
    fn steps_this_frame(&mut self, frame_s: f64) -> u32 {
        if self.single_step {
            self.single_step = false;
            return 1;
        }
        if self.settings.paused {
            return 0;
        }
        self.fixed.advance(frame_s)
    }

    /// Records `steps` steps and the copy of the mass after them on the simulation's device,
    /// submits them and asks for the copy to be mapped; [`Running::collect`] picks it up.
    fn launch(&mut self, steps: u32) {
        // Timed from before the submission: on GL, submitting runs the work.
        let started = Instant::now();
        let mut enc = self.sim_device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.steps") });
        let mut timer = self.timer.as_mut();
        for _ in 0..steps {
            self.sim.world.encode_step_timed(&mut enc, timer.as_deref_mut());
        }
        if let Some(t) = timer {
            t.resolve(&mut enc);
        }
        let size = self.sim.world.size();
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: self.sim.world.mass_texture(),
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.sim.readback,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.sim.padded_row), rows_per_image: Some(size[1]) },
            },
            wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        );
        self.sim_queue.submit([enc.finish()]);
        let mapped = Arc::new(AtomicBool::new(false));
        let flag = mapped.clone();
        self.sim.readback.map_async(wgpu::MapMode::Read, .., move |_| flag.store(true, Ordering::Release));
        self.in_flight = Some(InFlight { steps, submitted: started, mapped });
    }

    /// When the batch in flight is done: copies its mass to the window's device, marks the
    /// surface for extraction and reads the batch's timings. Never waits.
    fn collect(&mut self) -> AppResult<()> {
        let Some(f) = &self.in_flight else { return Ok(()) };
        let _ = self.sim_device.poll(wgpu::PollType::Poll);
        if !f.mapped.load(Ordering::Acquire) {
            return Ok(());
        }
        let f = self.in_flight.take().expect("checked above");
        let bytes = self.sim.readback.get_mapped_range(..).map_err(|e| AppError::run(format!("mass readback: {e}")))?.to_vec();
        self.sim.readback.unmap();
        let size = self.sim.world.size();
        let row = (size[0] * 4) as usize;
        let mut mass = Vec::with_capacity((size[0] * size[1] * size[2]) as usize);
        for chunk in bytes.chunks_exact(self.sim.padded_row as usize) {
            mass.extend(bytemuck::pod_collect_to_vec::<u8, u32>(&chunk[..row]));
        }
        self.sim.upload(&self.queue, &mass);
        self.sim.last_mass = mass;
        self.dirty = true;
        self.steps_since_readback += f.steps as u64;
        let wall = f.submitted.elapsed();
        if wall > SLOW_BATCH {
            self.next_launch = Instant::now() + wall;
        }
        let ms = wall.as_secs_f64() * 1e3 / f.steps.max(1) as f64;
        let o = &mut self.overlay;
        o.step_wall_ms = if o.step_wall_ms > 0.0 { 0.5 * (o.step_wall_ms + ms) } else { ms };
        if let Some(t) = self.timer.as_mut() {
            let passes = t.read(&self.sim_device)?;
            let mut by_label: BTreeMap<&'static str, f64> = BTreeMap::new();
            for (label, ms) in &passes {
                *by_label.entry(label).or_default() += ms;
            }
            let n = f.steps.max(1) as f64;
            self.overlay.step_ms = by_label.values().sum::<f64>() / n;
            self.overlay.passes_ms = by_label.iter().map(|(l, ms)| (*l, ms / n)).collect();
        }
        Ok(())
    }

    /// Waits for the batch in flight, if any, and collects it.
    fn wait_for_steps(&mut self) -> AppResult<()> {
        if self.in_flight.is_some() {
            self.sim_device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
            self.collect()?;
        }
        Ok(())
    }

    /// Pours or digs under the cursor while the left button is held with a tool selected.
    fn use_tool(&mut self) -> AppResult<()> {
        if !self.left_down || self.settings.tool == Tool::Orbit || self.egui_ctx.egui_wants_pointer_input() {
            return Ok(());
        }
        if self.last_tool.elapsed().as_secs_f64() < TOOL_PERIOD {
            return Ok(());
        }
        let Some(hit) = self.hover else { return Ok(()) };
        // No steps are launched while a tool is held: edit once the batch in flight lands.
        self.collect()?;
        if self.in_flight.is_some() {
            return Ok(());
        }
        self.last_tool = Instant::now();
        let mut state = self.sim.world.read_state(&self.sim_device, &self.sim_queue)?;
        let r = self.settings.brush_radius;
        let top = self.sim.world.size()[1] as f32 - 1.0;
        match self.settings.tool {
            Tool::Pour => {
                let centre = Vec3::new(hit.x, (hit.y + r + 1.5).min(top - r.min(top * 0.5)), hit.z);
                let added = tools::pour(&mut state, centre, r, self.settings.brush_amount);
                self.sim.poured_units += added;
                self.sim.tool_units += added as i128;
            }
            Tool::Dig => {
                let removed = tools::dig(&mut state, hit, r, self.settings.brush_amount);
                self.sim.dug_units += removed;
                self.sim.tool_units -= removed as i128;
            }
            Tool::Orbit => {}
        }
        self.sim.world.set_state(&self.sim_queue, &state)?;
        self.sim.upload(&self.queue, &state.mass);
        self.heights = Some(HeightField::from_state(&state, ISO));
        self.sim.last_mass = state.mass;
        self.dirty = true;
        Ok(())
    }

    fn frame(&mut self) -> AppResult<()> {
        let now = Instant::now();
        let frame_s = (now - self.last_frame).as_secs_f64();
        self.last_frame = now;
        self.frames_since_readback += 1;

        // The window's texture first: without one there is no frame (and no egui pass to run).
        let frame_tex = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };

        // The panel: its changes apply to this frame.
        let raw = self.egui_state.take_egui_input(&self.window);
        let mut settings = self.settings.clone();
        let mut actions = ui::Actions::default();
        let overlay = &self.overlay;
        let hover = self.hover;
        let world_steps = self.sim.world.steps();
        let output = self.egui_ctx.run_ui(raw, |ui| {
            actions = ui::panel(ui, &mut settings, overlay, hover, world_steps);
        });
        self.settings = settings;
        if actions.reset {
            self.reset = true;
        }
        if actions.step {
            self.settings.paused = true;
            self.single_step = true;
        }
        if actions.reset_camera {
            self.camera = OrbitCamera::framing(self.sim.world.size());
        }
        self.egui_state.handle_platform_output(&self.window, output.platform_output);
        self.apply_settings()?;

        // The picture is centred in the part of the window right of the panel.
        let (w, h) = (self.config.width, self.config.height);
        let panel_px = ui::PANEL_WIDTH * output.pixels_per_point;
        self.camera.shift = glam::Vec2::new((panel_px / w as f32).min(0.5), 0.0);

        // The point under the cursor.
        self.hover = match (self.cursor, &self.heights) {
            (Some((x, y)), Some(hf)) => {
                let (o, d) = self.camera.ray(x, y, w as f32, h as f32);
                hf.ray_hit(o, d)
            }
            _ => None,
        };
        self.use_tool()?;

        // The simulation: collect the batch in flight when it is done, launch the next one.
        self.collect()?;
        // When one step is slower than a batch may be, batches are single steps, so the
        // stretches where frames share the cores with the simulation stay short.
        let slow = self.overlay.step_wall_ms > SLOW_BATCH.as_secs_f64() * 1e3;
        let cap = if slow { 1 } else { self.settings.max_steps.clamp(1, MAX_STEPS_PER_FRAME) };
        self.pending_steps = (self.pending_steps + self.steps_this_frame(frame_s)).min(cap);
        let tool_held = self.left_down && self.settings.tool != Tool::Orbit;
        if self.in_flight.is_none() && self.pending_steps > 0 && !tool_held && Instant::now() >= self.next_launch {
            let n = std::mem::take(&mut self.pending_steps);
            self.launch(n);
            self.last_step = Instant::now();
        }

        let timed = self.last_readback.elapsed().as_secs_f64() >= READBACK_PERIOD;
        let view = frame_tex.texture.create_view(&Default::default());
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.frame") });
        if self.dirty {
            self.sim.surface.encode_extract(&self.surface_pipelines, &self.device, &mut encoder, &self.sim.mass_view, ISO);
            self.dirty = false;
            if timed {
                self.overlay.surface_wall_ms = flush(&self.device, &self.queue, &mut encoder)?;
            }
        }
        let mut frame = Frame::new(self.sim.world.size(), self.camera);
        frame.bounding_box = true;
        let mesh = MeshBuffers { vertices: self.sim.surface.vertex_buffer(), indirect: self.sim.surface.indirect_buffer(), indirect_offset: 0 };
        self.renderer.render(&self.device, &self.queue, &mut encoder, &view, [w, h], &frame, Some(mesh)).map_err(AppError::run)?;

        // egui on top.
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: [w, h], pixels_per_point: output.pixels_per_point };
        let prims = self.egui_ctx.tessellate(output.shapes, output.pixels_per_point);
        let mut textures = output.textures_delta;
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                self.egui_renderer.update_texture(&self.device, &self.queue, id, &delta);
            }
        }
        let extra = self.egui_renderer.update_buffers(&self.device, &self.queue, &mut encoder, &prims, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("loam.sandbox.egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let mut pass = pass.forget_lifetime();
            self.egui_renderer.render(&mut pass, &prims, &screen);
        }
        for id in std::mem::take(&mut textures.free) {
            self.egui_renderer.free_texture(&id);
        }
        let submitted = Instant::now();
        self.queue.submit(extra.into_iter().chain([encoder.finish()]));
        self.window.pre_present_notify();
        self.queue.present(frame_tex);
        if timed {
            self.readback(submitted)?;
        }
        Ok(())
    }

    /// Twice a second: timings, mass and overflow, the height field for picking, and whether
    /// the surface outgrew its buffers.
    fn readback(&mut self, submitted: Instant) -> AppResult<()> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
        self.overlay.submit_to_idle_ms = submitted.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let mass = &self.sim.last_mass;
        let mass_units: u64 = mass.iter().map(|&m| m as u64).sum();
        let overflowed = mass.iter().filter(|&&m| m > MASS_ONE).count() as u64;
        self.heights = Some(HeightField::from_mass(self.sim.world.size(), mass, ISO));
        self.overlay.readback_ms = t.elapsed().as_secs_f64() * 1e3;
        if self.sim.surface.ensure_capacity(&self.device, &self.queue)? {
            self.dirty = true;
        }
        let counts = self.sim.surface.read_counts(&self.device, &self.queue).ok();
        let elapsed = self.last_readback.elapsed().as_secs_f64().max(1e-6);
        let o = &mut self.overlay;
        o.fps = self.frames_since_readback as f64 / elapsed;
        o.frame_ms = 1e3 / o.fps.max(1e-6);
        o.steps_per_s = self.steps_since_readback as f64 / elapsed;
        o.mass = mass_units as f64 / MASS_ONE as f64;
        o.mass_units = mass_units;
        o.expected_units = self.sim.start_units as i128 + self.sim.tool_units;
        o.overflowed = overflowed;
        o.triangles = counts.map(|c| c.drawn_triangles).unwrap_or(0);
        o.steps = self.sim.world.steps();
        log::info!(
            "fps {:.1} | frame {:.1} ms | step {:.1} ms wall, {:.1} ms timestamps ({:.2} steps/s) | surface {:.1} ms wall, {:.1} ms timestamps | draw {:.1} ms wall | readback {:.1} ms | mass {:.3} voxels (drift {} units) | overflowed {} | {} triangles",
            o.fps,
            o.frame_ms,
            o.step_wall_ms,
            o.step_ms,
            o.steps_per_s,
            o.surface_wall_ms,
            o.surface_ms,
            o.submit_to_idle_ms,
            o.readback_ms,
            o.mass,
            o.mass_units as i128 - o.expected_units,
            o.overflowed,
            o.triangles
        );
        self.frames_since_readback = 0;
        self.steps_since_readback = 0;
        self.last_readback = Instant::now();
        Ok(())
    }
}

/// Submits what `encoder` holds, waits for the GPU, and starts a new encoder; returns the
/// wall time from submission to idle in ms.
fn flush(device: &wgpu::Device, queue: &wgpu::Queue, encoder: &mut wgpu::CommandEncoder) -> AppResult<f64> {
    let done = std::mem::replace(
        encoder,
        device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.frame") }),
    );
    let t = Instant::now();
    queue.submit([done.finish()]);
    device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
    Ok(t.elapsed().as_secs_f64() * 1e3)
}

/// A batch of steps submitted on the simulation's device, with the copy of the mass after it.
struct InFlight {
    steps: u32,
    submitted: Instant,
    mapped: Arc<AtomicBool>,
}

impl Sim {
    /// Writes `mass` into the window device's copy of the mass texture.
    fn upload(&self, queue: &wgpu::Queue, mass: &[u32]) {
        let size = self.world.size();
        queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &self.mass, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            bytemuck::cast_slice(mass),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(size[0] * 4), rows_per_image: Some(size[1]) },
            wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        );
    }
}

fn make_sim(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sim_device: &wgpu::Device,
    sim_queue: &wgpu::Queue,
    pipelines: &Arc<SimPipelines>,
    n: u32,
    params: SimParams,
) -> AppResult<Sim> {
    let state = default_scene(n);
    let world = World::new(sim_device, sim_queue, pipelines.clone(), &state, params)?;
    let size = world.size();
    let layout = world.texture_layout();
    let surface = Surface::new(device, size, 1 << 16)?;
    let mass = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("loam.sandbox.mass"),
        size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: size[2] },
        mip_level_count: 1,
        sample_count: 1,
        dimension: layout.dimension(),
        format: wgpu::TextureFormat::R32Uint,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mass_view = mass.create_view(&wgpu::TextureViewDescriptor { dimension: Some(layout.view_dimension()), ..Default::default() });
    let padded_row = (size[0] * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = sim_device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("loam.sandbox.mass_readback"),
        size: padded_row as u64 * size[1] as u64 * size[2] as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let sim = Sim {
        world,
        surface,
        mass,
        mass_view,
        readback,
        padded_row,
        last_mass: state.mass.clone(),
        start_units: state.total_mass(),
        tool_units: 0,
        poured_units: 0,
        dug_units: 0,
    };
    sim.upload(queue, &state.mass);
    Ok(sim)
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
    fn the_default_scene_has_a_floor_and_a_ball_above_it() {
        let s = default_scene(32);
        let full = loam_core::units::MASS_ONE;
        assert_eq!(s.mass[s.index([5, 2, 5])], full);
        assert_eq!(s.mass[s.index([5, 10, 5])], 0);
        assert_eq!(s.mass[s.index([15, 14, 15])], full);
        assert!(s.total_mass() > 32 * 32 * 4 * full as u64);
    }
}
