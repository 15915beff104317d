//! The simulation's side of a tick: the batch that landed is collected, the held tool edits
//! the world between batches (sand by brush strokes, rock by rewriting the state, sources by
//! setting them again), the due steps are launched; the panel's buttons and changed settings
//! are applied. Each batch and edit brings the mass to the host's copy and to the view (see
//! [`Handoff`](super::super::handoff::Handoff)).
//!
//! An edit kept for undo (and a rock edit) reads the world back: in a page it waits for that
//! read on later ticks, and the edits after it wait with it.

use web_time::Instant;

use loam_render::OrbitCamera;

use glam::Vec3;
use loam_core::{Shape, Source};

use super::super::batches::{Landed, RockEdit};
use super::super::pick::HeightField;
use super::super::grip::Grip;
use super::super::tools::{Action, Brush, Edit, Moved};
use super::super::view::ISO;
use super::super::{ui, Opening, Tool, SOURCE_RADIUS, SOURCE_RATE};
use super::worlds::Owed;
use super::{scene_line, Running};
use crate::error::AppResult;

/// The host's copy of the mass, and the height field the cursor is picked on.
pub struct HostMass {
    /// The latest mass (a batch landed or an edit), x fastest: for the statistics, picking and
    /// the tools' account of the mass they move.
    pub mass: Vec<u32>,
    /// The height field of `mass`, once made (on the figures' refresh and after each edit).
    pub heights: Option<HeightField>,
}

impl HostMass {
    /// The host's copy of `mass`, with no height field yet.
    pub fn new(mass: Vec<u32>) -> Self {
        Self { mass, heights: None }
    }
}

impl Running {
    /// Collects the batch in flight when it landed; between batches, does what is owed on the
    /// whole world, the panel's changes and the held tool's edit; then launches the steps the
    /// fixed step asks for.
    pub(super) fn simulate(&mut self, frame_s: f64) -> AppResult<()> {
        if let Some(landed) = self.batches.collect()? {
            self.land(landed);
        }
        #[cfg(target_arch = "wasm32")]
        if let Some((name, bytes)) = super::super::web::take_picked_file() {
            self.load_bytes(name, &bytes);
        }
        if self.batches.idle() {
            self.edit_between_batches()?;
        }
        self.batches.schedule(frame_s, self.settings.paused, self.settings.max_steps);
        self.batches.launch_due();
        Ok(())
    }

    /// The edits between batches, in order; the first that waits for the world to be read back
    /// (in a page) holds the ones after it until a later tick.
    fn edit_between_batches(&mut self) -> AppResult<()> {
        if !self.pay_owed()? {
            return Ok(());
        }
        if self.clear_sources {
            if !self.checkpoint("clear sources")? {
                return Ok(());
            }
            self.clear_sources = false;
            self.set_sources(Vec::new())?;
            self.grip = None;
            self.set_bodies(&[])?;
        }
        if !self.apply_settings()? || !self.steer_grip()? {
            return Ok(());
        }
        self.use_tool()
    }

    /// A batch landed: its mass goes to the view and the statistics.
    pub(super) fn land(&mut self, landed: Landed) {
        self.changed = true;
        self.stats.batch(&landed, self.batches.step_wall_ms());
        if !self.batches.world().bodies().is_empty() {
            let (device, queue) = (&self.screen.device, &self.screen.queue);
            self.view.set_bodies(device, queue, self.batches.world().bodies());
        }
        self.pacing.redraw |= self.hand_to_view(&landed.mass);
        self.host.mass = landed.mass;
    }

    /// Brings the view from the host's mass to `new`, the world's mass now (before the next
    /// batch is launched); returns whether a block changed.
    fn hand_to_view(&mut self, new: &[u32]) -> bool {
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        self.handoff.update(&mut self.view, device, queue, self.batches.world(), &self.host.mass, new)
    }

