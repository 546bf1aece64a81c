//! The one error type of the `honker` crate: a line naming the file and field, and the exit code
//! that goes with it.

use crate::input::urdf;

/// Errors of a run: one line each, naming the file and field where there is one.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input file (scenario, damper, terrain, sweep, suite, tuning spec): file, field and
    /// what is wrong.
    #[error(transparent)]
    Input(#[from] fieldcheck::FieldError),
    /// A terrain.
    #[error("{0}")]
    Terrain(String),
    /// A URDF file.
    #[error(transparent)]
    Urdf(#[from] urdf::UrdfError),
    /// Anything else, already one line.
    #[error("{0}")]
    Other(String),
    /// Writing outputs.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A run whose metrics came out not finite (the vehicle diverged): a failure while running.
    #[error("{0}")]
    Diverged(String),
}

impl Error {
    /// The process exit code for this error: 2 for bad input or usage, 1 for a failure while
    /// running (writing outputs, a run that diverged).
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Io(_) | Error::Diverged(_) => 1,
            _ => 2,
        }
    }
}
