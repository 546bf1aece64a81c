//! The vehicle models and what they share: the 7-DOF reference model, the rapier Honker, the
//! Honker in a headless bevy App, the plant interface, the vehicle's parameters, the run loop, and
//! the road a scenario drives on.

pub mod bevy_model;
pub mod params;
pub mod plant;
pub mod rapier_model;
pub mod reference;
pub mod sim;

use std::sync::Arc;

use crate::input::scenario::{Excitation, Scenario};
use crate::Error;
use params::VehicleParams;
use plant::Road;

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
                    "{}: `excitation.terrain`: the route ends at {:.1} m but the run drives {} m (shorten duration_s or lengthen the route)",
                    s.source,
                    end,
                    fieldcheck::check::num((driven * 10.0).round() / 10.0)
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
