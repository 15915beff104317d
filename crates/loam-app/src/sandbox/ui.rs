//! The sandbox's egui panel (switches on the left, live figures below them) and the egui
//! layer that runs and paints it over the 3D picture.

use glam::Vec3;
use loam_core::wgpu;
use winit::window::Window;

use super::stats::Overlay;
use super::{Settings, Tool, GRID_SIZES};

/// Width of the panel, points.
pub const PANEL_WIDTH: f32 = 300.0;

/// Most overflow passes the panel offers.
pub const MAX_PASSES: u32 = 16;

/// Buttons pressed this frame.
#[derive(Copy, Clone, Debug, Default)]
pub struct Actions {
    /// Reset the scene.
    pub reset: bool,
    /// Run one step.
    pub step: bool,
    /// Frame the grid again.
    pub reset_camera: bool,
    /// Remove the sources.
    pub clear_sources: bool,
    /// Leave the scene for the default drop (in the grid size picked).
    pub default_drop: bool,
    /// Save the world to the file named in the panel.
    pub save: bool,
    /// Load the world file named in the panel.
    pub load: bool,
    /// Undo the last edit.
    pub undo: bool,
    /// Redo the last undo.
    pub redo: bool,
    /// Start or stop recording.
    pub record: bool,
    /// Take a screenshot of the next frame.
    pub screenshot: bool,
    /// The answer to the restore offered after a crash: Some(true) restores the autosave.
    pub recovery: Option<bool>,
}

/// The panel's "World" section: the world file, undo and redo, recording; and the help and the
/// restore offer drawn over the view.
pub struct Keeping<'a> {
    /// The world file's path (edited in the panel).
    pub path: &'a mut String,
    /// Edits that can be undone, and the next one's name.
    pub undo: (usize, Option<&'static str>),
    /// Undos that can be redone.
    pub redo: usize,
    /// Bytes undo and redo hold.
    pub history_bytes: usize,
    /// Frames written and the folder, while recording.
    pub recording: Option<(u32, String)>,
    /// Steps between recorded frames.
    pub record_every: &'a mut u32,
    /// Whether frames can be copied out of the window (screenshots, recording).
    pub readable: bool,
    /// The help overlay is shown.
    pub help: &'a mut bool,
    /// The restore offered after a crash: its path and age, while unanswered.
    pub recovery: Option<String>,
}

/// The controls, as the help overlay lists them (and docs/sandbox.md).
pub const CONTROLS: &[(&str, &str)] = &[
    ("left drag", "the tool: orbit, pour, dig, rock, source, body"),
    ("right drag · wheel", "orbit · zoom"),
    ("Shift + tool", "its opposite: pour digs, dig pours, rock clears rock; a box body"),
    ("1 … 6 · P D B", "orbit, pour, dig, rock, source, body"),
    ("Space · S / N", "pause · one step"),
    ("Ctrl+Z · Ctrl+Y", "undo · redo (Ctrl+Shift+Z too)"),
    ("Ctrl+S · Ctrl+O", "save · load the world file named in the panel"),
    ("drop a .loam file", "load it"),
    ("F12 · F9", "screenshot (PNG in the current folder) · record frames"),
    ("K", "brush: sphere or cube"),
    ("V", "cross-section: off, x, y, z"),
    ("R · C · X", "reset · frame the grid · clear sources and bodies"),
    ("W · T", "wind on/off · turntable"),
    ("H · F1", "this help"),
    ("Esc", "quit (the world is autosaved)"),
];

/// Draws the panel, editing `s`; returns the buttons pressed.
pub fn panel(ui: &mut egui::Ui, s: &mut Settings, o: &Overlay, hover: Option<Vec3>, steps: u64, k: &mut Keeping) -> Actions {
    let mut a = Actions::default();
    egui::Panel::left("loam.sandbox.panel").resizable(false).exact_size(PANEL_WIDTH).show(ui, |ui| {
        egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| panel_body(ui, s, o, hover, steps, k, &mut a));
    });
    if *k.help {
        egui::Window::new("Controls").collapsible(false).resizable(false).anchor(egui::Align2::CENTER_CENTER, [PANEL_WIDTH / 2.0, 0.0]).show(ui.ctx(), |ui| {
            egui::Grid::new("loam.sandbox.help").striped(true).show(ui, |ui| {
                for (keys, what) in CONTROLS {
                    ui.strong(*keys);
                    ui.label(*what);
                    ui.end_row();
                }
            });
            if ui.button("Close (H)").clicked() {
                *k.help = false;
            }
        });
    }
    if let Some(offer) = &k.recovery {
        egui::Window::new("Restore the autosave?").collapsible(false).resizable(false).anchor(egui::Align2::CENTER_CENTER, [PANEL_WIDTH / 2.0, 0.0]).show(ui.ctx(), |ui| {
            // A page has no clean exit: its autosave is offered whenever one is kept.
            ui.label(if cfg!(target_arch = "wasm32") { "A world was autosaved in this browser." } else { "The last sandbox did not close cleanly." });
            ui.label(offer);
            ui.horizontal(|ui| {
                let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
                if ui.button("Restore").on_hover_text("Enter").clicked() || enter {
                    a.recovery = Some(true);
                }
                if ui.button("Start fresh").clicked() {
                    a.recovery = Some(false);
                }
            });
        });
    }
    a
}

