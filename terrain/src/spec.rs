//! A terrain described in a scenario's `[excitation.terrain]` table (or a features file).
//!
//! ```toml
//! [excitation.terrain]
//! preset = "offroad-1"      # or: class = "C" / gd_n0_m3 = 256e-6 / file = "road.crg" / sections
//! length_m = 1000.0         # route length (class or gd_n0_m3)
//! dx_m = 0.05               # sample spacing
//! seed = 11
//! band_cpm = [0.05, 10.0]   # roughness band
//! waviness = 2.0
//! track_width_m = 1.63      # distance between the wheel tracks
//! run_in_m = 20.0           # flat start
//! width_m = 8.0             # heightfield width (rapier, drawing)
//! dy_m = 0.1                # heightfield lateral spacing
//! [[excitation.terrain.section]]
//! length_m = 100.0
//! class = "D"               # or gd_n0_m3 = 970e-6, optionally with
//! # coherence_omega_p_radpm = 1.6 and coherence_p = 0.8 (left/right coherence after Ammon)
//! [[excitation.terrain.section.feature]]
//! kind = "bump"             # sine, bump, pothole, step, ramp, washboard
//! at_m = 40.0
//! height_m = 0.08
//! length_m = 1.0
//! track = "left"            # both (default), left, right
//! ```
//!
//! The table is read into [`TerrainToml`] with serde, then [`TerrainSpec::validate`] checks it.
//! The presets are files in this format (`assets/terrain/`).

use std::path::{Path, PathBuf};

use fieldcheck::{FieldError, Fields};
use serde::Deserialize;

use crate::features::{
    build_route, route_samples, Feature, Roughness, RouteGrid, Section, Shape, Track,
};
use crate::iso::RoadClass;
use crate::{presets, HeightField, Profile, TerrainError};
use fieldcheck::check::num;

/// Where a terrain's heights come from.
#[derive(Clone, Debug, PartialEq)]
pub enum TerrainSource {
    /// A named preset.
    Preset(String),
    /// A route of sections.
    Sections(Vec<Section>),
    /// A file: CSV, OpenCRG or PNG by extension.
    File(PathBuf),
}

/// A checked terrain description.
#[derive(Clone, Debug, PartialEq)]
pub struct TerrainSpec {
    /// Heights' source.
    pub source: TerrainSource,
    /// Generation grid.
    pub grid: RouteGrid,
    /// Heightfield width, m.
    pub width_m: f64,
    /// Heightfield lateral spacing, m.
    pub dy_m: f64,
}

/// A terrain table as written, every key optional (the keys and their units are in the module
/// documentation; [`TerrainSpec::validate`] checks them).
#[derive(Deserialize, Clone, Debug, Default)]
#[serde(deny_unknown_fields)]
pub struct TerrainToml {
    preset: Option<String>,
    file: Option<String>,
    class: Option<String>,
    gd_n0_m3: Option<f64>,
    coherence_omega_p_radpm: Option<f64>,
    coherence_p: Option<f64>,
    length_m: Option<f64>,
    dx_m: Option<f64>,
    seed: Option<u64>,
    band_cpm: Option<[f64; 2]>,
    waviness: Option<f64>,
    track_width_m: Option<f64>,
    run_in_m: Option<f64>,
    width_m: Option<f64>,
    dy_m: Option<f64>,
    section: Option<Vec<SectionToml>>,
    feature: Option<Vec<FeatureToml>>,
}

/// A `[[section]]` as written.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
struct SectionToml {
    length_m: f64,
    class: Option<String>,
    gd_n0_m3: Option<f64>,
    coherence_omega_p_radpm: Option<f64>,
    coherence_p: Option<f64>,
    #[serde(default)]
    feature: Vec<FeatureToml>,
}

/// A `[[feature]]` as written: `kind` says which dimensions it needs.
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
struct FeatureToml {
    kind: String,
    at_m: f64,
    track: Option<String>,
    amplitude_m: Option<f64>,
    wavelength_m: Option<f64>,
    length_m: Option<f64>,
    height_m: Option<f64>,
    depth_m: Option<f64>,
}

