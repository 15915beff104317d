//! One frame: the panel and the settings it changed, the surface extracted when the mass
//! changed, the picture and the panel drawn and presented; on the timed frame (twice a second),
//! the figures refreshed.

use web_time::{Duration, Instant};

use loam_core::wgpu;
use loam_render::Frame;

use super::super::capture;
use super::super::section;
use super::super::pick::HeightField;
use super::super::ui;
use super::super::view::ISO;
use super::Running;
use crate::error::{AppError, AppResult};

impl Running {
    /// One frame: the panel and its settings, then the picture.
    pub(super) fn frame(&mut self) -> AppResult<()> {
        self.pacing.frame_started();
        self.stats.frame();
        // The window's texture first: without one there is no frame (and no egui pass to run).
        let Some(frame_tex) = self.screen.acquire() else { return Ok(()) };
        let steps = self.batches.world().steps();
        self.stats.overlay.undo = self.history.undo_len();
        let mut keeping = ui::Keeping {
            path: &mut self.world_path,
            undo: (self.history.undo_len(), self.history.next_undo()),
            redo: self.history.redo_len(),
            history_bytes: self.history.bytes(),
            recording: self.recording.as_ref().map(|r| (r.frames, r.folder.display().to_string())),
            record_every: &mut self.record_every,
            readable: self.screen.readable,
            help: &mut self.help,
            recovery: self.recovery.as_ref().map(|r| format!("{} (written {} s before)", r.path.display(), r.age.as_secs())),
        };
        let panel = self.egui.run(&self.screen.window, &mut self.settings, &self.stats.overlay, self.pointer.hover, steps, &mut keeping);
        let delay = panel.output.viewport_output.get(&egui::ViewportId::ROOT).map_or(Duration::MAX, |v| v.repaint_delay);
        self.pacing.egui_repaint_after(delay);
        self.act(panel.actions)?;
        self.aim(panel.output.pixels_per_point);
        self.draw(frame_tex, panel.output)
    }

    /// Centres the picture right of the panel and finds the soil point under the cursor.
    fn aim(&mut self, pixels_per_point: f32) {
        let [w, h] = self.screen.size().map(|d| d as f32);
        self.camera.shift = glam::Vec2::new((ui::PANEL_WIDTH * pixels_per_point / w).min(0.5), 0.0);
        self.pointer.hover = match (self.pointer.cursor, &self.host.heights) {
            (Some((x, y)), Some(hf)) => {
                let (o, d) = self.camera.ray(x, y, w, h);
                hf.ray_hit(o, d)
            }
            _ => None,
        };
    }

