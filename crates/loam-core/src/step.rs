//! Fixed simulation step, decoupled from the frame rate.

/// Accumulates frame time and says how many fixed steps to run, at most `max_steps` per frame
/// (the rest is dropped, so a slow frame does not snowball).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FixedStep {
    /// Simulation step in seconds.
    pub dt: f64,
    /// Most steps run for one frame.
    pub max_steps: u32,
    accumulator: f64,
}

impl FixedStep {
    /// A fixed step of `dt` seconds.
    pub fn new(dt: f64, max_steps: u32) -> Self {
        Self { dt, max_steps, accumulator: 0.0 }
    }

    /// Adds `frame_seconds` of wall time; returns the steps to run now.
    pub fn advance(&mut self, frame_seconds: f64) -> u32 {
        if !(frame_seconds.is_finite() && frame_seconds > 0.0 && self.dt > 0.0) {
            return 0;
        }
        self.accumulator += frame_seconds;
        let n = (self.accumulator / self.dt).floor();
        let steps = n.min(self.max_steps as f64) as u32;
        self.accumulator = if n > self.max_steps as f64 { 0.0 } else { self.accumulator - steps as f64 * self.dt };
        steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_follow_wall_time_and_cap() {
        let mut f = FixedStep::new(0.01, 4);
        assert_eq!(f.advance(0.025), 2);
        assert_eq!(f.advance(0.005), 1);
        assert_eq!(f.advance(1.0), 4);
        assert_eq!(f.advance(0.0), 0);
        assert_eq!(f.advance(f64::NAN), 0);
    }
}
