//! The vehicle's URDF: the loader is the core's ([`mrd::urdf`]), shared with the bevy plugin's
//! spawner.

pub use mrd::urdf::*;
