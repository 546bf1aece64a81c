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
    /// A command-line flag or a combination of inputs that cannot be used, already one line
    /// naming the flag or file.
    #[error("{0}")]
    Usage(String),
    /// Writing an output (a summary, a table, a figure, a time series) failed.
    #[error("{0}")]
    Output(String),
    /// A computation that could not be carried out (a design that did not converge, a tuning
    /// with no successful evaluation).
    #[error("{0}")]
    Failed(String),
    /// Writing outputs.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A run whose metrics came out not finite (the vehicle diverged): a failure while running.
    #[error("{0}")]
    Diverged(String),
}

impl Error {
    /// An error about `key` of the input file `file`.
    pub fn field(file: &str, key: &str, message: impl Into<String>) -> Self {
        Error::Input(fieldcheck::FieldError::new(file, key, message))
    }

    /// The process exit code for this error: 2 for bad input or usage, 1 for a failure while
    /// running (writing outputs, a computation that failed, a run that diverged).
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Io(_) | Error::Output(_) | Error::Failed(_) | Error::Diverged(_) => 1,
            Error::Input(_) | Error::Terrain(_) | Error::Urdf(_) | Error::Usage(_) => 2,
        }
    }
}

/// The core's errors: bad input (an option, a name, a command file) is a usage error, a design
/// that has no solution a failure.
impl From<mrd::Error> for Error {
    fn from(e: mrd::Error) -> Self {
        match e {
            mrd::Error::Invalid(m) | mrd::Error::CommandFile(m) => Error::Usage(m),
            mrd::Error::Design(m) => Error::Failed(m),
        }
    }
}
