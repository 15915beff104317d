//! The one error type of loam-core.

/// Everything that can go wrong in loam-core. Each variant's message is one line.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A grid dimension is zero.
    #[error("grid size {0}x{1}x{2} is empty: every dimension must be at least 1")]
    EmptyGrid(u32, u32, u32),
    /// The grid is larger than the adapter's 3D textures allow.
    #[error("grid size {size:?} exceeds the adapter's largest 3D texture ({limit} per dimension)")]
    GridTooLarge {
        /// The requested size.
        size: [u32; 3],
        /// The adapter's `max_texture_dimension_3d`.
        limit: u32,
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
    /// A parameter or field value is NaN or infinite.
    #[error("{0} is not finite")]
    NonFinite(String),
    /// A parameter or field value is outside its allowed range.
    #[error("{0}")]
    OutOfRange(String),
    /// No adapter could be found.
    #[error("no wgpu adapter found ({0})")]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a wgpu device: {0}")]
    RequestDevice(String),
    /// The device lacks a feature or limit Loam needs.
    #[error("the adapter lacks {0}")]
    MissingFeature(String),
    /// Reading a result back from the GPU failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// A GPU validation error was caught.
    #[error("GPU validation error: {0}")]
    Validation(String),
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
