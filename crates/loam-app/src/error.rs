//! The command line's error: one line for the user, and an exit code.

/// A failure of a command: `Input` for bad input (exit 2), `Run` for anything else (exit 1).
#[derive(Debug)]
pub enum AppError {
    /// Bad input: a file, a flag or a value.
    Input(String),
    /// A failure while running: the GPU, the file system.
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

    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Input(_) => 2,
            Self::Run(_) => 1,
        }
    }
}

impl std::fmt::Display for AppError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (Self::Input(m) | Self::Run(m)) = self;
        // Always one line.
        f.write_str(&m.replace('\n', " "))
    }
}

impl From<loam_core::Error> for AppError {
    fn from(e: loam_core::Error) -> Self {
        use loam_core::Error as E;
        match e {
            E::NoAdapter(_) | E::RequestDevice(_) | E::Map(_) | E::MapRange(_) | E::Poll(_) | E::Validation(_) | E::MissingFeature(_) => {
                Self::Run(e.to_string())
            }
            _ => Self::Input(e.to_string()),
        }
    }
}

/// Result with [`AppError`].
pub type AppResult<T> = Result<T, AppError>;
