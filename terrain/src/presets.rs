//! Off-road sections of the kind the paper's field tests drove (Makowski & Knap 2018 drove the
//! Honker at about 15 km/h over two off-road sections and report mean W 0.068 and 0.0554 with the
//! stock dampers). The measured roads are not published: these presets are a reconstruction,
//! chosen so that the 7-DOF reference model with the stock dampers at 15 km/h gives mean W near
//! those values. Section 1 is rougher and has bumps and potholes; section 2 is milder.

use crate::features::{Feature, Roughness, RouteGrid, Section, Shape, Track};
use crate::TerrainError;

/// Names of the presets.
pub const PRESETS: [&str; 2] = ["offroad-1", "offroad-2"];

/// Roughness of `offroad-1`, Gd(n0) m³ (ISO class D, near its geometric mean 1024e-6).
pub const OFFROAD_1_GD_M3: f64 = 970e-6;
/// Roughness of `offroad-2`, Gd(n0) m³ (ISO class D, lower half).
pub const OFFROAD_2_GD_M3: f64 = 720e-6;

/// Sections of a preset and its length (m).
pub fn preset(name: &str) -> Result<Vec<Section>, TerrainError> {
    match name {
        "offroad-1" => {
            // 400 m of rough track, with a bump or a pothole every 40 m, alternating sides.
            let mut features = Vec::new();
            for k in 0..9 {
                let at = 30.0 + 40.0 * k as f64;
                let track = match k % 3 {
                    0 => Track::Left,
                    1 => Track::Right,
                    _ => Track::Both,
                };
                let shape = if k % 2 == 0 {
                    Shape::CosineBump {
                        height_m: 0.06,
                        length_m: 1.2,
                    }
                } else {
                    Shape::Pothole {
                        depth_m: 0.05,
                        length_m: 0.9,
                    }
                };
                features.push(Feature {
                    shape,
                    at_m: at,
                    track,
                });
            }
            Ok(vec![Section {
                length_m: 400.0,
                roughness: Some(Roughness {
                    gd_n0_m3: OFFROAD_1_GD_M3,
                    coherence: Some((1.6, 0.8)),
                }),
                features,
            }])
        }
        "offroad-2" => Ok(vec![Section {
            length_m: 400.0,
            roughness: Some(Roughness {
                gd_n0_m3: OFFROAD_2_GD_M3,
                coherence: Some((3.0, 1.3)),
            }),
            features: vec![],
        }]),
        other => Err(TerrainError::new(
            "preset",
            format!("unknown preset `{other}` (known: {})", PRESETS.join(", ")),
        )),
    }
}

/// The grid presets are generated on unless a scenario says otherwise.
pub fn default_grid(seed: u64) -> RouteGrid {
    RouteGrid {
        dx_m: 0.05,
        track_width_m: 1.63,
        waviness: 2.0,
        band_cpm: (0.05, 10.0),
        seed,
        run_in_m: 20.0,
    }
}
