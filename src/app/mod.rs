//! The application: the command line's jobs, figures, the bound, tuning, CI suites, and where a
//! run's rows are written.

pub mod bound;
pub mod ci;
pub mod compare;
pub mod damper_bouc_wen;
pub mod damper_cmd;
pub mod damper_fit;
pub mod field;
pub mod fmu;
pub mod jobs;
pub mod paper;
pub mod plots;
pub mod progress;
pub mod record;
pub mod terrain_cmd;
pub mod tune;
