//! The input formats of the command line: scenario files, sweep files, the vehicle's URDF (whose
//! loader is the `mrd` crate's, shared with the bevy plugin).

pub mod scenario;
pub mod sweep;
pub mod urdf;
