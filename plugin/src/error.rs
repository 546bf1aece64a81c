//! What can go wrong building a vehicle's model, a controller or reading a command file.

/// The `mrd` crate's error: every message is one line naming what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// A parameter or an option outside its range, or a name not known; the message names it.
    #[error("{0}")]
    Invalid(String),
    /// A design with no solution for these numbers (a Riccati equation without a stabilising
    /// solution, a Hessian that is not positive definite).
    #[error("{0}")]
    Design(String),
    /// A command file that cannot be read or parsed; the message names the file, line and column.
    #[error("{0}")]
    CommandFile(String),
}

/// The designs' own steps say what failed in words: a design error.
impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Design(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Design(message.to_string())
    }
}
