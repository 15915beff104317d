//! The overlay's figures and the statistics behind them: frame and step rates, timings, and the
//! mass with its drift from what the start, the tools' edits and the sources and sinks account
//! for.

use web_time::{Duration, Instant};

use loam_core::units::MASS_ONE;
use loam_core::Exchanged;

use super::batches::Landed;
use super::tools::Moved;

/// How often the statistics are refreshed (and the frame timed), seconds.
pub const READBACK_PERIOD: Duration = Duration::from_millis(500);

/// Live figures for the overlay. One field per figure the panel and the log line show, more
/// than fifteen: they are set at different moments (a batch landing, an edit, a timed frame,
/// the refresh) but read together, row by row, by the panel (`ui.rs`), so grouping them
/// would only lengthen the names it reads.
#[derive(Clone, Debug, Default)]
pub struct Overlay {
    /// Frames drawn per second (over the last readback period): frames are drawn when
    /// something visible changed, or every time the loop wakes when the panel asks.
    pub fps: f64,
    /// Mean time between frames drawn, ms.
    pub frame_ms: f64,
    /// The world is asleep: its last step ran on no brick, and no step is launched until an
    /// edit or new parameters wake it.
    pub asleep: bool,
    /// Bricks the last batch's last step ran on.
    pub active_bricks: u32,
    /// Simulation steps per second of wall time.
    pub steps_per_s: f64,
    /// GPU time per pass of the last timed batch, ms, by label.
    pub passes_ms: Vec<(&'static str, f64)>,
    /// GPU time of one step (sum of its passes), ms.
    pub step_ms: f64,
    /// GPU time of one surface extraction on the last timed frame (sum of its passes), ms; 0
    /// when the window's device has no timestamps.
    pub surface_ms: f64,
    /// Wall time of drawing the last timed frame (3D + egui), submit to GPU idle, ms.
    pub submit_to_idle_ms: f64,
    /// Wall time of one step (launch to landing of a batch, per step), ms.
    pub step_wall_ms: f64,
    /// Wall time of one surface extraction on the last timed frame, ms.
    pub surface_wall_ms: f64,
    /// Host time of the last statistics (mass sums, height field), ms.
    pub readback_ms: f64,
    /// Total mass, voxels.
    pub mass: f64,
    /// Total mass, units.
    pub mass_units: u64,
    /// Mass at the start, units.
    pub start_units: u64,
    /// Mass the tools poured since the start, units.
    pub poured_units: u64,
    /// Mass the tools dug since the start, units.
    pub dug_units: u64,
    /// Mass the sources poured and the sinks drained since the start, units, as of the mass
    /// the host holds.
    pub exchanged: Exchanged,
    /// Sources the world has now.
    pub sources: usize,
    /// The scene and its grid, when one was opened.
    pub scene: Option<String>,
    /// Voxels above capacity.
    pub overflowed: u64,
    /// Triangles drawn of the sand's surface.
    pub triangles: u32,
    /// Triangles drawn of the rock's (0 without rock).
    pub rock_triangles: u32,
    /// Edits that can be undone.
    pub undo: usize,
    /// Steps run.
    pub steps: u64,
    /// The adapter.
    pub adapter: String,
    /// Whether GPU timestamps are available.
    pub timestamps: bool,
    /// A message for the user (bad setting).
    pub message: Option<String>,
}

impl Overlay {
    /// Mass expected from the start, the tools' edits and the sources and sinks: start +
    /// poured − dug + sources' poured − sinks' drained, units.
    pub fn expected_units(&self) -> i128 {
        self.start_units as i128 + self.poured_units as i128 - self.dug_units as i128 + self.exchanged.poured as i128
            - self.exchanged.drained as i128
    }