    /// The Body tool's grip, between batches: a press makes a ball (a box with Shift) at the
    /// soil under the cursor, the held button pulls it there, and let go it drops and comes to
    /// rest in the sand (then it is rock to the sand, and the grip lets it be). `false` while
    /// the world before a new body waits to be read back for undo.
    fn steer_grip(&mut self) -> AppResult<bool> {
        let held = self.settings.tool == Tool::Body && self.tools.is_held();
        let hit = if self.egui.ctx.egui_wants_pointer_input() { None } else { self.pointer.hover };
        let size = self.view.size();
        let mut bodies = self.batches.world().bodies().to_vec();
        if held && !self.grip.is_some_and(|g| g.held) {
            let Some(h) = hit else { return Ok(true) };
            if bodies.len() >= loam_core::body::MAX_BODIES {
                self.stats.overlay.message = Some(format!("at most {} bodies: X clears them", loam_core::body::MAX_BODIES));
                return Ok(true);
            }
            if !self.hold_kept {
                if !self.checkpoint("body")? {
                    return Ok(false);
                }
                self.hold_kept = true;
                bodies = self.batches.world().bodies().to_vec();
            }
            let grip = Grip::new(self.settings.brush_radius, self.pointer.shift);
            bodies.push(grip.place(h, size));
            self.grip = Some(grip);
        }
        let Some(grip) = self.grip.as_mut() else { return Ok(true) };
        grip.held = held;
        let Some(last) = bodies.last().copied() else {
            self.grip = None;
            return Ok(true);
        };
        let params = self.batches.world().params();
        let ahead = (params.dt * self.settings.max_steps.max(1) as f32).max(0.05);
        let surface = self.host.heights.as_ref().map(|h| {
            let [x, z] = [last.centre[0], last.centre[2]].map(|c| c.max(0.0) as u32);
            h.top(x.min(size[0] - 1), z.min(size[2] - 1))
        });
        let steered = grip.steer(&last, hit, surface, ahead, params.gravity, size);
        if !grip.held && steered.velocity == [0.0; 3] {
            self.grip = None;
        }
        if steered != last || bodies.len() != self.batches.world().bodies().len() {
            *bodies.last_mut().expect("a body") = steered;
            self.set_bodies(&bodies)?;
        }
        Ok(true)
    }

    /// Sets the world's bodies and meshes them for the view.
    fn set_bodies(&mut self, bodies: &[loam_core::Body]) -> AppResult<()> {
        if let Err(e) = self.batches.set_bodies(bodies) {
            self.stats.overlay.message = Some(format!("body: {e}"));
        }
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        self.view.set_bodies(device, queue, self.batches.world().bodies());
        self.pacing.redraw = true;
        Ok(())
    }

    /// The held tool's edit, when one is owed.
    fn use_tool(&mut self) -> AppResult<()> {
        if self.settings.tool == Tool::Body {
            // The grip made the Body tool's edit; a quick click's dose is not another tool's.
            self.tools.forget_click();
            return Ok(());
        }
        let s = &self.settings;
        let brush = Brush { tool: s.tool, radius: s.brush_radius, strength: s.brush_amount, invert: self.pointer.shift, cube: s.brush_cube };
        let hit = if self.egui.ctx.egui_wants_pointer_input() { None } else { self.pointer.hover };
        let size = self.view.size();
        // An edit that waited for the world to be read back (in a page) goes first.
        let Some(action) = self.owed_edit.take().or_else(|| self.tools.tick(Instant::now(), brush, hit, size[1])) else { return Ok(()) };
        // One undo step per press, however many edits the held button makes: the world before
        // its first edit that changes anything (one that changes nothing keeps no undo step).
        let what = match action {
            Action::Brush(e) if e.pour => "pour",
            Action::Brush(_) => "dig",
            Action::Rock { add: true, .. } => "rock",
            Action::Rock { add: false, .. } => "clear rock",
            Action::Source { .. } => "source",
        };
        let before = if self.hold_kept {
            None
        } else {
            match self.snapshot(what)? {
                Some(before) => Some(before),
                None => {
                    self.owed_edit = Some(action);
                    return Ok(());
                }
            }
        };
        let changed = match action {
            Action::Brush(edit) => self.brush(edit)?,
            Action::Rock { centre, radius, add, cube } => match self.rock(centre, radius, add, cube)? {
                Some(changed) => changed,
                None => {
                    // The state is read back first (the undo step is taken again with it).
                    self.owed_edit = Some(action);
                    return Ok(());
                }
            },
            Action::Source { centre } => {
                // One source a click, however long the button is held.
                self.tools.release();
                let mut sources = self.batches.exchange().sources;
                sources.push(Source { region: Shape::Sphere { centre: centre.to_array(), radius: SOURCE_RADIUS }, rate: SOURCE_RATE, velocity: [0.0; 3] });
                self.set_sources(sources)?
            }
        };
        if changed {
            if let Some(before) = before {
                self.history.push(before);
                self.hold_kept = true;
            }
            self.changed = true;
        }
        self.pacing.redraw = true;
        Ok(())
    }