/// The world file, undo and redo, screenshots and recording.
fn keeping(ui: &mut egui::Ui, k: &mut Keeping, a: &mut Actions) {
    ui.horizontal(|ui| {
        ui.label("world file");
        ui.add(egui::TextEdit::singleline(k.path).desired_width(f32::INFINITY));
    });
    // In a page Save downloads the world under the file's name, and Load asks for a file.
    let (save_hint, load_hint) = if cfg!(target_arch = "wasm32") {
        ("Ctrl+S: downloads the world under this name", "Ctrl+O: pick a .loam file")
    } else {
        ("Ctrl+S", "Ctrl+O, or drop a .loam file on the window")
    };
    ui.horizontal(|ui| {
        a.save = ui.button("Save").on_hover_text(save_hint).clicked();
        a.load = ui.button("Load").on_hover_text(load_hint).clicked();
        let undo = egui::Button::new(format!("Undo {}", k.undo.1.unwrap_or("")));
        a.undo = ui.add_enabled(k.undo.0 > 0, undo).on_hover_text("Ctrl+Z").clicked();
        a.redo = ui.add_enabled(k.redo > 0, egui::Button::new("Redo")).on_hover_text("Ctrl+Y").clicked();
    });
    ui.small(format!("undo {} · redo {} of {} kept · {:.1} MiB", k.undo.0, k.redo, super::history::UNDO_DEPTH, k.history_bytes as f64 / (1 << 20) as f64));
    ui.horizontal(|ui| {
        let shot_hint = if cfg!(target_arch = "wasm32") { "F12: a PNG, downloaded" } else { "F12: a PNG in the current folder" };
        a.screenshot = ui.add_enabled(k.readable, egui::Button::new("Screenshot")).on_hover_text(shot_hint).clicked();
        if super::capture::RECORDS {
            let label = if k.recording.is_some() { "⏹ Stop" } else { "⏺ Record" };
            a.record = ui.add_enabled(k.readable, egui::Button::new(label)).on_hover_text("F9: numbered PNG frames, one every N steps").clicked();
            ui.add(egui::DragValue::new(k.record_every).range(1..=100).prefix("every ").suffix(" steps"));
        }
    });
    if let Some((frames, folder)) = &k.recording {
        ui.small(format!("recording: {frames} frames in {folder}"));
    }
}

