//! Off-road sections of the kind the paper's field tests drove (Makowski & Knap 2018 drove the
//! Honker at about 15 km/h over two off-road sections and report mean W 0.068 and 0.0554 with the
//! stock dampers). The measured roads are not published: these presets are a reconstruction,
//! chosen so that the 7-DOF reference model with the stock dampers at 15 km/h gives mean W near
//! those values. Section 1 is rougher and has bumps and potholes; section 2 is milder.
//!
//! `field-1` and `field-2` go further: each is calibrated on the stock vehicle alone to the paper's
//! stock figures (mean and peak W for section 1, mean W and the window of Fig. 14 for section 2),
//! over the 20 s the scenarios `assets/scenarios/field-*.toml` drive; the `-leaf` ones for the
//! Honker with interleaf friction in its leaf springs. The MR-damper figures are then predicted.
//!
//! Each preset is a terrain file in the format of [`crate::spec`] (`assets/terrain/NAME.toml`),
//! embedded so that runs need no file.

use std::path::Path;

use crate::features::{RouteGrid, Section};
use crate::spec::{TerrainSource, TerrainSpec};
use crate::TerrainError;

/// The presets: name and the text of their terrain file.
pub const PRESET_FILES: [(&str, &str); 6] = [
    ("offroad-1", include_str!("../../assets/terrain/offroad-1.toml")),
    ("offroad-2", include_str!("../../assets/terrain/offroad-2.toml")),
    ("field-1", include_str!("../../assets/terrain/field-1.toml")),
    ("field-1-leaf", include_str!("../../assets/terrain/field-1-leaf.toml")),
    ("field-2", include_str!("../../assets/terrain/field-2.toml")),
    ("field-2-leaf", include_str!("../../assets/terrain/field-2-leaf.toml")),
];

/// Names of the presets.
pub const PRESETS: [&str; 6] = [
    PRESET_FILES[0].0,
    PRESET_FILES[1].0,
    PRESET_FILES[2].0,
    PRESET_FILES[3].0,
    PRESET_FILES[4].0,
    PRESET_FILES[5].0,
];

/// Sections of a preset, read from its terrain file.
pub fn preset(name: &str) -> Result<Vec<Section>, TerrainError> {
    let (_, text) = PRESET_FILES.iter().find(|(n, _)| *n == name).ok_or_else(|| {
        TerrainError::new(
            "preset",
            format!("unknown preset `{name}` (known: {})", PRESETS.join(", ")),
        )
    })?;
    let file = format!("assets/terrain/{name}.toml");
    let spec = TerrainSpec::from_toml(&file, text, Path::new("."))
        .map_err(|e| TerrainError::new("preset", e.to_string()))?;
    match spec.source {
        TerrainSource::Sections(s) => Ok(s),
        _ => Err(TerrainError::new("preset", format!("{file}: a preset is made of sections"))),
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
