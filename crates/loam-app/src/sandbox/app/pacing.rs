//! When a frame is drawn and when the event loop wakes: frames when something visible changed
//! (or egui, the panel's figures or the every-frame switch ask), spaced out on a software
//! adapter while steps run; wake-ups on a short tick while the world moves, otherwise at the
//! next repaint egui or the figures need.

use web_time::{Duration, Instant};

/// How often the event loop wakes while the simulation runs or a tool is held, to collect and
/// launch batches (a tick only polls: it never waits for the GPU).
const TICK: Duration = Duration::from_millis(4);
/// The turntable's turn rate, radians per second (a turn in 30 s).
pub const TURNTABLE_RAD_PER_S: f32 = std::f32::consts::TAU / 30.0;
/// While steps run and a frame costs more than [`COSTLY_DRAW_MS`] to draw (a software
/// adapter: frames and steps share the CPU cores), frames are at least this far apart, so
/// that orbiting keeps 30 fps and the steps get the rest (lavapipe, orbiting the falling
/// ball: 42 fps drawn left it 5.6-7.6 steps/s).
const MIN_FRAME_INTERVAL_WHILE_STEPPING: Duration = Duration::from_millis(31);
/// See [`MIN_FRAME_INTERVAL_WHILE_STEPPING`]; a hardware GPU draws a frame in well under this.
pub const COSTLY_DRAW_MS: f64 = 8.0;

/// The loop's clock: the last tick and frame, and what asks for the next frame.
pub struct Pacing {
    last_tick: Instant,
    /// Something visible changed since the last frame.
    pub redraw: bool,
    /// When egui asked to be drawn again (an animation, a tooltip), if it did.
    egui_repaint_at: Option<Instant>,
    /// When the last frame was drawn.
    last_frame: Instant,
}

impl Pacing {
    /// A clock whose first frame is due at once.
    pub fn new() -> Self {
        Self { last_tick: Instant::now(), redraw: true, egui_repaint_at: None, last_frame: Instant::now() }
    }

    /// A tick at `now`: the seconds since the last one.
    pub fn tick(&mut self, now: Instant) -> f64 {
        (now - std::mem::replace(&mut self.last_tick, now)).as_secs_f64()
    }

    /// Whether a frame is drawn now: something visible changed, egui's repaint is due, or the
    /// caller `wanted` one; unless frames are `costly` and the last one was too recent.
    pub fn frame_due(&self, now: Instant, wanted: bool, costly: bool) -> bool {
        let egui_due = self.egui_repaint_at.is_some_and(|t| t <= now);
        let too_soon = costly && now < self.last_frame + MIN_FRAME_INTERVAL_WHILE_STEPPING;
        (self.redraw || egui_due || wanted) && !too_soon
    }

    /// When the loop wakes next: a tick away while the world is `moving`, otherwise at egui's
    /// next repaint or the figures' next `refresh`, whichever comes first.
    pub fn wake_at(&self, now: Instant, moving: bool, refresh: Instant) -> Instant {
        let wake = if moving { now + TICK } else { self.egui_repaint_at.map_or(refresh, |t| t.min(refresh)) };
        wake.max(now + Duration::from_millis(1))
    }

    /// A frame is being drawn.
    pub fn frame_started(&mut self) {
        self.redraw = false;
        self.last_frame = Instant::now();
    }

    /// egui asks to be drawn again after `delay` (a delay of an hour or more: not at all).
    pub fn egui_repaint_after(&mut self, delay: Duration) {
        self.egui_repaint_at = (delay < Duration::from_secs(3600)).then(|| Instant::now() + delay);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costly_frames_are_spaced_out_and_the_loop_ticks_only_while_moving() {
        let mut p = Pacing::new();
        let now = Instant::now();
        assert!(p.frame_due(now, false, false), "the first frame is due at once");
        p.frame_started();
        let now = Instant::now();
        assert!(!p.frame_due(now, false, false), "nothing changed");
        assert!(p.frame_due(now, true, false));
        assert!(!p.frame_due(now, true, true), "a costly frame waits for the interval");
        assert!(p.frame_due(now + MIN_FRAME_INTERVAL_WHILE_STEPPING, true, true));
        let refresh = now + Duration::from_millis(500);
        assert_eq!(p.wake_at(now, true, refresh), now + TICK);
        assert_eq!(p.wake_at(now, false, refresh), refresh);
        p.egui_repaint_after(Duration::from_secs(7200));
        assert_eq!(p.wake_at(now, false, refresh), refresh, "no repaint asked for");
    }
}