/// The panel's switches and figures, top to bottom.
fn panel_body(ui: &mut egui::Ui, s: &mut Settings, o: &Overlay, hover: Option<Vec3>, steps: u64, k: &mut Keeping, a: &mut Actions) {
    ui.horizontal(|ui| {
        ui.heading("Loam sandbox");
        if ui.small_button("?").on_hover_text("H: the controls").clicked() {
            *k.help = !*k.help;
        }
    });
    if let Some(scene) = &o.scene {
        ui.label(format!("scene {scene}"));
    }
    ui.horizontal(|ui| {
        if ui.button(if s.paused { "▶ Run" } else { "⏸ Pause" }).clicked() {
            s.paused = !s.paused;
        }
        a.step = ui.button("Step").clicked();
        a.reset = ui.button("Reset").clicked();
    });
    ui.separator();
    ui.label("Tool (left button)");
    ui.horizontal(|ui| {
        ui.selectable_value(&mut s.tool, Tool::Orbit, "Orbit");
        ui.selectable_value(&mut s.tool, Tool::Pour, "Pour");
        ui.selectable_value(&mut s.tool, Tool::Dig, "Dig");
        ui.selectable_value(&mut s.tool, Tool::Rock, "Rock");
        ui.selectable_value(&mut s.tool, Tool::Source, "Source");
        ui.selectable_value(&mut s.tool, Tool::Body, "Body");
    });
    ui.horizontal(|ui| {
        ui.label(format!("{} source(s)", o.sources));
        a.clear_sources = ui.add_enabled(o.sources > 0, egui::Button::new("Clear sources")).clicked();
    });
    ui.horizontal(|ui| {
        ui.label("brush");
        ui.selectable_value(&mut s.brush_cube, false, "sphere");
        ui.selectable_value(&mut s.brush_cube, true, "cube");
    });
    ui.add(egui::Slider::new(&mut s.brush_radius, 1.0..=10.0).text("brush radius"));
    ui.add(egui::Slider::new(&mut s.brush_amount, 0.05..=1.0).text("brush strength"));
    ui.separator();
    ui.horizontal(|ui| {
        ui.label("surface colour");
        ui.selectable_value(&mut s.colour_by_speed, false, "altitude");
        ui.selectable_value(&mut s.colour_by_speed, true, "speed");
    });
    ui.horizontal(|ui| {
        ui.label("cross-section");
        for axis in super::section::SectionAxis::ALL {
            ui.selectable_value(&mut s.section, axis, axis.name());
        }
    });
    if s.section != super::section::SectionAxis::Off {
        ui.add(egui::Slider::new(&mut s.section_at, 0.0..=1.0).text("plane").show_value(false));
        ui.horizontal(|ui| {
            ui.label("shows");
            for shows in super::section::SectionShows::ALL {
                ui.selectable_value(&mut s.section_shows, shows, shows.name());
            }
        });
    }
    ui.separator();
    keeping(ui, k, a);
    ui.separator();
    ui.label("Wind");
    ui.add(egui::Slider::new(&mut s.wind_dir_deg, -180.0..=180.0).text("direction °"));
    ui.add(egui::Slider::new(&mut s.wind_strength, 0.0..=40.0).text("strength"));
    ui.separator();
    ui.label("Simulation");
    ui.horizontal(|ui| {
        ui.label("model");
        for m in loam_core::Model::ALL {
            ui.selectable_value(&mut s.model, m, m.name());
        }
    });
    let repose = egui::Slider::new(&mut s.repose, loam_core::params::REPOSE_RANGE).text("angle of repose °");
    ui.add_enabled(s.model == loam_core::Model::Sand, repose);
    ui.add_enabled(s.model == loam_core::Model::Sand, egui::Checkbox::new(&mut s.flow, "flow (inertia)"))
        .on_hover_text("Gravity pushes sand down the gradient of the depth above it and friction stops it: a column slumps and spreads instead of eroding from its top");
    ui.horizontal(|ui| {
        ui.label("K");
        for k in [1, 2, 3, 8, 16] {
            ui.selectable_value(&mut s.k, k, k.to_string());
        }
    });
    ui.horizontal(|ui| {
        ui.label("heuristic");
        egui::ComboBox::from_id_salt("loam.sandbox.heuristic").selected_text(s.heuristic.clone()).show_ui(ui, |ui| {
            for h in ["1", "2", "3", "4", "2,1,2,1", "3,4"] {
                ui.selectable_value(&mut s.heuristic, h.to_string(), h);
            }
        });
    });
    ui.add(egui::Slider::new(&mut s.passes, 0..=MAX_PASSES).text("overflow passes"));
    ui.horizontal(|ui| {
        ui.label("grid");
        // With a scene open, its grid; picking a size opens the default drop in it.
        let grid = if o.scene.is_some() { "scene".to_string() } else { format!("{0}³", s.grid) };
        egui::ComboBox::from_id_salt("loam.sandbox.grid").selected_text(grid).show_ui(ui, |ui| {
            for n in GRID_SIZES {
                if ui.selectable_label(o.scene.is_none() && s.grid == n, format!("{n}³")).clicked() {
                    s.grid = n;
                    a.default_drop |= o.scene.is_some();
                }
            }
        });
    });
    ui.add(egui::Slider::new(&mut s.max_steps, 1..=super::MAX_STEPS_PER_BATCH).text("max steps/batch"));
    ui.horizontal(|ui| {
        ui.checkbox(&mut s.turntable, "turntable");
        ui.checkbox(&mut s.every_frame, "draw every frame");
    });
    a.reset_camera = ui.button("Frame the grid").clicked();
    ui.small("H or F1: all the controls");
    ui.small(&o.adapter);
    ui.separator();
    figures(ui, o, hover, steps, s.every_frame);
}

