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
//! class = "D"
//! [[excitation.terrain.section.feature]]
//! kind = "bump"             # sine, bump, pothole, step, ramp, washboard
//! at_m = 40.0
//! height_m = 0.08
//! length_m = 1.0
//! track = "left"            # both (default), left, right
//! ```

use std::path::{Path, PathBuf};

use crate::features::{build_route, Feature, Roughness, RouteGrid, Section, Shape, Track};
use crate::iso::RoadClass;
use crate::{presets, HeightField, Profile, TerrainError};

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

type FieldResult<T> = Result<T, (String, String)>;

fn num(t: &toml::Table, k: &str) -> FieldResult<Option<f64>> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Float(f)) if f.is_finite() => Ok(Some(*f)),
        Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
        Some(v) => Err((
            k.to_string(),
            format!("expected a finite number, found {v}"),
        )),
    }
}

fn string(t: &toml::Table, k: &str) -> FieldResult<Option<String>> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err((k.to_string(), format!("expected a string, found {v}"))),
    }
}

fn only(t: &toml::Table, allowed: &[&str], prefix: &str) -> FieldResult<()> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err((
                format!("{prefix}{k}"),
                format!("unknown key (allowed: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn roughness(t: &toml::Table, prefix: &str) -> FieldResult<Option<Roughness>> {
    let class = string(t, "class")?;
    let gd = num(t, "gd_n0_m3")?;
    match (class, gd) {
        (Some(_), Some(_)) => Err((
            format!("{prefix}gd_n0_m3"),
            "give class or gd_n0_m3, not both".into(),
        )),
        (Some(c), None) => {
            let c = RoadClass::parse(&c).map_err(|e| (format!("{prefix}class"), e.message))?;
            Ok(Some(Roughness::class(c)))
        }
        (None, Some(g)) => {
            if g <= 0.0 {
                return Err((
                    format!("{prefix}gd_n0_m3"),
                    format!("must be > 0, found {g}"),
                ));
            }
            Ok(Some(Roughness {
                gd_n0_m3: g,
                coherence: None,
            }))
        }
        (None, None) => Ok(None),
    }
}

fn feature(t: &toml::Table, prefix: &str) -> FieldResult<Feature> {
    only(
        t,
        &[
            "kind",
            "at_m",
            "track",
            "amplitude_m",
            "wavelength_m",
            "length_m",
            "height_m",
            "depth_m",
        ],
        prefix,
    )?;
    let kind = string(t, "kind")?.ok_or((format!("{prefix}kind"), "missing".to_string()))?;
    let at_m = num(t, "at_m")?.ok_or((format!("{prefix}at_m"), "missing".to_string()))?;
    let track = match string(t, "track")?.as_deref() {
        None | Some("both") => Track::Both,
        Some("left") => Track::Left,
        Some("right") => Track::Right,
        Some(o) => {
            return Err((
                format!("{prefix}track"),
                format!("unknown track `{o}` (both, left, right)"),
            ))
        }
    };
    let need = |k: &str| -> FieldResult<f64> {
        num(t, k)?.ok_or((
            format!("{prefix}{k}"),
            format!("missing (needed by kind = \"{kind}\")"),
        ))
    };
    let shape = match kind.as_str() {
        "sine" => Shape::Sine {
            amplitude_m: need("amplitude_m")?,
            wavelength_m: need("wavelength_m")?,
            length_m: need("length_m")?,
        },
        "bump" => Shape::CosineBump {
            height_m: need("height_m")?,
            length_m: need("length_m")?,
        },
        "pothole" => Shape::Pothole {
            depth_m: need("depth_m")?,
            length_m: need("length_m")?,
        },
        "step" => Shape::Step {
            height_m: need("height_m")?,
        },
        "ramp" => Shape::Ramp {
            height_m: need("height_m")?,
            length_m: need("length_m")?,
        },
        "washboard" => Shape::Washboard {
            amplitude_m: need("amplitude_m")?,
            wavelength_m: need("wavelength_m")?,
            length_m: need("length_m")?,
        },
        o => {
            return Err((
                format!("{prefix}kind"),
                format!("unknown feature `{o}` (sine, bump, pothole, step, ramp, washboard)"),
            ))
        }
    };
    shape
        .check()
        .map_err(|e| (format!("{prefix}{}", e.field), e.message))?;
    Ok(Feature { shape, at_m, track })
}

fn features(t: &toml::Table, prefix: &str) -> FieldResult<Vec<Feature>> {
    match t.get("feature") {
        None => Ok(vec![]),
        Some(toml::Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, v)| match v {
                toml::Value::Table(ft) => feature(ft, &format!("{prefix}feature[{i}].")),
                _ => Err((format!("{prefix}feature[{i}]"), "expected a table".into())),
            })
            .collect(),
        Some(_) => Err((
            format!("{prefix}feature"),
            "expected an array of tables ([[feature]])".into(),
        )),
    }
}

const KEYS: [&str; 15] = [
    "preset",
    "class",
    "gd_n0_m3",
    "file",
    "length_m",
    "dx_m",
    "seed",
    "band_cpm",
    "waviness",
    "track_width_m",
    "run_in_m",
    "width_m",
    "dy_m",
    "section",
    "feature",
];

impl TerrainSpec {
    /// Read a terrain table; `base` resolves a relative `file`. Errors are `(key, message)`.
    pub fn from_table(t: &toml::Table, base: &Path) -> Result<Self, (String, String)> {
        only(t, &KEYS, "")?;
        let seed = match t.get("seed") {
            None => 1,
            Some(toml::Value::Integer(i)) if *i >= 0 => *i as u64,
            Some(v) => {
                return Err((
                    "seed".into(),
                    format!("expected a non-negative integer, found {v}"),
                ))
            }
        };
        let mut grid = presets::default_grid(seed);
        let pos = |k: &str, v: Option<f64>, d: f64| -> FieldResult<f64> {
            let x = v.unwrap_or(d);
            if x > 0.0 {
                Ok(x)
            } else {
                Err((k.to_string(), format!("must be > 0, found {x}")))
            }
        };
        grid.dx_m = pos("dx_m", num(t, "dx_m")?, grid.dx_m)?;
        grid.waviness = pos("waviness", num(t, "waviness")?, grid.waviness)?;
        grid.track_width_m = pos(
            "track_width_m",
            num(t, "track_width_m")?,
            grid.track_width_m,
        )?;
        grid.run_in_m = num(t, "run_in_m")?.unwrap_or(grid.run_in_m);
        if grid.run_in_m < 0.0 {
            return Err((
                "run_in_m".into(),
                format!("must be >= 0, found {}", grid.run_in_m),
            ));
        }
        if let Some(b) = t.get("band_cpm") {
            let arr = b.as_array().filter(|a| a.len() == 2).ok_or((
                "band_cpm".to_string(),
                "expected [low, high] in cycle/m".to_string(),
            ))?;
            let v: Vec<f64> = arr
                .iter()
                .map(|x| {
                    x.as_float()
                        .or(x.as_integer().map(|i| i as f64))
                        .unwrap_or(f64::NAN)
                })
                .collect();
            if !(v[0] > 0.0 && v[1] > v[0]) {
                return Err((
                    "band_cpm".into(),
                    format!("needs 0 < low < high, found {v:?}"),
                ));
            }
            grid.band_cpm = (v[0], v[1]);
        }
        let width_m = pos("width_m", num(t, "width_m")?, 8.0)?;
        let dy_m = pos("dy_m", num(t, "dy_m")?, 0.1)?;
        let preset = string(t, "preset")?;
        let file = string(t, "file")?;
        let top_rough = roughness(t, "")?;
        let sections_given = t.contains_key("section");
        let chosen = [
            preset.is_some(),
            file.is_some(),
            top_rough.is_some() || t.contains_key("feature"),
            sections_given,
        ]
        .iter()
        .filter(|b| **b)
        .count();
        if chosen == 0 {
            return Err((
                "preset".into(),
                "give one of preset, class, gd_n0_m3, feature, section or file".into(),
            ));
        }
        if chosen > 1 {
            return Err((
                "preset".into(),
                "give only one of preset, file, class/gd_n0_m3/feature, section".into(),
            ));
        }
        let source = if let Some(p) = preset {
            presets::preset(&p).map_err(|e| (e.field, e.message))?;
            TerrainSource::Preset(p)
        } else if let Some(f) = file {
            TerrainSource::File(base.join(f))
        } else if sections_given {
            let arr = t.get("section").and_then(|v| v.as_array()).ok_or((
                "section".to_string(),
                "expected [[section]] tables".to_string(),
            ))?;
            let mut out = Vec::new();
            for (i, v) in arr.iter().enumerate() {
                let prefix = format!("section[{i}].");
                let st = v
                    .as_table()
                    .ok_or((format!("section[{i}]"), "expected a table".to_string()))?;
                only(st, &["length_m", "class", "gd_n0_m3", "feature"], &prefix)?;
                let length_m = num(st, "length_m")?
                    .ok_or((format!("{prefix}length_m"), "missing".to_string()))?;
                if !(length_m > grid.dx_m) {
                    return Err((
                        format!("{prefix}length_m"),
                        format!("must exceed dx_m = {} m, found {length_m}", grid.dx_m),
                    ));
                }
                out.push(Section {
                    length_m,
                    roughness: roughness(st, &prefix)?,
                    features: features(st, &prefix)?,
                });
            }
            TerrainSource::Sections(out)
        } else {
            let length_m =
                num(t, "length_m")?.ok_or(("length_m".to_string(), "missing".to_string()))?;
            if !(length_m > 0.0) {
                return Err(("length_m".into(), format!("must be > 0, found {length_m}")));
            }
            if grid.dx_m >= length_m {
                return Err((
                    "dx_m".into(),
                    format!("{} m is not below length_m = {length_m} m", grid.dx_m),
                ));
            }
            TerrainSource::Sections(vec![Section {
                length_m,
                roughness: top_rough,
                features: features(t, "")?,
            }])
        };
        let nyquist = 0.5 / grid.dx_m;
        if grid.band_cpm.1 > nyquist {
            return Err((
                "band_cpm".into(),
                format!(
                    "upper limit {} cycle/m is above the Nyquist limit {nyquist} cycle/m of dx_m = {} m",
                    grid.band_cpm.1, grid.dx_m
                ),
            ));
        }
        Ok(Self {
            source,
            grid,
            width_m,
            dy_m,
        })
    }

    /// The two-track profile this terrain describes.
    pub fn profile(&self) -> Result<Profile, TerrainError> {
        match &self.source {
            TerrainSource::Preset(p) => build_route(&presets::preset(p)?, &self.grid),
            TerrainSource::Sections(s) => build_route(s, &self.grid),
            TerrainSource::File(f) => {
                let ext = f
                    .extension()
                    .and_then(|e| e.to_str())
                    .unwrap_or("")
                    .to_ascii_lowercase();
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
            if f.extension()
                .and_then(|e| e.to_str())
                .map(|e| e.eq_ignore_ascii_case("png"))
                == Some(true)
            {
                return crate::io::read_png(f);
            }
        }
        HeightField::from_profile(profile, self.width_m, self.dy_m)
    }
}
