//! The vehicle models and what they share: the 7-DOF reference model, the rapier Honker, the
//! Honker in a headless bevy App, the plant interface, the vehicle's parameters, the run loop, and
//! the road a scenario drives on.

pub mod bevy_model;
pub mod manoeuvre;
pub mod params;
pub mod plant;
pub mod rapier_model;
pub mod reference;
pub mod sim;

use std::sync::{Arc, Mutex};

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
        Excitation::Sine { amplitude_m, frequency_hz, phase_rad, ramp_s } => {
            Road::sine(*amplitude_m, 2.0 * std::f64::consts::PI * frequency_hz, *phase_rad, *ramp_s)
        }
        Excitation::Road { speed_mps, terrain } => {
            let profile = profile_of(terrain)
                .map_err(|e| Error::Terrain(format!("{}: excitation.terrain.{e}", s.source)))?;
            let travel = speed_mps * s.duration_s;
            let reach =
                s.drive.map_or(travel, |d| d.manoeuvre.extent_m(d.speed_mps * s.duration_s).1);
            let driven = reach + p.wheelbase_m();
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
            Road::Profile { profile, speed_mps: *speed_mps, start_m: 0.0 }
        }
    };
    Ok((road, ground))
}

/// The leaf springs' interleaf friction per corner (`[friction N, decay length m]`): the
/// scenario's `[vehicle]` keys on all four corners, else the URDF's `honker:leaf_spring`
/// attributes (a URDF that does not load gives none: the run has already refused it).
pub fn leaf_friction(s: &Scenario) -> [Option<(f64, f64)>; 4] {
    match s.leaf_friction {
        Some(f) => [Some(f); 4],
        None => crate::input::urdf::HonkerUrdf::for_scenario(s.urdf.as_ref())
            .map_or([None; 4], |u| u.leaf_friction),
    }
}

/// The profiles generated so far in this process, the most recently used last, with the
/// terrains they were generated from.
static PROFILES: Mutex<Vec<(terrain::TerrainSpec, Arc<terrain::Profile>)>> = Mutex::new(Vec::new());

/// At most this many generated profiles are kept ([`profile_of`]).
pub const PROFILES_KEPT: usize = 8;

/// At most this many bytes of generated profiles are kept ([`profile_of`]).
pub const PROFILES_KEPT_BYTES: usize = 64 << 20;

/// The profile of a terrain, generated once for the runs of a process that drive on it: a
/// sweep's, a tuning's or a CI suite's runs on one generated road (a preset or sections: the same
/// terrain, the same samples) share it, the last [`PROFILES_KEPT`] of them kept, and no more
/// than [`PROFILES_KEPT_BYTES`]: generating a road is a run's largest start-up cost. A profile read from a file is read afresh each time (the
/// file may change between runs).
pub fn profile_of(
    terrain: &terrain::TerrainSpec,
) -> Result<Arc<terrain::Profile>, terrain::TerrainError> {
    if matches!(terrain.source, terrain::spec::TerrainSource::File(_)) {
        return terrain.profile().map(Arc::new);
    }
    // (a run that panicked while holding the lock left the list whole: it only moves entries)
    let kept = || PROFILES.lock().unwrap_or_else(|e| e.into_inner());
    {
        let mut kept = kept();
        if let Some(i) = kept.iter().position(|(t, _)| t == terrain) {
            let entry = kept.remove(i);
            let profile = entry.1.clone();
            kept.push(entry);
            return Ok(profile);
        }
    }
    // Generated outside the lock: two threads that both miss generate the same samples.
    let profile = Arc::new(terrain.profile()?);
    let bytes = |p: &terrain::Profile| 8 * (p.left_m.len() + p.right_m.len());
    if bytes(&profile) <= PROFILES_KEPT_BYTES {
        let mut kept = kept();
        if !kept.iter().any(|(t, _)| t == terrain) {
            kept.push((terrain.clone(), profile.clone()));
        }
        while kept.len() > PROFILES_KEPT
            || kept.iter().map(|(_, p)| bytes(p)).sum::<usize>() > PROFILES_KEPT_BYTES
        {
            kept.remove(0);
        }
    }
    Ok(profile)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// offroad-1's terrain with another seed.
    fn terrain(seed: u64) -> terrain::TerrainSpec {
        let s = Scenario::load(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/scenarios/offroad-1.toml"),
        )
        .unwrap();
        let Excitation::Road { terrain, .. } = s.excitation else {
            panic!("offroad-1 drives a road")
        };
        let mut t = terrain;
        t.grid.seed = seed;
        t
    }

    /// A terrain met again gives the profile generated the first time, sample for sample the
    /// profile it generates afresh; another seed is another road; and no more than
    /// [`PROFILES_KEPT`] profiles are kept, the least recently used going first.
    #[test]
    fn a_road_met_again_is_not_generated_again_and_is_the_same_road() {
        // (seeds no other test uses: the list is the process's)
        let a = terrain(70_001);
        let first = profile_of(&a).unwrap();
        let again = profile_of(&a).unwrap();
        assert!(Arc::ptr_eq(&first, &again), "the same terrain generated twice");
        let fresh = a.profile().unwrap();
        assert!(
            first.left_m == fresh.left_m && first.right_m == fresh.right_m,
            "the kept profile differs from a fresh one"
        );
        assert_eq!(
            (first.dx_m, first.x0_m, first.track_width_m),
            (fresh.dx_m, fresh.x0_m, fresh.track_width_m)
        );
        let other = profile_of(&terrain(70_002)).unwrap();
        assert!(other.left_m != first.left_m, "another seed gave the same road");
        // `a` used last, then PROFILES_KEPT others: `a` is the one let go.
        for k in 0..PROFILES_KEPT as u64 {
            profile_of(&terrain(70_100 + k)).unwrap();
        }
        let kept = PROFILES.lock().unwrap().len();
        assert!(kept <= PROFILES_KEPT, "{kept} profiles kept");
        let later = profile_of(&a).unwrap();
        assert!(
            !Arc::ptr_eq(&first, &later),
            "the least recently used profile was kept past {PROFILES_KEPT} others"
        );
        assert!(later.left_m == first.left_m);
    }
}