/// The live figures under the switches.
fn figures(ui: &mut egui::Ui, o: &Overlay, hover: Option<Vec3>, steps: u64, every_frame: bool) {
    ui.monospace(format!("{:.1} fps  ({})", o.fps, if every_frame { "every frame" } else { "drawn when it changes" }));
    ui.monospace(format!("step {steps}  {:.1} steps/s{}", o.steps_per_s, if o.asleep { "  asleep" } else { "" }));
    ui.monospace(format!("wall: step {:.1} surface {:.1} ms", o.step_wall_ms, o.surface_wall_ms));
    ui.monospace(format!("      draw {:.1}  readback {:.1} ms", o.submit_to_idle_ms, o.readback_ms));
    ui.monospace(format!("mass {:.3} voxels", o.mass));
    ui.monospace(format!("  drift {} units", o.drift_units()));
    let voxels = |u: u64| u as f64 / loam_core::units::MASS_ONE as f64;
    if o.poured_units > 0 || o.dug_units > 0 {
        ui.monospace(format!("  poured {:.3} dug {:.3}", voxels(o.poured_units), voxels(o.dug_units)));
    }
    if o.exchanged.poured > 0 || o.exchanged.drained > 0 {
        ui.monospace(format!("  sources {:.3} sinks {:.3}", voxels(o.exchanged.poured), voxels(o.exchanged.drained)));
    }
    ui.monospace(format!("overflowed {} voxels", o.overflowed));
    if o.rock_triangles > 0 {
        ui.monospace(format!("{} triangles, rock {}", o.triangles, o.rock_triangles));
    } else {
        ui.monospace(format!("{} triangles", o.triangles));
    }
    if let Some(p) = hover {
        ui.monospace(format!("cursor ({:.1}, {:.1}, {:.1})", p.x, p.y, p.z));
    }
    if let Some(m) = &o.message {
        ui.colored_label(egui::Color32::from_rgb(230, 90, 70), m);
    }
    // Last: the per-pass list is long (the panel scrolls).
    if o.timestamps {
        ui.monospace(format!("GPU timestamps: step {:.2} ms", o.step_ms));
        for (label, ms) in &o.passes_ms {
            ui.monospace(format!("  {:<16}{ms:>7.2} ms", label.trim_start_matches("loam.")));
        }
        if o.surface_ms > 0.0 {
            ui.monospace(format!("  {:<16}{:>7.2} ms", "surface", o.surface_ms));
        }
    } else {
        ui.monospace("GPU timestamps: none (no TIMESTAMP_QUERY)");
    }
}

/// egui's context, its winit glue and its wgpu renderer.
pub struct EguiLayer {
    /// The context (asked whether egui wants the pointer or the keys).
    pub ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
}

/// What one run of the panel gives the frame.
pub struct PanelRun {
    /// Buttons pressed.
    pub actions: Actions,
    /// Shapes, textures and platform output to paint.
    pub output: egui::FullOutput,
}

impl EguiLayer {
    /// The layer for `window`, painting into `format` targets of `device`.
    pub fn new(window: &Window, device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let ctx = egui::Context::default();
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(device.limits().max_texture_dimension_2d as usize),
        );
        let renderer = egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
        Self { ctx, state, renderer }
    }

    /// Hands a window event to egui.
    pub fn on_window_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> egui_winit::EventResponse {
        self.state.on_window_event(window, event)
    }

    /// Runs the panel for this frame, editing `settings`.
    pub fn run(&mut self, window: &Window, settings: &mut Settings, overlay: &Overlay, hover: Option<Vec3>, steps: u64, keeping: &mut Keeping) -> PanelRun {
        let raw = self.state.take_egui_input(window);
        let mut actions = Actions::default();
        let mut output = self.ctx.run_ui(raw, |ui| {
            actions = panel(ui, settings, overlay, hover, steps, keeping);
        });
        self.state.handle_platform_output(window, std::mem::take(&mut output.platform_output));
        PanelRun { actions, output }
    }

    /// Paints the panel over `view` (`size` pixels); returns command buffers egui needs
    /// submitted before `encoder`.
    pub fn paint(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        size: [u32; 2],
        output: egui::FullOutput,
    ) -> Vec<wgpu::CommandBuffer> {
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: size, pixels_per_point: output.pixels_per_point };
        let prims = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        let mut textures = output.textures_delta;
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                self.renderer.update_texture(device, queue, id, &delta);
            }
        }
        let extra = self.renderer.update_buffers(device, queue, encoder, &prims, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("loam.sandbox.egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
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
            self.renderer.render(&mut pass, &prims, &screen);
        }
        for id in std::mem::take(&mut textures.free) {
            self.renderer.free_texture(&id);
        }
        extra
    }
}
