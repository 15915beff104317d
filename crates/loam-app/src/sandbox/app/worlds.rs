//! Keeping worlds and going back to them: the world before each edit for undo and redo, saving
//! and loading world files (Ctrl+S, Ctrl+O, a file dropped on the window or given on the
//! command line), the autosave and its restore after a crash, and a clean exit.
//!
//! Each reads the whole world back. Natively that waits for the GPU; a page cannot wait, so
//! there they are owed: asked for, then done on a later tick between batches, once the world's
//! state has been read back (the batches are held meanwhile, in the order they were asked).
//! In a page a world is saved as a download and loaded from a file the user picks.

use std::collections::VecDeque;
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

/// An action on the whole world, owed until the world has been read back.
#[derive(Debug)]
pub(super) enum Owed {
    /// Save the world to the panel's world file (in a page: download it under that name).
    Save,
    /// Load this world file, read from the file named `shown`.
    Load { shown: String, file: Box<WorldFile> },
    /// Go back to the world before the last edit.
    Undo,
    /// Go forward to the world the last undo left.
    Redo,
}

/// The actions owed, in the order they were asked.
pub(super) type OwedActions = VecDeque<Owed>;

impl Running {
    /// The world as it stands (the batch in flight landed first, its mass shown); `None` in a
    /// page until it has been read back (ask again on a later tick).
    fn world_file(&mut self) -> AppResult<Option<WorldFile>> {
        let (file, landed) = self.batches.snapshot()?;
        if let Some(landed) = landed {
            self.land(landed);
        }
        Ok(file)
    }

    /// Keeps the world before an edit (`what`) for undo; `false` in a page until the world has
    /// been read back (the edit waits for it: ask again on a later tick).
    pub(super) fn checkpoint(&mut self, what: &'static str) -> AppResult<bool> {
        let Some(before) = self.snapshot(what)? else { return Ok(false) };
        self.history.push(before);
        self.changed = true;
        Ok(true)
    }

    /// The world as it stands, as an undo step for the edit `what` (kept once it changed
    /// something); `None` in a page until the world has been read back.
    pub(super) fn snapshot(&mut self, what: &'static str) -> AppResult<Option<Snapshot>> {
        Ok(self.world_file()?.map(|file| Snapshot { what, bytes: file.to_bytes() }))
    }

    /// Asks for `action` (done between batches, in the order asked).
    pub(super) fn owe(&mut self, action: Owed) {
        self.owed.push_back(action);
        self.pacing.redraw = true;
    }

