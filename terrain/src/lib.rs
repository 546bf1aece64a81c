//! # terrain: roads and off-road ground for vehicle simulation
//!
//! - [`iso`]: ISO 8608 road classes A-H and random two-track profiles with the standard's
//!   displacement PSD `Gd(n) = Gd(n0) (n / n0)^-w`, left/right coherence after Ammon;
//! - [`features`]: discrete obstacles (sine, cosine bump, pothole, step, ramp, washboard) and
//!   routes made of sections;
//! - [`presets`]: the off-road sections `offroad-1` and `offroad-2`;
//! - [`heightfield`]: 2-D grids whose driving-direction lines have the class PSD, for rapier
//!   (feature `parry`) and for drawing;
//! - [`io`]: CSV profiles, 16-bit PNG heightmaps, ASAM OpenCRG (ASCII);
//! - [`psd`]: Welch PSD and coherence estimates, for checking all of the above;
//! - [`spec`]: a terrain described in a scenario file.
//!
//! Units: metres, cycles per metre for spatial frequency `n`, m³ for the displacement PSD.
//! Random generation uses ChaCha8 from a `u64` seed: the same seed gives the same bytes on any
//! machine (the generator crates are pinned in `Cargo.lock`).
#![warn(missing_docs)]
// `!(x > 0.0)` is meant: it rejects NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod crg;
pub mod features;
pub mod heightfield;
pub mod io;
pub mod iso;
pub mod presets;
pub mod profile;
pub mod psd;
pub mod spec;

pub use heightfield::HeightField;
pub use iso::{IsoProfile, RoadClass};
pub use profile::Profile;
pub use spec::TerrainSpec;

/// A terrain parameter out of range or a file that cannot be used: names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct TerrainError {
    /// The field (or file and block).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl TerrainError {
    /// A new error about `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { field: field.into(), message: message.into() }
    }

    /// `Ok` when `v` is a finite positive number, else an error naming `field`.
    pub fn check_positive(field: &str, v: f64) -> Result<(), TerrainError> {
        fieldcheck::check::positive(v).map(|_| ()).map_err(|m| TerrainError::new(field, m))
    }
}
