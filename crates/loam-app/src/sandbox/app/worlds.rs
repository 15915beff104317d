//! Keeping worlds and going back to them: the world before each edit for undo and redo, saving
//! and loading world files (Ctrl+S, Ctrl+O, a file dropped on the window or given on the
//! command line), the autosave and its restore after a crash, and a clean exit.

use std::path::{Path, PathBuf};
use web_time::Instant;

use loam_core::WorldFile;
use loam_render::OrbitCamera;
use winit::event_loop::ActiveEventLoop;

use super::super::history::Snapshot;
use super::stepping::HostMass;
use super::{scene_line, Running};
use crate::error::AppResult;

/// The name a world loaded from `path` shows in the panel.
fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
}

impl Running {
    /// The world as it stands (the batch in flight landed first, its mass shown).
    fn world_file(&mut self) -> AppResult<WorldFile> {
        let (file, landed) = self.batches.snapshot()?;
        if let Some(landed) = landed {
            self.land(landed);
        }
        Ok(file)
    }

    /// Keeps the world before an edit (`what`) for undo.
    pub(super) fn checkpoint(&mut self, what: &'static str) -> AppResult<()> {
        // A snapshot reads the world back, waiting for it: no undo in a browser (yet).
        if cfg!(target_arch = "wasm32") {
            self.changed = true;
            return Ok(());
        }
        let before = self.snapshot(what)?;
        self.history.push(before);
        self.changed = true;
        Ok(())
    }

    /// The world as it stands, as an undo step for the edit `what` (kept once it changed something).
    pub(super) fn snapshot(&mut self, what: &'static str) -> AppResult<Snapshot> {
        Ok(Snapshot { what, bytes: self.world_file()?.to_bytes() })
    }

    /// Goes back to the world before the last edit (Ctrl+Z).
    pub(super) fn undo(&mut self) -> AppResult<()> {
        self.travel(true)
    }

    /// Goes forward to the world the last undo left (Ctrl+Y, Ctrl+Shift+Z).
    pub(super) fn redo(&mut self) -> AppResult<()> {
        self.travel(false)
    }

    /// Loads the world an undo (`back`) or a redo goes to, keeping the world now for the way
    /// back.
    fn travel(&mut self, back: bool) -> AppResult<()> {
        let (left, verb) = if back { (self.history.undo_len(), "undo") } else { (self.history.redo_len(), "redo") };
        if left == 0 {
            self.stats.overlay.message = Some(format!("nothing to {verb}"));
            return Ok(());
        }
        let now = Snapshot { what: "", bytes: self.world_file()?.to_bytes() };
        let to = if back { self.history.undo(now) } else { self.history.redo(now) }.expect("checked above");
        self.restore(&WorldFile::from_bytes(&to.bytes)?)?;
        // A button still held edits the world undone to: its next edit is kept for undo again.
        self.hold_kept = false;
        self.stats.overlay.message = Some(format!("{} {}", if back { "undid" } else { "redid" }, to.what));
        Ok(())
    }

    /// Runs `file`'s world from here on: the simulation, the view, the mass account and the
    /// panel's parameters. An error once the simulation has taken the world (the view's
    /// device failing) ends the sandbox rather than leave the two apart.
    pub(super) fn restore(&mut self, file: &WorldFile) -> AppResult<()> {
        self.batches.load(file)?;
        self.show(file)
    }

    /// The view, the account and the panel follow `file`'s world, which the simulation now runs.
    fn show(&mut self, file: &WorldFile) -> AppResult<()> {
        let state = &file.state;
        let size_changed = state.size() != self.view.size();
        let (device, queue) = (&self.screen.device, &self.screen.queue);
        self.view.restart(device, queue, state.size(), &state.mass)?;
        self.view.set_rock(device, queue, state.solid());
        self.view.set_bodies(device, queue, &file.bodies);
        self.grip = None;
        self.stats.restart_from(state.total_mass(), file.exchanged);
        self.stats.overlay.sources = file.exchange.sources.len();
        self.settings.take_params(&file.params);
        // The panel's grid follows a cube it offers, so that a reset after undoing a new grid
        // stays in the grid on screen.
        let [x, y, z] = state.size();
        if x == y && y == z && super::super::GRID_SIZES.contains(&x) {
            self.settings.grid = x;
        }
        self.batches.set_params(file.params.clone(), self.settings.max_steps)?;
        if size_changed {
            self.camera = OrbitCamera::framing(state.size());
        }
        self.follow_recording(file.steps);
        self.applied = self.settings.clone();
        self.host = HostMass::new(state.mass.clone());
        self.pacing.redraw = true;
        Ok(())
    }