    /// Measured minus expected mass, units (0: mass is conserved and the tools count exactly).
    pub fn drift_units(&self) -> i128 {
        self.mass_units as i128 - self.expected_units()
    }
}

/// The figures collected between two refreshes, and the overlay they make.
#[derive(Debug)]
pub struct Stats {
    /// What the panel shows.
    pub overlay: Overlay,
    frames: u32,
    steps: u64,
    last_refresh: Instant,
    /// The tools' and the exchange's account as of the host's mass now: shown with that mass,
    /// on the refresh, so that the drift line never reads a mass and an account of different
    /// moments.
    poured: u64,
    dug: u64,
    exchanged: Exchanged,
    /// What the world's sources and sinks had moved when the account started.
    exchanged_before: Exchanged,
}

impl Stats {
    /// Statistics for a world that starts with `start_units` of mass.
    pub fn new(adapter: String, timestamps: bool, start_units: u64) -> Self {
        let overlay = Overlay { adapter, timestamps, start_units, ..Default::default() };
        Self { overlay, frames: 0, steps: 0, last_refresh: refresh_due_now(), poured: 0, dug: 0, exchanged: Exchanged::default(), exchanged_before: Exchanged::default() }
    }

    /// A new world (reset or new grid): the mass account starts again, the timings stay.
    pub fn restart(&mut self, start_units: u64) {
        self.restart_from(start_units, Exchanged::default());
    }

    /// A world that goes on from a file (a load, an undo): the account starts again from its
    /// mass, and what its sources and sinks had moved before (`before`) is not counted again.
    pub fn restart_from(&mut self, start_units: u64, before: Exchanged) {
        let o = &mut self.overlay;
        (o.start_units, o.poured_units, o.dug_units, o.exchanged) = (start_units, 0, 0, Exchanged::default());
        (self.poured, self.dug, self.exchanged, self.exchanged_before) = (0, 0, Exchanged::default(), before);
        self.last_refresh = refresh_due_now();
    }

    /// Whether this frame is the timed one that refreshes the figures.
    pub fn due(&self) -> bool {
        self.last_refresh.elapsed() >= READBACK_PERIOD
    }

    /// When the next timed frame is due.
    pub fn next_due(&self) -> Instant {
        self.last_refresh + READBACK_PERIOD
    }

    /// Counts a frame.
    pub fn frame(&mut self) {
        self.frames += 1;
    }

    /// Counts what an edit moved (shown from the next refresh).
    pub fn edit(&mut self, moved: Moved) {
        self.poured += moved.poured;
        self.dug += moved.dug;
    }

    /// Counts a batch of steps that landed, with its timings; `step_wall_ms` is the smoothed
    /// wall time of one step.
    pub fn batch(&mut self, landed: &Landed, step_wall_ms: f64) {
        self.steps += landed.steps as u64;
        let n = landed.steps.max(1) as f64;
        let (now, before) = (landed.exchanged, self.exchanged_before);
        self.exchanged = Exchanged { poured: now.poured.saturating_sub(before.poured), drained: now.drained.saturating_sub(before.drained) };
        let o = &mut self.overlay;
        o.step_wall_ms = step_wall_ms;
        o.active_bricks = landed.active_bricks;
        if let Some(passes) = &landed.passes_ms {
            o.step_ms = passes.iter().map(|(_, ms)| ms).sum::<f64>() / n;
            o.passes_ms = passes.iter().map(|(l, ms)| (*l, ms / n)).collect();
        }
    }

