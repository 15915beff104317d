//! Running a world until it rests, reading its state back as it goes: for reports, examples
//! and tests (stepping itself reads nothing back).

use super::World;
use crate::{Result, State};

/// How [`World::run_to_rest`] ended.
#[derive(Clone, Debug)]
pub struct RunToRest {
    /// The last state read.
    pub state: State,
    /// The steps run to the reading that found the state settled (or all of them, when it did
    /// not settle). A settled state was already so at the reading before, `every` steps sooner.
    pub steps: u32,
    /// Whether two readings `every` steps apart saw the same state and one step more left it as
    /// it was: a fixed point, which later steps keep.
    pub settled: bool,
}

impl World {
    /// Steps `every` steps at a time, reading the state back after each batch (waits for the
    /// GPU), until two readings alike are confirmed a fixed point by one step more, or
    /// `max_steps`. `observe` sees the steps run so far and each reading. Whether the rest is
    /// still (every speed 0) is the caller's to check on the state returned.
    pub fn run_to_rest(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, every: u32, max_steps: u32, mut observe: impl FnMut(u32, &State)) -> Result<RunToRest> {
        let mut last = self.read_state(device, queue)?;
        let mut steps = 0;
        while steps < max_steps {
            self.step(device, queue, every);
            steps += every;
            let now = self.read_state(device, queue)?;
            observe(steps, &now);
            if now == last {
                self.step(device, queue, 1);
                let after = self.read_state(device, queue)?;
                if after == now {
                    return Ok(RunToRest { state: now, steps, settled: true });
                }
                // A cycle, not a rest: go on from the state one step on.
                steps += 1;
                last = after;
                continue;
            }
            last = now;
        }
        Ok(RunToRest { state: last, steps, settled: false })
    }
}