    /// Extracts the surface when the mass changed, draws it and the panel, presents; on the
    /// timed frame, times the stages and refreshes the statistics.
    fn draw(&mut self, frame_tex: wgpu::SurfaceTexture, output: egui::FullOutput) -> AppResult<()> {
        // Timing an extraction waits for the GPU: not in a browser.
        let timed = self.stats.due() && !cfg!(target_arch = "wasm32");
        let refresh_due = self.stats.due();
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        let size = self.screen.size();
        let view = frame_tex.texture.create_view(&wgpu::TextureViewDescriptor { format: Some(self.screen.view_format()), ..Default::default() });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("loam.sandbox.frame") });
        if let Some(t) = self.view.extract(device, queue, &mut encoder, timed)? {
            (self.stats.overlay.surface_wall_ms, self.stats.overlay.surface_ms) = (t.wall_ms, t.gpu_ms);
        }
        let mut frame = Frame::new(self.view.size(), self.camera);
        frame.bounding_box = true;
        if self.settings.colour_by_speed {
            if let Some(velocity) = self.section_velocity.as_deref().filter(|v| v.len() == self.host.mass.len()) {
                if std::mem::take(&mut self.speed_changed) {
                    let volume = section::speed_volume(self.view.size(), &self.host.mass, velocity);
                    self.renderer.set_speed_volume(device, queue, self.view.size(), &volume).map_err(AppError::run)?;
                }
                frame.colour_by_speed = true;
            }
        }
        if let Some(axis) = self.settings.section.index() {
            let grid = self.view.size();
            let data = section::SectionData {
                size: grid,
                mass: &self.host.mass,
                solid: self.batches.world().solid(),
                velocity: self.section_velocity.as_deref(),
                awake: self.section_awake.as_deref().map(|a| (a, self.batches.world().bricks().edge)),
            };
            let layer = section::layer(grid, axis, self.settings.section_at);
            let (image_size, rgba) = section::image(&data, axis, layer, self.settings.section_shows);
            self.renderer.set_section_image(device, queue, image_size, &rgba).map_err(AppError::run)?;
            frame.section = Some(section::plane(grid, axis, self.settings.section_at));
        }
        self.renderer.render(device, queue, &mut encoder, &view, size, &frame, Some(self.view.mesh()), &self.view.solid_meshes()).map_err(AppError::run)?;
        let extra = self.egui.paint(device, queue, &mut encoder, &view, size, output);
        // A screenshot, or a recording's frame once the world reached its step and the view shows it.
        let record_due = self.recording.as_ref().is_some_and(|r| self.batches.idle() && self.batches.world().steps() == r.next_step);
        let capture = if (std::mem::take(&mut self.screenshot) || record_due) && self.screen.readable {
            capture::copy_frame(device, &mut encoder, &frame_tex.texture, self.screen.config.format, size)
        } else {
            None
        };
        let submitted = Instant::now();
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        self.screen.window.pre_present_notify();
        queue.present(frame_tex);
        if let Some(pending) = capture {
            self.write_capture(pending, record_due)?;
        }
        if refresh_due {
            self.refresh(submitted)?;
        }
        Ok(())
    }

    /// Writes a captured frame: the recording's next, or a screenshot named with the time.
    fn write_capture(&mut self, pending: capture::PendingFrame, recorded: bool) -> AppResult<()> {
        let device = &self.screen.device;
        match self.recording.as_mut().filter(|_| recorded) {
            Some(r) => {
                let path = r.next_path();
                if let Err(e) = pending.write_png(device, &path) {
                    self.stats.overlay.message = Some(format!("recording stopped: {}", e.one_line()));
                    self.recording = None;
                    self.batches.set_step_limit(None);
                    return Ok(());
                }
                log::info!("recorded {} at step {}", path.display(), r.next_step);
                r.wrote();
                self.batches.set_step_limit(Some(r.next_step));
            }
            #[cfg(not(target_arch = "wasm32"))]
            None => {
                let path = capture::screenshot_path();
                self.stats.overlay.message = Some(match pending.write_png(device, &path) {
                    Ok(()) => format!("screenshot {}", std::fs::canonicalize(&path).unwrap_or(path).display()),
                    Err(e) => format!("no screenshot: {}", e.one_line()),
                });
            }
            // In a page the frame is read back on its event loop, then downloaded.
            #[cfg(target_arch = "wasm32")]
            None => {
                let name = format!("loam-{}.png", capture::stamp());
                self.stats.overlay.message = Some(format!("screenshot {name} (downloaded)"));
                let device = device.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let saved = pending.png_async(device).await.map_err(|e| e.one_line()).and_then(|png| super::super::web::download(&name, &png, "image/png"));
                    if let Err(e) = saved {
                        log::error!("no screenshot: {e}");
                    }
                });
            }
        }
        self.pacing.redraw = true;
        Ok(())
    }

    /// Twice a second: timings, mass and overflow, the height field for picking, and whether
    /// the surface outgrew its buffers.
    fn refresh(&mut self, submitted: Instant) -> AppResult<()> {
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        #[cfg(not(target_arch = "wasm32"))]
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| AppError::run(e.to_string()))?;
        self.stats.overlay.submit_to_idle_ms = submitted.elapsed().as_secs_f64() * 1e3;
        let triangles = self.view.check_capacity(device, queue)?;
        let host = Instant::now();
        self.host.heights = Some(HeightField::from_mass(self.view.size(), &self.host.mass, self.batches.world().solid(), ISO));
        self.stats.overlay.rock_triangles = self.view.rock_triangles();
        let shows = (self.settings.section != section::SectionAxis::Off).then_some(self.settings.section_shows);
        if self.settings.colour_by_speed || shows == Some(section::SectionShows::Speed) {
            if let Some(v) = self.batches.velocity()? {
                self.section_velocity = Some(v);
                self.speed_changed = true;
            }
        }
        if shows == Some(section::SectionShows::Awake) {
            self.section_awake = self.batches.awake_bricks()?.or(self.section_awake.take());
        }
        self.stats.refresh(&self.host.mass, self.batches.world().steps(), triangles, host);
        Ok(())
    }
}
