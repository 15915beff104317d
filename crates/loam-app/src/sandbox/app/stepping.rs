//! The simulation's side of a tick: the batch that landed is collected, the held tool edits
//! the world between batches, the due steps are launched; the panel's buttons and changed
//! settings are applied. Each batch and edit brings the mass to the host's copy and to the view
//! (see [`Handoff`](super::super::handoff::Handoff)).

use std::time::Instant;

use loam_render::OrbitCamera;

use super::super::batches::Landed;
use super::super::pick::HeightField;
use super::super::tools::{Brush, Moved};
use super::super::view::ISO;
use super::super::{default_scene, ui};
use super::Running;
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
    /// Collects the batch in flight when it landed; between batches, applies the held tool's
    /// edit; then launches the steps the fixed step asks for.
    pub(super) fn simulate(&mut self, frame_s: f64) -> AppResult<()> {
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
        self.pacing.redraw |= self.hand_to_view(&landed.mass);
        self.host.mass = landed.mass;
    }

    /// Brings the view from the host's mass to `new`, the world's mass now (before the next
    /// batch is launched); returns whether a block changed.
    fn hand_to_view(&mut self, new: &[u32]) -> bool {
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        self.handoff.update(&mut self.view, device, queue, self.batches.world(), &self.host.mass, new)
    }

    /// The held tool's edit, when one is owed: a brush stroke on the GPU (nothing is read
    /// back), applied alike to the host's copy of the mass, which counts the mass it moved.
    fn use_tool(&mut self) -> AppResult<()> {
        let s = &self.settings;
        let brush = Brush { tool: s.tool, radius: s.brush_radius, strength: s.brush_amount };
        let hit = if self.egui.ctx.egui_wants_pointer_input() { None } else { self.pointer.hover };
        let size = self.view.size();
        let Some(edit) = self.tools.tick(Instant::now(), brush, hit, size[1]) else { return Ok(()) };
        let Some(stroke) = edit.stroke(size) else { return Ok(()) };
        self.batches.brush(&stroke)?;
        let mut edited = self.host.mass.clone();
        let moved = loam_core::cpu::brush::brush_fields(&stroke, size, &mut edited, None);
        self.stats.edit(Moved { poured: moved.poured, dug: moved.dug });
        self.hand_to_view(&edited);
        self.host.heights = Some(HeightField::from_mass(size, &edited, ISO));
        self.host.mass = edited;
        self.pacing.redraw = true;
        Ok(())
    }

    /// The panel's buttons, then its changed settings.
    pub(super) fn act(&mut self, actions: ui::Actions) -> AppResult<()> {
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
            self.view.restart(&self.screen.device, &self.screen.queue, state.size(), &state.mass)?;
            self.stats.restart(state.total_mass());
            if new_grid {
                self.camera = OrbitCamera::framing(state.size());
            }
            self.host = HostMass::new(state.mass);
        }
        self.batches.set_params(params, self.settings.max_steps)?;
        self.applied = self.settings.clone();
        Ok(())
    }
}
