//! The batches' reads of the world that a page cannot wait for: the whole state (for a
//! snapshot, a world file, a rock edit), started and held for until it lands, and the velocity
//! and awake bricks the cross-section shows, the latest that landed. Natively each is read at
//! once, waiting for the GPU, unless the tests ask for the page's way (`defer_reads`).

use std::sync::mpsc;
use web_time::Instant;

use loam_core::gpu::resources::read_texture;
use loam_core::{wgpu, State, WorldFile};

use super::{Batches, Landed};
use crate::error::AppResult;

/// A readback on its way (a thread waits for it natively; the page's event loop completes it).
pub(super) struct Reading<T> {
    /// The world's state version it reads.
    pub(super) version: u64,
    /// When it started.
    pub(super) started: Instant,
    pub(super) rx: mpsc::Receiver<loam_core::Result<T>>,
}

/// Runs a readback without blocking the caller: natively on a thread of its own, which waits for
/// the device; in a page on its event loop.
#[cfg(not(target_arch = "wasm32"))]
pub(super) fn spawn_readback<T: Send + 'static>(read: impl std::future::Future<Output = loam_core::Result<T>> + Send + 'static) -> mpsc::Receiver<loam_core::Result<T>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(pollster::block_on(read));
    });
    rx
}

#[cfg(target_arch = "wasm32")]
pub(super) fn spawn_readback<T: 'static>(read: impl std::future::Future<Output = loam_core::Result<T>> + 'static) -> mpsc::Receiver<loam_core::Result<T>> {
    let (tx, rx) = mpsc::channel();
    wasm_bindgen_futures::spawn_local(async move {
        let _ = tx.send(read.await);
    });
    rx
}

/// What a readback brought, if it landed: `Err(TryRecvError::Empty)` while it is on its way.
pub(super) fn arrived<T>(rx: &mpsc::Receiver<loam_core::Result<T>>) -> Result<loam_core::Result<T>, mpsc::TryRecvError> {
    match rx.try_recv() {
        Err(mpsc::TryRecvError::Disconnected) => Ok(Err(loam_core::Error::Map(wgpu::BufferAsyncError))),
        r => r,
    }
}

impl Batches {
    /// The world as a world file, and the batch that was in flight if it landed first (its
    /// mass is to reach the view); what earlier exchanges moved is counted in. Natively it waits
    /// for the batch in flight and for the state. In a page the file is `None` until the batch
    /// landed and the state was read back: ask again on a later tick.
    pub fn snapshot(&mut self) -> AppResult<(Option<WorldFile>, Option<Landed>)> {
        let landed = if self.defer_reads { self.collect()? } else { self.wait()? };
        if !self.idle() {
            return Ok((None, landed));
        }
        let exchanged = self.exchanged();
        let file = self.state_now()?.map(|state| WorldFile::of_gpu_world_with(&self.world, state, exchanged));
        Ok((file, landed))
    }

    /// The world's state (only between batches): natively read back at once, waiting for the
    /// GPU. In a page `None` until a read this starts has landed; the batches are held
    /// meanwhile, so what it brings is the world's state still.
    pub(super) fn state_now(&mut self) -> AppResult<Option<State>> {
        debug_assert!(self.idle());
        if !self.defer_reads {
            return Ok(Some(self.world.read_state(&self.device, &self.queue)?));
        }
        self.take_state_read();
        if let Some((_, state)) = self.kept_state.as_ref().filter(|(v, _)| *v == self.version) {
            return Ok(Some(state.clone()));
        }
        if self.state_read.is_none() {
            let rx = spawn_readback(self.world.read_state_async(&self.device, &self.queue));
            self.state_read = Some(Reading { version: self.version, started: Instant::now(), rx });
        }
        Ok(None)
    }

    /// Keeps the state a read brought, once it landed (a read of an older state is dropped).
    pub(super) fn take_state_read(&mut self) {
        let Some(read) = &self.state_read else { return };
        match arrived(&read.rx) {
            Err(_) => {}
            Ok(Err(e)) => {
                log::warn!("the world's state could not be read back: {e}");
                self.state_read = None;
            }
            Ok(Ok(state)) => {
                log::info!("the world's state read back in {:.0} ms", read.started.elapsed().as_secs_f64() * 1e3);
                if read.version == self.version {
                    self.kept_state = Some((read.version, state));
                }
                self.state_read = None;
            }
        }
    }

    /// Reads of the whole world land on later ticks, as in a page (for the tests of that path).
    #[cfg(test)]
    pub fn defer_reads(&mut self) {
        self.defer_reads = true;
    }

    /// Whether a read of the world's state is on its way (batches are held until it lands).
    pub fn reading(&self) -> bool {
        self.state_read.is_some()
    }

    /// The world's state on the GPU changed: a state read before is no longer its state.
    pub(super) fn state_changed(&mut self) {
        self.version += 1;
        self.kept_state = None;
    }

    /// The velocity field, for the cross-section's speed and the colours by speed: natively
    /// read back between batches (waiting for the GPU), `None` while a batch is in flight. In a
    /// page the one a read started by an earlier call brought, `None` until it landed.
    pub fn velocity(&mut self) -> AppResult<Option<Vec<[i32; 4]>>> {
        if !self.defer_reads {
            if !self.idle() {
                return Ok(None);
            }
            return Ok(Some(read_texture::<[i32; 4]>(&self.device, &self.queue, self.world.velocity_texture(), self.world.size(), 16)?));
        }
        let (device, queue, texture, size) = (self.device.clone(), self.queue.clone(), self.world.velocity_texture().clone(), self.world.size());
        Self::latest(&mut self.velocity_read, || {
            spawn_readback(async move { loam_core::gpu::resources::read_texture_async::<[i32; 4]>(&device, &queue, &texture, size, 16).await })
        })
    }

    /// The bricks the last step ran on, for the cross-section's awake bricks: as
    /// [`Batches::velocity`].
    pub fn awake_bricks(&mut self) -> AppResult<Option<Vec<u32>>> {
        if !self.defer_reads {
            if !self.idle() {
                return Ok(None);
            }
            return Ok(Some(self.world.active_bricks(&self.device, &self.queue)?));
        }
        Self::latest(&mut self.awake_read, || spawn_readback(self.world.active_bricks_async(&self.device, &self.queue)))
    }

    /// In a page: what the read in `slot` brought once it landed (and the next is started then),
    /// or `None` while it is on its way (a first call starts it).
    fn latest<T>(slot: &mut Option<mpsc::Receiver<loam_core::Result<T>>>, start: impl FnOnce() -> mpsc::Receiver<loam_core::Result<T>>) -> AppResult<Option<T>> {
        let Some(rx) = slot else {
            *slot = Some(start());
            return Ok(None);
        };
        match arrived(rx) {
            Err(_) => Ok(None),
            Ok(r) => {
                *slot = None;
                Ok(Some(r?))
            }
        }
    }
}
