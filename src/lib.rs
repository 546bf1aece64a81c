//! # honker: the Honker 2000 with magnetorheological dampers
//!
//! The project's vehicle side, after Makowski & Knap (2018): the 7-DOF reference model
//! ([`reference`](mod@reference)), scenario files ([`scenario`]), the run loop shared by every plant ([`sim`]),
//! figures ([`plots`]) and the command line's jobs ([`jobs`]). The damper laws, controllers and
//! metrics live in the `mrd` crate (`plugin/`), roads in the `terrain` crate.
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod bevy_model;
pub mod bound;
pub mod ci;
pub mod jobs;
pub mod params;
pub mod plant;
pub mod plots;
pub mod rapier_model;
pub mod record;
pub mod reference;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod tune;
pub mod urdf;

use std::sync::Arc;

use params::VehicleParams;
use plant::Road;
use scenario::{Excitation, Scenario};

/// Errors of a run: one line each, naming the file and field where there is one.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario file.
    #[error(transparent)]
    Scenario(#[from] scenario::ScenarioError),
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

/// The road a scenario drives on, for the vehicle `p`.
pub fn road_for(s: &Scenario, p: &VehicleParams) -> Result<Road, Error> {
    Ok(road_and_ground(s, p, false)?.0)
}

/// The road a scenario drives on and, with `heightfield` and a road scenario, the heightfield
/// laid from the same profile (generated once), for the rapier model and the renderer.
pub fn road_and_ground(
    s: &Scenario,
    p: &VehicleParams,
    heightfield: bool,
) -> Result<(Road, Option<terrain::HeightField>), Error> {
    let mut ground = None;
    let road = match &s.excitation {
        Excitation::Sine {
            amplitude_m,
            frequency_hz,
            phase_rad,
            ramp_s,
        } => Road::sine(
            *amplitude_m,
            2.0 * std::f64::consts::PI * frequency_hz,
            *phase_rad,
            *ramp_s,
        ),
        Excitation::Road { speed_mps, terrain } => {
            let profile = terrain
                .profile()
                .map_err(|e| Error::Terrain(format!("{}: excitation.terrain.{e}", s.source)))?;
            let driven = speed_mps * s.duration_s + p.wheelbase_m();
            let end = profile.x0_m + profile.length_m();
            if driven > end {
                return Err(Error::Terrain(format!(
                    "{}: `excitation.terrain`: the route ends at {end:.1} m but the run drives {driven:.1} m (shorten duration_s or lengthen the route)",
                    s.source
                )));
            }
            if heightfield {
                ground = Some(terrain.heightfield(&profile).map_err(|e| {
                    Error::Terrain(format!("{}: excitation.terrain.{e}", s.source))
                })?);
            }
            Road::Profile {
                profile: Arc::new(profile),
                speed_mps: *speed_mps,
                start_m: 0.0,
            }
        }
    };
    Ok((road, ground))
}
