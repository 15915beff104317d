//! The window's events: egui sees them first; what it does not take goes to the camera
//! (orbit, zoom), the tools (the left button) and the settings (keys).

use web_time::Instant;

use glam::Vec3;
use loam_render::OrbitCamera;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};

use super::super::Tool;
use super::worlds::Owed;
use super::Running;
use crate::error::AppResult;

/// Camera turn per pixel dragged, radians.
const ORBIT_RAD_PER_PIXEL: f32 = 0.008;
/// Pixels of a precise scroll counted as one line of a wheel.
const PIXELS_PER_SCROLL_LINE: f32 = 40.0;
/// Zoom factor per line scrolled.
const ZOOM_PER_LINE: f32 = 0.9;
/// The wind the `w` key switches on, voxels/s².
const WIND_KEY_STRENGTH: f32 = 12.0;

/// The mouse: where it is, what it points at, which buttons are down.
#[derive(Default)]
pub struct Pointer {
    /// The cursor's position in the window, pixels.
    pub cursor: Option<(f32, f32)>,
    /// The soil point under the cursor.
    pub hover: Option<Vec3>,
    /// Shift is held: the tool does its opposite (Pour digs, Rock clears rock).
    pub shift: bool,
    /// Ctrl (or Cmd) is held: keys are commands (save, load, undo, redo).
    pub ctrl: bool,
    right_down: bool,
    last_drag: Option<(f32, f32)>,
}

impl Running {
    /// One window event.
    pub(super) fn window_event(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> AppResult<()> {
        let response = self.egui.on_window_event(&self.screen.window, &event);
        // Input, a resize or exposure may change the picture; a frame itself does not.
        if !matches!(event, WindowEvent::RedrawRequested) {
            self.pacing.redraw = true;
        }
        let egui_keys = self.egui.ctx.egui_wants_keyboard_input();
        match event {
            WindowEvent::CloseRequested => self.quit(event_loop)?,
            WindowEvent::DroppedFile(path) => self.load(path),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => self.screen.resize(size.width, size.height),
            WindowEvent::KeyboardInput { event, .. }
                if !egui_keys && !response.consumed && event.state == ElementState::Pressed && !event.repeat =>
            {
                self.key(event_loop, &event.logical_key)?;
            }
            WindowEvent::MouseInput { state, button, .. } => self.mouse_button(state == ElementState::Pressed, button, response.consumed),
            WindowEvent::ModifiersChanged(m) => {
                self.pointer.shift = m.state().shift_key();
                self.pointer.ctrl = m.state().control_key() || m.state().super_key();
            }
            WindowEvent::CursorMoved { position, .. } => self.cursor_moved(position.x as f32, position.y as f32),
            WindowEvent::CursorLeft { .. } => (self.pointer.cursor, self.pointer.hover) = (None, None),
            WindowEvent::MouseWheel { delta, .. } if !self.egui.ctx.egui_wants_pointer_input() => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / PIXELS_PER_SCROLL_LINE,
                };
                self.camera.zoom(ZOOM_PER_LINE.powf(lines));
            }
            WindowEvent::RedrawRequested => self.frame()?,
            _ => {}
        }
        Ok(())
    }

    /// The cursor moved to (`x`, `y`): a drag with the right button (or the left one with the
    /// orbit tool) turns the camera.
    fn cursor_moved(&mut self, x: f32, y: f32) {
        let p = &mut self.pointer;
        let orbiting = p.right_down || (self.tools.is_held() && self.settings.tool == Tool::Orbit);
        if let (true, Some((lx, ly))) = (orbiting, p.last_drag) {
            self.camera.orbit(-(x - lx) * ORBIT_RAD_PER_PIXEL, (y - ly) * ORBIT_RAD_PER_PIXEL);
        }
        p.cursor = Some((x, y));
        p.last_drag = Some((x, y));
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
                    self.hold_kept = false;
                } else {
                    self.tools.release();
                }
            }
            MouseButton::Right | MouseButton::Middle => p.right_down = down,
            _ => {}
        }
        p.last_drag = p.cursor;
    }

    /// A key pressed (the controls of docs/sandbox.md and the help overlay).
    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) -> AppResult<()> {
        if self.pointer.ctrl {
            if let Key::Character(c) = key {
                match c.to_lowercase().as_str() {
                    "s" => self.owe(Owed::Save),
                    "o" => self.ask_load(),
                    "z" if self.pointer.shift => self.owe(Owed::Redo),
                    "z" => self.owe(Owed::Undo),
                    "y" => self.owe(Owed::Redo),
                    _ => {}
                }
            }
            return Ok(());
        }
        let s = &mut self.settings;
        match key {
            Key::Named(NamedKey::Space) => s.paused = !s.paused,
            // A page is closed with its tab: Esc there closes the help.
            Key::Named(NamedKey::Escape) if cfg!(target_arch = "wasm32") => self.help = false,
            Key::Named(NamedKey::Escape) => self.quit(event_loop)?,
            Key::Named(NamedKey::F1) => self.help = !self.help,
            Key::Named(NamedKey::F12) if self.screen.readable => self.screenshot = true,
            Key::Named(NamedKey::F9) if self.screen.readable && super::super::capture::RECORDS => self.toggle_recording(),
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
                "4" => s.tool = Tool::Rock,
                "5" => s.tool = Tool::Source,
                "6" | "b" => s.tool = Tool::Body,
                "x" => self.clear_sources = true,
                "w" => s.wind_strength = if s.wind_strength > 0.0 { 0.0 } else { WIND_KEY_STRENGTH },
                "t" => s.turntable = !s.turntable,
                "k" => s.brush_cube = !s.brush_cube,
                "v" => s.section = s.section.next(),
                "h" => self.help = !self.help,
                _ => {}
            },
            _ => {}
        }
        Ok(())
    }
}