    /// Refreshes the figures from the latest mass, the steps run and the triangles drawn, and
    /// logs them; the host time of the statistics is counted from `host_start`.
    pub fn refresh(&mut self, mass: &[u32], steps: u64, triangles: u32, host_start: Instant) {
        let elapsed = self.last_refresh.elapsed().as_secs_f64().max(1e-6);
        let o = &mut self.overlay;
        o.mass_units = mass.iter().map(|&m| m as u64).sum();
        (o.poured_units, o.dug_units, o.exchanged) = (self.poured, self.dug, self.exchanged);
        o.mass = o.mass_units as f64 / MASS_ONE as f64;
        o.overflowed = mass.iter().filter(|&&m| m > MASS_ONE).count() as u64;
        o.fps = self.frames as f64 / elapsed;
        o.frame_ms = 1e3 / o.fps.max(1e-6);
        o.steps_per_s = self.steps as f64 / elapsed;
        o.triangles = triangles;
        o.steps = steps;
        o.readback_ms = host_start.elapsed().as_secs_f64() * 1e3;
        log::info!(
            "fps {:.1} | frame {:.1} ms | {} ({} bricks) | step {:.1} ms wall, {:.1} ms timestamps ({:.2} steps/s) | surface {:.1} ms wall, {:.1} ms timestamps | draw {:.1} ms wall | readback {:.1} ms | mass {:.3} voxels (drift {} units; poured {}, dug {}, sources {}, sinks {}) | overflowed {} | {} triangles",
            o.fps,
            o.frame_ms,
            if o.asleep { "asleep" } else { "awake" },
            o.active_bricks,
            o.step_wall_ms,
            o.step_ms,
            o.steps_per_s,
            o.surface_wall_ms,
            o.surface_ms,
            o.submit_to_idle_ms,
            o.readback_ms,
            o.mass,
            o.drift_units(),
            o.poured_units,
            o.dug_units,
            o.exchanged.poured,
            o.exchanged.drained,
            o.overflowed,
            o.triangles
        );
        #[cfg(target_arch = "wasm32")]
        super::web::set_status(&o.status_line());
        self.frames = 0;
        self.steps = 0;
        self.last_refresh = Instant::now();
    }
}

/// A last refresh that makes the next one due at once (a page's clock starts near 0, so it
/// cannot always go back a whole period).
fn refresh_due_now() -> Instant {
    let now = Instant::now();
    now.checked_sub(READBACK_PERIOD).unwrap_or(now)
}

impl Overlay {
    /// The page's status line (web.rs's `#status`), which scripts read: `key=value` fields
    /// separated by ` | `.
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    pub fn status_line(&self) -> String {
        format!(
            "adapter={} | steps={} | steps/s={:.1} | fps={:.1} | drift={} | mass={:.3} | units={} | bricks={} | triangles={} | rock={} | undo={} | message={}",
            self.adapter,
            self.steps,
            self.steps_per_s,
            self.fps,
            self.drift_units(),
            self.mass,
            self.mass_units,
            self.active_bricks,
            self.triangles,
            self.rock_triangles,
            self.undo,
            // The message last: a script reads it to the end of the line.
            self.message.as_deref().unwrap_or("").replace('\n', " ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pages_status_line_names_what_a_script_reads() {
        let mut s = Stats::new("SwiftShader (BrowserWebGpu)".into(), false, 1200);
        s.refresh(&[700, 500], 42, 10, Instant::now());
        s.overlay.message = Some("saved a.loam".into());
        let line = s.overlay.status_line();
        for field in ["adapter=SwiftShader (BrowserWebGpu)", "steps=42", "drift=0", "units=1200", "triangles=10", "rock=0", "undo=0", "steps/s=", "fps="] {
            assert!(line.contains(field), "{line}: {field}");
        }
        assert!(line.ends_with(" | message=saved a.loam"), "{line}");
    }

    #[test]
    fn the_drift_is_measured_minus_start_plus_poured_minus_dug() {
        let mut s = Stats::new("test".into(), false, 1000);
        s.edit(Moved { poured: 300, dug: 0 });
        s.edit(Moved { poured: 0, dug: 100 });
        // Shown with the mass they go with, on the refresh.
        assert_eq!(s.overlay.expected_units(), 1000);
        s.refresh(&[700, 500], 0, 0, Instant::now());
        assert_eq!(s.overlay.expected_units(), 1200);
        assert_eq!((s.overlay.mass_units, s.overlay.drift_units()), (1200, 0));
        s.refresh(&[700, 501], 0, 0, Instant::now());
        assert_eq!(s.overlay.drift_units(), 1);
        // Sources and sinks count like the tools: 1200 + 50 - 20.
        s.exchanged = Exchanged { poured: 50, drained: 20 };
        s.refresh(&[700, 530], 0, 0, Instant::now());
        assert_eq!((s.overlay.expected_units(), s.overlay.drift_units()), (1230, 0));
        s.restart(1230);
        assert_eq!((s.overlay.poured_units, s.overlay.dug_units, s.overlay.exchanged, s.overlay.drift_units()), (0, 0, Exchanged::default(), 0));
    }
}