/// The feature kinds, as `kind` names them.
pub const FEATURE_KINDS: [&str; 6] = ["sine", "bump", "pothole", "step", "ramp", "washboard"];
/// The tracks a feature may be on.
pub const TRACKS: [&str; 3] = ["both", "left", "right"];

/// A terrain's own error (a field of the terrain, no file) as a [`FieldError`] under `f`.
fn terrain_err(f: &Fields, e: TerrainError) -> FieldError {
    f.err(&e.field, e.message)
}

/// The roughness of a route or section: a class or `gd_n0_m3` (not both), the coherence shape
/// the class's unless given.
fn roughness(
    f: &Fields,
    class: &Option<String>,
    gd_n0_m3: Option<f64>,
    coherence: [Option<f64>; 2],
) -> Result<Option<Roughness>, FieldError> {
    let mut r = match (class, gd_n0_m3) {
        (Some(_), Some(_)) => return Err(f.err("gd_n0_m3", "give class or gd_n0_m3, not both")),
        (Some(c), None) => {
            Roughness::class(RoadClass::parse(c).map_err(|e| f.err("class", e.message))?)
        }
        (None, Some(g)) => Roughness { gd_n0_m3: f.positive("gd_n0_m3", g)?, coherence: None },
        (None, None) => {
            if coherence.iter().any(Option::is_some) {
                return Err(
                    f.err("coherence_p", "a coherence needs a roughness (class or gd_n0_m3)")
                );
            }
            return Ok(None);
        }
    };
    match coherence {
        [Some(omega_p), Some(p)] => {
            r.coherence = Some((
                f.positive("coherence_omega_p_radpm", omega_p)?,
                f.positive("coherence_p", p)?,
            ))
        }
        [None, None] => {}
        _ => {
            return Err(f.err(
                "coherence_p",
                "give both coherence_omega_p_radpm and coherence_p, or neither",
            ))
        }
    }
    Ok(Some(r))
}

impl FeatureToml {
    fn validate(&self, f: &Fields) -> Result<Feature, FieldError> {
        let track = self.track.as_deref().unwrap_or("both");
        let track = match f.one_of("track", "track", track, &TRACKS)? {
            0 => Track::Both,
            1 => Track::Left,
            _ => Track::Right,
        };
        let kind = f.one_of("kind", "feature", &self.kind, &FEATURE_KINDS)?;
        let need = |k: &str, v: Option<f64>| {
            v.ok_or_else(|| f.err(k, format!("missing (needed by kind = \"{}\")", self.kind)))
        };
        let amplitude = || need("amplitude_m", self.amplitude_m);
        let wavelength = || need("wavelength_m", self.wavelength_m);
        let length = || need("length_m", self.length_m);
        let height = || need("height_m", self.height_m);
        let shape = match kind {
            0 => Shape::Sine {
                amplitude_m: amplitude()?,
                wavelength_m: wavelength()?,
                length_m: length()?,
            },
            1 => Shape::CosineBump { height_m: height()?, length_m: length()? },
            2 => Shape::Pothole { depth_m: need("depth_m", self.depth_m)?, length_m: length()? },
            3 => Shape::Step { height_m: height()? },
            4 => Shape::Ramp { height_m: height()?, length_m: length()? },
            _ => Shape::Washboard {
                amplitude_m: amplitude()?,
                wavelength_m: wavelength()?,
                length_m: length()?,
            },
        };
        shape.check().map_err(|e| terrain_err(f, e))?;
        Ok(Feature { shape, at_m: f.finite("at_m", self.at_m)?, track })
    }
}

fn features(f: &Fields, list: &[FeatureToml]) -> Result<Vec<Feature>, FieldError> {
    list.iter().enumerate().map(|(i, t)| t.validate(&f.table(&format!("feature[{i}]")))).collect()
}