    /// A brush stroke on the GPU (nothing is read back), applied alike to the host's copy of
    /// the mass (outside the rock, as the world applies it), which counts the mass it moved;
    /// returns whether it moved any.
    fn brush(&mut self, edit: Edit) -> AppResult<bool> {
        let size = self.view.size();
        let Some(stroke) = edit.stroke(size) else { return Ok(false) };
        let stroke = stroke.outside_rock(self.batches.world().solid());
        self.batches.brush(&stroke)?;
        let mut edited = self.host.mass.clone();
        let moved = loam_core::cpu::brush::brush_fields(&stroke, size, &mut edited, None);
        self.stats.edit(Moved { poured: moved.poured, dug: moved.dug });
        self.hand_to_view(&edited);
        self.host.heights = Some(HeightField::from_mass(size, &edited, self.batches.world().solid(), ISO));
        self.host.mass = edited;
        Ok(moved.poured + moved.dug > 0)
    }

    /// Rock made (`add`) or cleared in a ball: the world's state is read back, edited (its sand
    /// pushed up out of the new rock, none lost) and written again; the rock is meshed again.
    /// Returns whether the rock changed; `None` in a page while the state is read back.
    fn rock(&mut self, centre: Vec3, radius: f32, add: bool, cube: bool) -> AppResult<Option<bool>> {
        let shape = if cube {
            Shape::Box { min: (centre - radius).to_array(), max: (centre + radius).to_array() }
        } else {
            Shape::Sphere { centre: centre.to_array(), radius }
        };
        let start = Instant::now();
        match self.batches.edit_rock(&shape, add)? {
            RockEdit::Waiting => Ok(None),
            RockEdit::Unchanged => Ok(Some(false)),
            RockEdit::Refused(why) => {
                self.stats.overlay.message = Some(format!("rock: {why}"));
                Ok(Some(false))
            }
            RockEdit::Done { state, dropped_sources } => {
                let edited_ms = start.elapsed().as_secs_f64() * 1e3;
                let (device, queue) = (&self.screen.device, &self.screen.queue);
                self.view.set_rock(device, queue, state.solid());
                log::info!(
                    "rock {} at ({:.1}, {:.1}, {:.1}): {} rock voxels, {} rock triangles; state read back and written in {edited_ms:.1} ms, meshed in {:.1} ms",
                    if add { "made" } else { "cleared" },
                    centre.x,
                    centre.y,
                    centre.z,
                    state.solid().count(),
                    self.view.rock_triangles(),
                    start.elapsed().as_secs_f64() * 1e3 - edited_ms
                );
                self.view.upload(queue, &state.mass);
                self.host.heights = Some(HeightField::from_mass(state.size(), &state.mass, state.solid(), ISO));
                self.host.mass = state.mass;
                self.stats.overlay.sources = self.batches.exchange().sources.len();
                if dropped_sources > 0 {
                    self.stats.overlay.message = Some(format!("the rock buried {dropped_sources} source(s): removed"));
                }
                Ok(Some(true))
            }
        }
    }

    /// Sets the world's sources (its sinks kept); what earlier ones poured stays counted.
    /// Returns whether the world took them.
    fn set_sources(&mut self, sources: Vec<Source>) -> AppResult<bool> {
        let mut exchange = self.batches.exchange();
        exchange.sources = sources;
        let n = exchange.sources.len();
        self.pacing.redraw = true;
        match self.batches.set_exchange(exchange) {
            Ok(()) => {
                self.stats.overlay.sources = n;
                Ok(true)
            }
            Err(e) => {
                self.stats.overlay.message = Some(format!("source: {e}"));
                Ok(false)
            }
        }
    }

