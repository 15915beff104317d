//! The sandbox's autosave: the world is written to `autosave.loam` every
//! [`AUTOSAVE_PERIOD`] while it changes, and when the window closes. A lock file beside it
//! holds the running sandbox's process id and is removed on a clean exit, so a sandbox that
//! starts and finds the lock of a process that is gone knows the last one crashed or was
//! killed, and offers to restore its autosave.
//!
//! The folder is `$LOAM_AUTOSAVE_DIR`, else `$XDG_STATE_HOME/loam`, else
//! `~/.local/state/loam`.
//!
//! In a page the autosave is kept in the browser's local storage for the page's origin (see
//! `web::store_autosave`), every period while the world changes. A page cannot read the world
//! back as it closes, so it is not written then, and there is no lock: a page that opens and
//! finds an autosave offers to restore it.

use std::path::{Path, PathBuf};
#[cfg(not(target_arch = "wasm32"))]
use std::time::SystemTime;

use web_time::{Duration, Instant};

/// How often a changing world is autosaved.
pub const AUTOSAVE_PERIOD: Duration = Duration::from_secs(60);

/// The autosave's folder (see the module's documentation).
pub fn folder() -> PathBuf {
    // A page has no files (and std's temp_dir panics there): Autosave::start turns it off.
    if cfg!(target_arch = "wasm32") {
        return PathBuf::new();
    }
    if let Some(d) = std::env::var_os("LOAM_AUTOSAVE_DIR").filter(|d| !d.is_empty()) {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_STATE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("loam");
    }
    match std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        Some(h) => PathBuf::from(h).join(".local/state/loam"),
        None => std::env::temp_dir().join("loam"),
    }
}

/// An autosave left by a sandbox that did not exit cleanly.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovery {
    /// The autosave.
    pub path: PathBuf,
    /// How long ago it was written.
    pub age: Duration,
}

/// The running sandbox's autosave.
#[derive(Debug)]
pub struct Autosave {
    folder: PathBuf,
    /// When it was last written (or the sandbox started).
    last: Instant,
    /// Whether the lock is ours (another sandbox running holds it otherwise).
    locked: bool,
}

fn alive(pid: u32) -> bool {
    // Linux and the BSDs with procfs; elsewhere a stale lock is taken as a crash, which only
    // offers a restore that can be declined.
    Path::new("/proc").join(pid.to_string()).exists()
}

impl Autosave {
    /// Starts the autosave in `folder`: the autosave a crashed sandbox left, if any, and the
    /// lock taken. A folder that cannot be made leaves autosave off (`None`, with why).
    pub fn start(folder: PathBuf) -> (Option<Self>, Option<Recovery>, Option<String>) {
        #[cfg(target_arch = "wasm32")]
        {
            let recovery = super::web::stored_autosave_age().map(|age| Recovery { path: PathBuf::from(super::web::AUTOSAVE_PLACE), age });
            (Some(Self { folder, last: Instant::now(), locked: false }), recovery, None)
        }
        #[cfg(not(target_arch = "wasm32"))]
        Self::start_in(folder)
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn start_in(folder: PathBuf) -> (Option<Self>, Option<Recovery>, Option<String>) {
        if let Err(e) = std::fs::create_dir_all(&folder) {
            return (None, None, Some(format!("autosave off: cannot make {}: {e}", folder.display())));
        }
        let lock = folder.join("autosave.lock");
        let holder = std::fs::read_to_string(&lock).ok().and_then(|t| t.trim().parse::<u32>().ok());
        let other_running = holder.is_some_and(|pid| pid != std::process::id() && alive(pid));
        let save = folder.join("autosave.loam");
        let recovery = match (holder, other_running) {
            (Some(_), false) => std::fs::metadata(&save).ok().and_then(|m| m.modified().ok()).map(|t| Recovery {
                path: save.clone(),
                age: SystemTime::now().duration_since(t).unwrap_or_default(),
            }),
            _ => None,
        };
        let locked = !other_running && std::fs::write(&lock, std::process::id().to_string()).is_ok();
        let note = other_running.then(|| format!("autosave off: another sandbox (process {}) is saving to {}", holder.unwrap_or(0), folder.display()));
        let this = locked.then(|| Self { folder, last: Instant::now(), locked });
        (this, recovery, note)
    }

    /// The autosave's path (in a page, where it is kept).
    pub fn path(&self) -> PathBuf {
        #[cfg(target_arch = "wasm32")]
        return PathBuf::from(super::web::AUTOSAVE_PLACE);
        #[cfg(not(target_arch = "wasm32"))]
        self.folder.join("autosave.loam")
    }

    /// Whether an autosave is due at `now` (a period since the last).
    pub fn due(&self, now: Instant) -> bool {
        now.duration_since(self.last) >= AUTOSAVE_PERIOD
    }

    /// Writes `bytes` (a world file) as the autosave, atomically.
    pub fn write(&mut self, bytes: &[u8]) -> Result<PathBuf, String> {
        self.last = Instant::now();
        let path = self.path();
        #[cfg(target_arch = "wasm32")]
        super::web::store_autosave(bytes)?;
        #[cfg(not(target_arch = "wasm32"))]
        crate::files::write_atomic(&path, bytes).map_err(|e| e.one_line())?;
        Ok(path)
    }

    /// A clean exit: the lock goes, so the next sandbox offers no restore.
    pub fn finish(self) {
        if self.locked {
            let _ = std::fs::remove_file(self.folder.join("autosave.lock"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("loam-autosave-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_lock_left_by_a_process_that_is_gone_offers_the_autosave_and_a_clean_exit_offers_none() {
        let d = scratch("crash");
        let (a, recovery, note) = Autosave::start(d.clone());
        let mut a = a.expect("autosave on");
        assert_eq!((recovery, note), (None, None), "a first start offers nothing");
        a.write(b"world").unwrap();
        // A crash: the lock stays, naming a process that no longer runs.
        std::fs::write(d.join("autosave.lock"), "4000000000").unwrap();
        drop(a);
        let (a, recovery, _) = Autosave::start(d.clone());
        let r = recovery.expect("a crash offers the autosave");
        assert_eq!(std::fs::read(&r.path).unwrap(), b"world");
        a.expect("autosave on").finish();
        assert!(!d.join("autosave.lock").exists());
        let (a, recovery, _) = Autosave::start(d.clone());
        assert_eq!(recovery, None, "after a clean exit nothing is offered");
        a.unwrap().finish();
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_lock_held_by_a_running_sandbox_leaves_autosave_off() {
        let d = scratch("busy");
        std::fs::create_dir_all(&d).unwrap();
        // This test's own parent process stands for another running sandbox.
        let other = std::os::unix::process::parent_id();
        std::fs::write(d.join("autosave.lock"), other.to_string()).unwrap();
        let (a, recovery, note) = Autosave::start(d.clone());
        assert!(a.is_none() && recovery.is_none());
        assert!(note.unwrap().contains("another sandbox"));
        std::fs::remove_dir_all(&d).unwrap();
    }
}