impl SectionToml {
    fn validate(&self, f: &Fields, dx_m: f64) -> Result<Section, FieldError> {
        if !(self.length_m > dx_m) {
            return Err(f.err(
                "length_m",
                format!("must exceed dx_m = {} m, found {}", num(dx_m), num(self.length_m)),
            ));
        }
        Ok(Section {
            length_m: self.length_m,
            roughness: roughness(
                f,
                &self.class,
                self.gd_n0_m3,
                [self.coherence_omega_p_radpm, self.coherence_p],
            )?,
            features: features(f, &self.feature)?,
        })
    }
}

impl TerrainToml {
    /// The generation grid: the presets' defaults with this table's keys.
    fn grid(&self, f: &Fields) -> Result<RouteGrid, FieldError> {
        let mut grid = presets::default_grid(self.seed.unwrap_or(1));
        let pos = |k: &str, v: Option<f64>, d: f64| f.positive(k, v.unwrap_or(d));
        grid.dx_m = pos("dx_m", self.dx_m, grid.dx_m)?;
        grid.waviness = pos("waviness", self.waviness, grid.waviness)?;
        grid.track_width_m = pos("track_width_m", self.track_width_m, grid.track_width_m)?;
        grid.run_in_m = f.non_negative("run_in_m", self.run_in_m.unwrap_or(grid.run_in_m))?;
        if let Some([lo, hi]) = self.band_cpm {
            if !(lo > 0.0 && hi > lo && hi.is_finite()) {
                return Err(f.err(
                    "band_cpm",
                    format!("needs 0 < low < high, found [{}, {}]", num(lo), num(hi)),
                ));
            }
            grid.band_cpm = (lo, hi);
        }
        Ok(grid)
    }

    /// The one source this table names: a preset, a file, sections, or one section's roughness
    /// and features.
    fn source(
        &self,
        f: &Fields,
        grid: &RouteGrid,
        base: &Path,
    ) -> Result<TerrainSource, FieldError> {
        let one_section = self.class.is_some() || self.gd_n0_m3.is_some() || self.feature.is_some();
        let chosen =
            [self.preset.is_some(), self.file.is_some(), one_section, self.section.is_some()];
        match chosen.iter().filter(|b| **b).count() {
            0 => {
                return Err(f.err(
                    "preset",
                    "give one of preset, class, gd_n0_m3, feature, section or file",
                ))
            }
            1 => {}
            _ => {
                return Err(f.err(
                    "preset",
                    "give only one of preset, file, class/gd_n0_m3/feature, section",
                ))
            }
        }
        if !one_section {
            // Keys of a one-section terrain would be silently ignored beside the other sources.
            let given = [
                ("length_m", self.length_m.is_some()),
                ("coherence_omega_p_radpm", self.coherence_omega_p_radpm.is_some()),
                ("coherence_p", self.coherence_p.is_some()),
            ];
            if let Some((key, _)) = given.iter().find(|(_, g)| *g) {
                let source =
                    ["preset", "file", "", "section"][chosen.iter().position(|b| *b).unwrap_or(0)];
                return Err(f.err(
                    key,
                    format!(
                        "belongs to a one-section terrain (class, gd_n0_m3 or feature), not to \
                         `{source}` (which sets its own)"
                    ),
                ));
            }
        }
        if let Some(p) = &self.preset {
            presets::preset(p).map_err(|e| terrain_err(f, e))?;
            return Ok(TerrainSource::Preset(p.clone()));
        }
        if let Some(file) = &self.file {
            return Ok(TerrainSource::File(base.join(file)));
        }
        if let Some(sections) = &self.section {
            return sections
                .iter()
                .enumerate()
                .map(|(i, s)| s.validate(&f.table(&format!("section[{i}]")), grid.dx_m))
                .collect::<Result<_, _>>()
                .map(TerrainSource::Sections);
        }
        let length_m = f.positive("length_m", f.required("length_m", self.length_m)?)?;
        if grid.dx_m >= length_m {
            return Err(f.err(
                "dx_m",
                format!("{} m is not below length_m = {} m", num(grid.dx_m), num(length_m)),
            ));
        }
        Ok(TerrainSource::Sections(vec![Section {
            length_m,
            roughness: roughness(
                f,
                &self.class,
                self.gd_n0_m3,
                [self.coherence_omega_p_radpm, self.coherence_p],
            )?,
            features: features(f, self.feature.as_deref().unwrap_or_default())?,
        }]))
    }
}