    /// Saves the world to `path` (Ctrl+S, the Save button).
    pub(super) fn save(&mut self, path: PathBuf) -> AppResult<()> {
        let file = self.world_file()?;
        let bytes = file.to_bytes();
        self.stats.overlay.message = Some(match crate::files::write_atomic(&path, &bytes) {
            Ok(()) => format!("saved {} ({} KiB, step {})", path.display(), bytes.len().div_ceil(1024), file.steps),
            Err(e) => format!("not saved: {}", e.one_line()),
        });
        Ok(())
    }

    /// Loads the world file at `path` (Ctrl+O, the Load button, a file dropped on the window):
    /// the world before it is kept for undo, and Reset goes back to the file. A file that is not
    /// a world this Loam loads changes nothing and says why.
    pub(super) fn load(&mut self, path: PathBuf) -> AppResult<()> {
        let file = match WorldFile::read(&path) {
            Ok(f) => f,
            Err(e) => {
                self.stats.overlay.message = Some(format!("not loaded: {e}"));
                return Ok(());
            }
        };
        // The world before it is kept only once the file's world could be made: a refused load
        // changes nothing, the undo history included.
        let before = self.snapshot("load")?;
        if let Err(e) = self.batches.load(&file) {
            self.stats.overlay.message = Some(format!("not loaded: {}", e.one_line()));
            return Ok(());
        }
        self.history.push(before);
        self.changed = true;
        self.show(&file)?;
        let name = file_name(&path);
        self.stats.overlay.scene = Some(scene_line(&name, file.state.size()));
        self.stats.overlay.message = Some(format!("loaded {} (step {})", path.display(), file.steps));
        self.world_path = path.display().to_string();
        self.opened = Some((name, file));
        self.scene = None;
        Ok(())
    }

    /// Writes the autosave when one is due and the world changed since the last, between
    /// batches (never while a restore is offered: that would overwrite what it offers).
    pub(super) fn autosave_tick(&mut self, now: Instant) -> AppResult<()> {
        let due = self.autosave.as_ref().is_some_and(|a| a.due(now));
        if due && self.changed && self.recovery.is_none() && self.batches.idle() {
            self.write_autosave()?;
        }
        Ok(())
    }

    fn write_autosave(&mut self) -> AppResult<()> {
        let bytes = self.world_file()?.to_bytes();
        if let Some(a) = self.autosave.as_mut() {
            match a.write(&bytes) {
                Ok(path) => log::info!("autosaved {} ({} KiB)", path.display(), bytes.len().div_ceil(1024)),
                Err(e) => self.stats.overlay.message = Some(format!("autosave failed: {e}")),
            }
        }
        self.changed = false;
        Ok(())
    }

    /// The answer to the restore offered after a crash: the autosave loaded, or left alone.
    pub(super) fn answer_recovery(&mut self, restore: bool) -> AppResult<()> {
        let Some(r) = self.recovery.take() else { return Ok(()) };
        if restore {
            self.load(r.path)?;
        }
        Ok(())
    }

    /// Closes the sandbox: the autosave written and its lock released (a clean exit offers no
    /// restore next time). With the restore offer unanswered, neither: the next sandbox offers
    /// it again.
    pub(super) fn quit(&mut self, event_loop: &ActiveEventLoop) -> AppResult<()> {
        if self.recovery.is_none() {
            if self.autosave.is_some() {
                self.write_autosave()?;
            }
            if let Some(a) = self.autosave.take() {
                a.finish();
            }
        }
        event_loop.exit();
        Ok(())
    }

    /// A recording goes on from step `steps` (a world loaded, undone or reset): its next frame
    /// there, and the batches held at it.
    pub(super) fn follow_recording(&mut self, steps: u64) {
        if let Some(r) = &mut self.recording {
            r.next_step = steps;
            self.batches.set_step_limit(Some(steps));
        }
    }
}
