//! How the simulation's mass reaches the view (the window device's copy the surface is
//! extracted from) after a batch or an edit. The host always gets the mass (the batch's
//! readback, the tools' edits made alike): it decides which blocks changed, and feeds the
//! statistics and picking. The view's texture is then refreshed on the GPU when the
//! simulation runs on the window's device, and from the host's copy when it has its own.

use loam_core::{wgpu, World};

use super::view::GridView;

/// The route the mass takes from the world to the view.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Handoff {
    /// One device: the world's mass texture is copied into the view's on the GPU.
    OnGpu,
    /// Two devices: the mass the host holds (read back from the simulation's device) is
    /// written into the view's texture.
    ThroughHost,
}

impl Handoff {
    /// The route between the simulation's device `sim` and the window's `window`.
    pub fn between(sim: &wgpu::Device, window: &wgpu::Device) -> Self {
        if sim == window {
            Self::OnGpu
        } else {
            Self::ThroughHost
        }
    }

    /// What the route is, for the log.
    pub fn describe(self) -> &'static str {
        match self {
            Self::OnGpu => "the simulation shares the window's device: the mass is copied on the GPU",
            Self::ThroughHost => "the simulation has a device of its own: the mass reaches the window through the host",
        }
    }

    /// Brings `view` from `old` to `new`, the host's copies of the mass before and after a
    /// batch or an edit, `new` being `world`'s mass now (nothing recorded on `world` since);
    /// `device` and `queue` are the window's. Returns whether a block changed (when none did,
    /// nothing is copied).
    pub fn update(self, view: &mut GridView, device: &wgpu::Device, queue: &wgpu::Queue, world: &World, old: &[u32], new: &[u32]) -> bool {
        match self {
            Self::OnGpu => view.update_on_gpu(device, queue, world.mass_texture(), old, new),
            Self::ThroughHost => view.update(queue, old, new),
        }
    }
}

#[cfg(test)]
mod tests {
    use loam_core::SimParams;

    use super::super::batches::Batches;
    use super::*;

    #[test]
    fn on_one_device_the_view_gets_the_worlds_mass_by_a_copy_on_the_gpu() {
        // The sandbox's GPU tests' turn with the device and their way of skipping.
        let Some((_turn, ctx)) = super::super::gpu_tests::device_turn() else { return };
        let (device, queue) = (&ctx.device, &ctx.queue);
        let handoff = Handoff::between(&device.clone(), device);
        assert_eq!(handoff, Handoff::OnGpu);
        if let Ok((other, _)) = pollster::block_on(loam_core::gpu::device::request_device(&ctx.adapter)) {
            assert_eq!(Handoff::between(&other, device), Handoff::ThroughHost);
        }
        // A floor and a ball below capacity, falling.
        let mut state = loam_core::State::new([32, 24, 32]).unwrap();
        state.add_box([0.0; 3], [31.0, 3.0, 31.0], 1.0).unwrap();
        state.add_sphere([15.5, 14.0, 15.5], 5.0, 0.6).unwrap();
        let mut batches = Batches::new(device.clone(), queue.clone(), &state, SimParams::default(), 8).unwrap();
        let mut view = GridView::new(device, queue, batches.world().texture_layout(), state.size(), &state.mass).unwrap();
        // Batches, as the sandbox runs them: after each, the view's copy is the world's
        // texture, which the host read back; until the ball has moved.
        let mut host = state.mass.clone();
        for _ in 0..10 {
            batches.schedule(1.0, false, 8);
            // After a slow batch the next waits a while (the first compiles the pipelines).
            while batches.idle() {
                batches.launch_due();
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            let landed = batches.wait().unwrap().expect("a batch was in flight");
            let changed = handoff.update(&mut view, device, queue, batches.world(), &host, &landed.mass);
            assert_eq!(changed, landed.mass != host);
            host = landed.mass;
            assert!(view.read_mass(device, queue).unwrap() == host, "the view after a batch holds the world's mass");
        }
        assert!(host != state.mass, "the ball fell");
        // An edit on the GPU, made alike on the host's copy, reaches the view the same way.
        let stroke = loam_core::Stroke::sphere(state.size(), [16.0, 4.0, 16.0], 3.0, 0.8, false).unwrap().unwrap().outside_rock(batches.world().solid());
        batches.brush(&stroke).unwrap();
        let mut edited = host.clone();
        loam_core::cpu::brush::brush_fields(&stroke, state.size(), &mut edited, None);
        assert!(handoff.update(&mut view, device, queue, batches.world(), &host, &edited));
        assert!(edited != host, "the dig moved mass");
        assert!(view.read_mass(device, queue).unwrap() == edited, "the view after a dig holds the world's mass");
        assert!(!handoff.update(&mut view, device, queue, batches.world(), &edited, &edited), "nothing changed");
    }
}