impl TerrainSpec {
    /// Check a terrain table; `f` says where it is (file and key prefix), `base` resolves a
    /// relative `file`.
    pub fn validate(raw: &TerrainToml, f: &Fields, base: &Path) -> Result<Self, FieldError> {
        let grid = raw.grid(f)?;
        let source = raw.source(f, &grid, base)?;
        // The route's size, before any of it is generated.
        if let TerrainSource::Sections(sections) = &source {
            let total = grid.run_in_m + sections.iter().map(|s| s.length_m).sum::<f64>();
            let field = if raw.section.is_some() { "section" } else { "length_m" };
            route_samples(total, grid.dx_m, field).map_err(|e| terrain_err(f, e))?;
        }
        let nyquist = 0.5 / grid.dx_m;
        if grid.band_cpm.1 > nyquist {
            return Err(f.err(
                "band_cpm",
                format!(
                    "upper limit {} cycle/m is above the Nyquist limit {} cycle/m of dx_m = {} m",
                    num(grid.band_cpm.1),
                    num(nyquist),
                    num(grid.dx_m)
                ),
            ));
        }
        Ok(Self {
            source,
            grid,
            width_m: f.positive("width_m", raw.width_m.unwrap_or(8.0))?,
            dy_m: f.positive("dy_m", raw.dy_m.unwrap_or(0.1))?,
        })
    }

    /// Read and check a terrain file's text (a features file); `file` names it in errors.
    pub fn from_toml(file: &str, text: &str, base: &Path) -> Result<Self, FieldError> {
        let raw: TerrainToml = fieldcheck::from_toml(file, text)?;
        Self::validate(&raw, &Fields::new(file), base)
    }

    /// Check a terrain table built in code (the `honker terrain` flags); `file` names its origin.
    pub fn from_table(t: &toml::Table, file: &str, base: &Path) -> Result<Self, FieldError> {
        let raw = TerrainToml::deserialize(toml::Value::Table(t.clone()))
            .map_err(|e| fieldcheck::message_error(file, e.message()))?;
        Self::validate(&raw, &Fields::new(file), base)
    }

    /// The two-track profile this terrain describes.
    pub fn profile(&self) -> Result<Profile, TerrainError> {
        match &self.source {
            TerrainSource::Preset(p) => build_route(&presets::preset(p)?, &self.grid),
            TerrainSource::Sections(s) => build_route(s, &self.grid),
            TerrainSource::File(f) => {
                let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
                match ext.as_str() {
                    "csv" => crate::io::read_csv(f, self.grid.track_width_m),
                    "crg" => Ok(crate::crg::read(f)?.tracks(self.grid.track_width_m)),
                    "png" => Ok(crate::io::read_png(f)?.tracks(self.grid.track_width_m)),
                    _ => Err(TerrainError::new(
                        format!("{}", f.display()),
                        "unknown extension (csv, crg or png)",
                    )),
                }
            }
        }
    }

    /// The heightfield rapier and the renderer use: the profile extruded laterally (so that the
    /// wheel tracks carry exactly the profile's heights), or the PNG's own grid.
    pub fn heightfield(&self, profile: &Profile) -> Result<HeightField, TerrainError> {
        if let TerrainSource::File(f) = &self.source {
            if f.extension().and_then(|e| e.to_str()).map(|e| e.eq_ignore_ascii_case("png"))
                == Some(true)
            {
                return crate::io::read_png(f);
            }
        }
        HeightField::from_profile(profile, self.width_m, self.dy_m)
    }
}
