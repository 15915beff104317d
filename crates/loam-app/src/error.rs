//! The command line's error: typed variants that keep their source, a one-line message for the
//! user, and an exit code (2 for bad input, 1 for a failure while running).

use std::path::PathBuf;

/// A failure of a command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AppError {
    /// Bad input described in words: a flag, a value, a missing argument.
    #[error("{0}")]
    Input(String),
    /// An input file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A scene file is not TOML, or not the scene format.
    #[error("{origin}: {}", source.message().replace('\n', " "))]
    SceneSyntax {
        /// The scene's name or path.
        origin: String,
        /// The parser's error.
        #[source]
        source: toml::de::Error,
    },
    /// A scene's content is bad: a shape, its size.
    #[error("{origin}: {message}")]
    Scene {
        /// The scene's name or path.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// loam-core refused something: a parameter, a field or a grid size (bad input), or the GPU
    /// (a failure while running).
    #[error("{0}")]
    Core(#[from] loam_core::Error),
    /// As [`AppError::Core`], for input that came from `origin` (a file or a scene).
    #[error("{origin}: {source}")]
    CoreAt {
        /// Where the input came from.
        origin: String,
        /// loam-core's error.
        #[source]
        source: loam_core::Error,
    },
    /// A PNG could not be encoded.
    #[error("cannot encode PNG: {0}")]
    Png(#[from] png::EncodingError),
    /// A plot could not be drawn.
    #[error("cannot draw the plot: {0}")]
    Plot(String),
    /// JSON could not be encoded.
    #[error("cannot encode JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Any other failure while running: the GPU, the window.
    #[error("{0}")]
    Run(String),
}

impl AppError {
    /// A bad-input error.
    pub fn input(msg: impl std::fmt::Display) -> Self {
        Self::Input(msg.to_string())
    }

    /// A run-time error.
    pub fn run(msg: impl std::fmt::Display) -> Self {
        Self::Run(msg.to_string())
    }

    /// loam-core's error `source` about input from `origin`.
    pub fn core_at(origin: impl std::fmt::Display, source: loam_core::Error) -> Self {
        Self::CoreAt { origin: origin.to_string(), source }
    }

    /// The process exit code: 2 for bad input, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) | Self::Read { .. } | Self::SceneSyntax { .. } | Self::Scene { .. } => 2,
            Self::Core(e) | Self::CoreAt { source: e, .. } => core_exit_code(e),
            _ => 1,
        }
    }

    /// The message on one line, as the command line prints it.
    pub fn one_line(&self) -> String {
        self.to_string().replace(['\n', '\r'], " ")
    }
}

/// 2 where loam-core rejected input (a grid, a field, a parameter), 1 for everything else (the
/// adapter, the device, a readback, validation, and variants added later).
fn core_exit_code(e: &loam_core::Error) -> i32 {
    use loam_core::Error as E;
    match e {
        E::EmptyGrid { .. }
        | E::GridTooLarge { .. }
        | E::SizeMismatch { .. }
        | E::FieldLength { .. }
        | E::NonFinite(_)
        | E::OutOfRange(_)
        | E::KOutOfRange { .. }
        | E::Heuristic(_)
        | E::EmptyHeuristicSequence
        | E::Npy { .. }
        | E::SandInRock { .. }
        | E::WorldFile(_)
        | E::Io { action: "read", .. }
        | E::HostMemory { .. } => 2,
        _ => 1,
    }
}

/// Result with [`AppError`].
pub type AppResult<T> = Result<T, AppError>;

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn variants_keep_their_source_and_exit_code() {
        let io = AppError::Read { path: "a.npy".into(), source: std::io::Error::from(std::io::ErrorKind::NotFound) };
        assert_eq!(io.exit_code(), 2);
        assert!(io.source().is_some() && io.to_string().starts_with("a.npy: cannot read"));
        let k = AppError::from(loam_core::Error::OutOfRange("K = 9".into()));
        assert_eq!(k.exit_code(), 2);
        let gpu = AppError::from(loam_core::Error::NoAdapter("none".into()));
        assert_eq!(gpu.exit_code(), 1);
        let at = AppError::core_at("s.toml", loam_core::Error::EmptyGrid { size: [0, 1, 1] });
        assert!(at.source().is_some() && at.to_string().starts_with("s.toml: grid size 0x1x1"));
        let syntax = toml::from_str::<toml::Value>("a = [").unwrap_err();
        let e = AppError::SceneSyntax { origin: "t".into(), source: syntax };
        assert_eq!((e.exit_code(), e.one_line().lines().count()), (2, 1));
        assert!(e.source().is_some());
    }
}