    /// Does the owed actions in order, between batches; `false` while the first still waits for
    /// the world to be read back (the later ones wait with it).
    pub(super) fn pay_owed(&mut self) -> AppResult<bool> {
        while let Some(action) = self.owed.pop_front() {
            let done = match &action {
                Owed::Save => self.save()?,
                Owed::Load { shown, file } => self.load_world(shown, file)?,
                Owed::Undo => self.travel(true)?,
                Owed::Redo => self.travel(false)?,
            };
            if !done {
                self.owed.push_front(action);
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Whether something waits for the world to be read back (the loop keeps ticking).
    pub(super) fn waiting(&self) -> bool {
        !self.owed.is_empty() || self.batches.reading()
    }

    /// Loads the world an undo (`back`) or a redo goes to, keeping the world now for the way
    /// back; `false` in a page until the world now has been read back.
    fn travel(&mut self, back: bool) -> AppResult<bool> {
        let (left, verb) = if back { (self.history.undo_len(), "undo") } else { (self.history.redo_len(), "redo") };
        if left == 0 {
            self.stats.overlay.message = Some(format!("nothing to {verb}"));
            return Ok(true);
        }
        let Some(now) = self.snapshot("")? else { return Ok(false) };
        let to = if back { self.history.undo(now) } else { self.history.redo(now) }.expect("checked above");
        self.restore(&WorldFile::from_bytes(&to.bytes)?)?;
        // A button still held edits the world undone to: its next edit is kept for undo again.
        self.hold_kept = false;
        self.stats.overlay.message = Some(format!("{} {}", if back { "undid" } else { "redid" }, to.what));
        Ok(true)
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

    /// Saves the world to the panel's world file (Ctrl+S, the Save button); in a page the
    /// browser downloads it under that file's name. `false` in a page until the world has been
    /// read back.
    fn save(&mut self) -> AppResult<bool> {
        let Some(file) = self.world_file()? else { return Ok(false) };
        let bytes = file.to_bytes();
        let path = PathBuf::from(&self.world_path);
        #[cfg(not(target_arch = "wasm32"))]
        let written = crate::files::write_atomic(&path, &bytes).map(|()| path.display().to_string()).map_err(|e| e.one_line());
        #[cfg(target_arch = "wasm32")]
        let written = {
            let name = file_name(&path);
            super::super::web::download(&name, &bytes, "application/octet-stream").map(|()| format!("{name} (downloaded)"))
        };
        self.stats.overlay.message = Some(match written {
            Ok(to) => format!("saved {to} ({} KiB, step {})", bytes.len().div_ceil(1024), file.steps),
            Err(e) => format!("not saved: {e}"),
        });
        Ok(true)
    }

    /// Asks to load the world file at `path` (Ctrl+O, the Load button, a file dropped on the
    /// window, the autosave restored). A file that is not a world this Loam loads changes
    /// nothing and says why.
    pub(super) fn load(&mut self, path: PathBuf) {
        match WorldFile::read(&path) {
            Ok(file) => self.owe(Owed::Load { shown: path.display().to_string(), file: Box::new(file) }),
            Err(e) => self.stats.overlay.message = Some(format!("not loaded: {e}")),
        }
    }

    /// Asks to load a world file's bytes, read from the file named `shown` (in a page: the file
    /// the user picked).
    #[cfg(target_arch = "wasm32")]
    pub(super) fn load_bytes(&mut self, shown: String, bytes: &[u8]) {
        match WorldFile::from_bytes(bytes) {
            Ok(file) => self.owe(Owed::Load { shown, file: Box::new(file) }),
            Err(e) => self.stats.overlay.message = Some(format!("not loaded: {shown}: {e}")),
        }
    }

    /// Loads `file`, read from `shown`: the world before it is kept for undo, and Reset goes
    /// back to the file. `false` in a page until the world now has been read back.
    fn load_world(&mut self, shown: &str, file: &WorldFile) -> AppResult<bool> {
        // The world before it is kept only once the file's world could be made: a refused load
        // changes nothing, the undo history included.
        let Some(before) = self.snapshot("load")? else { return Ok(false) };
        if let Err(e) = self.batches.load(file) {
            self.stats.overlay.message = Some(format!("not loaded: {}", e.one_line()));
            return Ok(true);
        }
        self.history.push(before);
        self.changed = true;
        self.show(file)?;
        let name = file_name(Path::new(shown));
        self.stats.overlay.scene = Some(scene_line(&name, file.state.size()));
        self.stats.overlay.message = Some(format!("loaded {shown} (step {})", file.steps));
        self.world_path = shown.to_string();
        self.opened = Some((name, file.clone()));
        self.scene = None;
        Ok(true)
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
        // In a page the world is read back first: written on a later tick (still due).
        let Some(file) = self.world_file()? else { return Ok(()) };
        let bytes = file.to_bytes();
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
        if !restore {
            return Ok(());
        }
        // A page's autosave is in its storage, which has no file names: shown (and saved again)
        // as autosave.loam.
        #[cfg(target_arch = "wasm32")]
        match super::super::web::stored_autosave() {
            Some(bytes) => self.load_bytes("autosave.loam".into(), &bytes),
            None => self.stats.overlay.message = Some(format!("not loaded: the autosave is gone from {}", r.path.display())),
        }
        #[cfg(not(target_arch = "wasm32"))]
        self.load(r.path);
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
