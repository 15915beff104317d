//! The one error type of loam-core.

use std::path::PathBuf;

/// Everything that can go wrong in loam-core. Each variant's message is one line; I/O, device
/// and readback failures keep their cause as [`std::error::Error::source`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A grid dimension is zero.
    #[error("grid size {}x{}x{} is empty: every dimension must be at least 1", size[0], size[1], size[2])]
    EmptyGrid {
        /// The requested size.
        size: [u32; 3],
    },
    /// The grid is larger than Loam or the adapter allows.
    #[error("grid size {size:?} exceeds {what} ({limit})")]
    GridTooLarge {
        /// The requested size.
        size: [u32; 3],
        /// The limit, e.g. "the adapter's largest 3D texture per dimension".
        what: &'static str,
        /// Its value.
        limit: u64,
    },
    /// A state does not have the size of the world it is given to.
    #[error("state size {got:?} differs from the world's {expected:?}")]
    SizeMismatch {
        /// The state's size.
        got: [u32; 3],
        /// The world's size.
        expected: [u32; 3],
    },
    /// A field has the wrong number of values for the grid.
    #[error("{field} has {got} values but the grid needs {expected}")]
    FieldLength {
        /// Which field.
        field: &'static str,
        /// Values given.
        got: usize,
        /// Values needed.
        expected: usize,
    },
    /// Sand was given inside rock (a state's solid field and its density disagree).
    #[error("{voxels} voxels hold sand inside rock: sand and rock cannot share a voxel")]
    SandInRock {
        /// How many voxels are rock and hold sand.
        voxels: u64,
    },
    /// A parameter or field value is NaN or infinite.
    #[error("{0} is not finite")]
    NonFinite(String),
    /// A parameter or field value is outside its allowed range (the message says which and why).
    #[error("{0}")]
    OutOfRange(String),
    /// The neighbourhood size K is outside `1..=max`.
    #[error("K = {k} is not within 1..={max}")]
    KOutOfRange {
        /// The K asked for.
        k: u32,
        /// The largest K accepted.
        max: u32,
    },
    /// An overflow heuristic (or an element of a sequence) is not one of 1, 2, 3, 4.
    #[error("heuristic {0} is not one of 1, 2, 3, 4")]
    Heuristic(String),
    /// A heuristic sequence has no element.
    #[error("the heuristic sequence is empty")]
    EmptyHeuristicSequence,
    /// A `.npy` file is malformed or holds what Loam cannot use.
    #[error("{}: {problem}", path.display())]
    Npy {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// A world file (`.loam`) is not one this Loam can load (the message says why).
    #[error("{0}")]
    WorldFile(String),
    /// Reading or writing a file failed.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// "read", "write".
        action: &'static str,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The host could not allocate a field of the grid.
    #[error("not enough host memory for {what}: it needs {} MiB{}", bytes.div_ceil(1 << 20), available.map(|a| format!(", about {} MiB is available", a >> 20)).unwrap_or_default())]
    HostMemory {
        /// What was being allocated.
        what: &'static str,
        /// Bytes it needed.
        bytes: u64,
        /// Bytes the host had available (free memory or the address-space limit), when known.
        available: Option<u64>,
    },
    /// The device could not allocate the world's textures or buffers.
    #[error("the GPU could not allocate {what} ({} MiB needed): {message}", bytes.div_ceil(1 << 20))]
    DeviceMemory {
        /// What was being allocated.
        what: &'static str,
        /// Bytes it needed.
        bytes: u64,
        /// What the device said.
        message: String,
    },
    /// No adapter could be found.
    #[error("no wgpu adapter found ({0})")]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a wgpu device: {0}")]
    RequestDevice(#[source] wgpu::RequestDeviceError),
    /// The device lacks a feature or limit Loam needs.
    #[error("the adapter lacks {0}")]
    MissingFeature(String),
    /// Mapping a buffer for readback failed.
    #[error("GPU readback failed: {0}")]
    Map(#[source] wgpu::BufferAsyncError),
    /// A mapped buffer's range could not be viewed.
    #[error("GPU readback failed: {0}")]
    MapRange(#[source] wgpu::MapRangeError),
    /// Waiting for the GPU failed.
    #[error("waiting for the GPU failed: {0}")]
    Poll(#[source] wgpu::PollError),
    /// A bind group made from resources that do not match the kernel registry (a bug in Loam).
    #[error("bind group {0}")]
    Binding(String),
    /// A GPU validation error was caught.
    #[error("GPU validation error: {0}")]
    Validation(String),
    /// A blocking readback in a browser page, which cannot wait for the GPU.
    #[error("{0} waits for the GPU, which a browser page cannot do: use its _async form")]
    WouldBlock(&'static str),
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