    /// The panel's buttons (what changes the world is done between batches, with the changed
    /// settings).
    pub(super) fn act(&mut self, actions: ui::Actions) -> AppResult<()> {
        self.reset |= actions.reset;
        self.clear_sources |= actions.clear_sources;
        if actions.default_drop {
            self.scene = None;
            self.opened = None;
            self.reset = true;
        }
        if actions.step {
            self.settings.paused = true;
            self.batches.single_step();
        }
        if actions.reset_camera {
            self.camera = OrbitCamera::framing(self.view.size());
        }
        if let Some(restore) = actions.recovery {
            self.answer_recovery(restore)?;
        }
        if actions.save {
            self.owe(Owed::Save);
        }
        if actions.load {
            self.ask_load();
        }
        if actions.undo {
            self.owe(Owed::Undo);
        }
        if actions.redo {
            self.owe(Owed::Redo);
        }
        if actions.screenshot {
            self.screenshot = true;
            self.pacing.redraw = true;
        }
        if actions.record {
            self.toggle_recording();
        }
        Ok(())
    }

    /// Load (Ctrl+O, the Load button): the panel's world file natively; in a page the browser
    /// asks for a file, which is loaded once it has been read.
    pub(super) fn ask_load(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        self.load(self.world_path.clone().into());
        #[cfg(target_arch = "wasm32")]
        if let Err(e) = super::super::web::pick_world_file() {
            self.stats.overlay.message = Some(format!("not loaded: {e}"));
        }
    }

    /// Starts a recording (its first frame this step) or stops the one in progress.
    pub(super) fn toggle_recording(&mut self) {
        if let Some(r) = self.recording.take() {
            self.batches.set_step_limit(None);
            self.stats.overlay.message = Some(format!("recorded {} frames in {}", r.frames, r.folder.display()));
            return;
        }
        let steps = self.batches.world().steps();
        match super::super::capture::Recording::start(self.record_every, steps) {
            Ok(r) => {
                self.batches.set_step_limit(Some(r.next_step));
                self.stats.overlay.message = Some(format!("recording into {}", r.folder.display()));
                self.recording = Some(r);
                self.pacing.redraw = true;
            }
            Err(e) => self.stats.overlay.message = Some(format!("cannot record: {}", e.one_line())),
        }
    }

    /// Applies changed settings: new parameters, or a new world for a reset or a new grid size
    /// (between batches). `false` while the world before a new one waits to be read back.
    fn apply_settings(&mut self) -> AppResult<bool> {
        if self.settings == self.applied && !self.reset {
            return Ok(true);
        }
        let params = match self.settings.params() {
            Ok(p) => p,
            Err(e) => {
                self.stats.overlay.message = Some(e);
                return Ok(true);
            }
        };
        self.stats.overlay.message = None;
        let new_grid = self.settings.grid != self.applied.grid;
        if new_grid || self.reset {
            if !self.checkpoint(if new_grid { "new grid" } else { "reset" })? {
                return Ok(false);
            }
            self.reset = false;
            if new_grid {
                // A grid size from the panel: the default drop in it.
                self.scene = None;
                self.opened = None;
            }
            if let Some((name, file)) = self.opened.clone() {
                // A reset after a world file was loaded goes back to that file.
                self.restore(&file)?;
                self.stats.overlay.scene = Some(scene_line(&name, file.state.size()));
                return Ok(true);
            }
            let Opening { name, state, exchange, bodies } = Opening::of(self.scene.as_ref(), self.settings.grid);
            let size_changed = state.size() != self.view.size();
            self.batches.restart(&state, params.clone())?;
            let sources = exchange.sources.len();
            self.batches.set_exchange(exchange)?;
            self.batches.set_bodies(&bodies)?;
            self.grip = None;
            let (device, queue) = (&self.screen.device, &self.screen.queue);
            self.view.restart(device, queue, state.size(), &state.mass)?;
            self.view.set_rock(device, queue, state.solid());
            self.view.set_bodies(device, queue, &bodies);
            self.stats.restart(state.total_mass());
            self.stats.overlay.sources = sources;
            self.stats.overlay.scene = name.map(|n| scene_line(&n, state.size()));
            if size_changed {
                self.camera = OrbitCamera::framing(state.size());
            }
            self.host = HostMass::new(state.mass);
            self.follow_recording(0);
        }
        self.batches.set_params(params, self.settings.max_steps)?;
        self.applied = self.settings.clone();
        Ok(true)
    }
}
