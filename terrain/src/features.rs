//! Discrete road features and routes made of sections.

use crate::iso::{IsoProfile, RoadClass};
use crate::{Profile, TerrainError};
use fieldcheck::check::num;

/// Which wheel track a feature lies on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Track {
    /// Both tracks.
    Both,
    /// The left track only.
    Left,
    /// The right track only.
    Right,
}

/// A feature's shape. Dimensions in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// `A sin(2 pi s / lambda)` over `length_m`.
    Sine {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Wavelength, m.
        wavelength_m: f64,
        /// Extent, m.
        length_m: f64,
    },
    /// A raised-cosine bump `h (1 - cos(2 pi s / L)) / 2`.
    CosineBump {
        /// Height, m.
        height_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// A raised-cosine hole of `depth_m`.
    Pothole {
        /// Depth, m (positive is down).
        depth_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// A step up (or down, negative) that stays.
    Step {
        /// Height, m.
        height_m: f64,
    },
    /// A linear ramp to `height_m` over `length_m` that stays.
    Ramp {
        /// Height gained, m.
        height_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// Corrugation: ripples `A (1 - cos(2 pi s / lambda)) / 2` over `length_m`.
    Washboard {
        /// Ripple height, m.
        amplitude_m: f64,
        /// Ripple spacing, m.
        wavelength_m: f64,
        /// Extent, m.
        length_m: f64,
    },
}

/// A feature placed along a route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feature {
    /// Shape and dimensions.
    pub shape: Shape,
    /// Where it starts, m from the start of its section.
    pub at_m: f64,
    /// Which track.
    pub track: Track,
}

impl Shape {
    /// Height (m) at `s` (m) from the feature's start.
    pub fn height(&self, s: f64) -> f64 {
        use std::f64::consts::PI;
        match *self {
            Shape::Sine { amplitude_m, wavelength_m, length_m } => {
                if (0.0..=length_m).contains(&s) {
                    amplitude_m * (2.0 * PI * s / wavelength_m).sin()
                } else {
                    0.0
                }
            }
            Shape::CosineBump { height_m, length_m } => {
                if (0.0..=length_m).contains(&s) {
                    0.5 * height_m * (1.0 - (2.0 * PI * s / length_m).cos())
                } else {
                    0.0
                }
            }
            Shape::Pothole { depth_m, length_m } => {
                if (0.0..=length_m).contains(&s) {
                    -0.5 * depth_m * (1.0 - (2.0 * PI * s / length_m).cos())
                } else {
                    0.0
                }
            }
            Shape::Step { height_m } => {
                if s >= 0.0 {
                    height_m
                } else {
                    0.0
                }
            }
            Shape::Ramp { height_m, length_m } => {
                if s <= 0.0 {
                    0.0
                } else if s >= length_m {
                    height_m
                } else {
                    height_m * s / length_m
                }
            }
            Shape::Washboard { amplitude_m, wavelength_m, length_m } => {
                if (0.0..=length_m).contains(&s) {
                    0.5 * amplitude_m * (1.0 - (2.0 * PI * s / wavelength_m).cos())
                } else {
                    0.0
                }
            }
        }
    }

    /// Check the dimensions; errors name the field. Heights, depths and amplitudes are finite
    /// and at most [`MAX_FEATURE_HEIGHT_M`] in magnitude, lengths and wavelengths positive and at
    /// most [`MAX_FEATURE_LENGTH_M`].
    pub fn check(&self) -> Result<(), TerrainError> {
        let height = |f: &str, v: f64| {
            if v.is_finite() && v.abs() <= MAX_FEATURE_HEIGHT_M {
                Ok(())
            } else {
                Err(TerrainError::new(
                    f,
                    format!(
                        "must be a finite number within {MAX_FEATURE_HEIGHT_M} m, found {}",
                        num(v)
                    ),
                ))
            }
        };
        let length = |f: &str, v: f64| {
            TerrainError::check_positive(f, v)?;
            if v <= MAX_FEATURE_LENGTH_M {
                Ok(())
            } else {
                Err(TerrainError::new(f, format!("{v:?} m is above {MAX_FEATURE_LENGTH_M:?} m")))
            }
        };
        match *self {
            Shape::Sine { amplitude_m, wavelength_m, length_m }
            | Shape::Washboard { amplitude_m, wavelength_m, length_m } => {
                height("amplitude_m", amplitude_m)?;
                length("wavelength_m", wavelength_m)?;
                length("length_m", length_m)
            }
            Shape::CosineBump { height_m, length_m } | Shape::Ramp { height_m, length_m } => {
                height("height_m", height_m)?;
                length("length_m", length_m)
            }
            Shape::Pothole { depth_m, length_m } => {
                height("depth_m", depth_m)?;
                length("length_m", length_m)
            }
            Shape::Step { height_m } => height("height_m", height_m),
        }
    }
}

/// The largest height, depth or amplitude of a feature, m: a vehicle's wheel meets nothing
/// taller (a step of 10 m is a wall).
pub const MAX_FEATURE_HEIGHT_M: f64 = 10.0;
/// The longest feature, m.
pub const MAX_FEATURE_LENGTH_M: f64 = 1e5;
/// The most samples a generated profile may have (two tracks of 8-byte heights: 320 MB; a
/// 1000 km route at 5 cm).
pub const MAX_PROFILE_SAMPLES: f64 = 2e7;

/// The number of samples of a route of `total_m` (m) at `dx_m` (m), or an error naming `field`
/// past [`MAX_PROFILE_SAMPLES`].
pub fn route_samples(total_m: f64, dx_m: f64, field: &str) -> Result<usize, TerrainError> {
    let n = (total_m / dx_m).round() + 1.0;
    if !(n <= MAX_PROFILE_SAMPLES) {
        return Err(TerrainError::new(
            field,
            format!(
                "{total_m:?} m at dx_m = {dx_m:?} m is {n:.3e} samples, above the limit of \
                 {MAX_PROFILE_SAMPLES:.0e} (320 MB); shorten the route or lengthen dx_m"
            ),
        ));
    }
    Ok(n as usize)
}

/// Roughness of a section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roughness {
    /// Gd(n0), m³.
    pub gd_n0_m3: f64,
    /// Coherence shape of the class, if any.
    pub coherence: Option<(f64, f64)>,
}

impl Roughness {
    /// A class's roughness.
    pub fn class(c: RoadClass) -> Self {
        Self { gd_n0_m3: c.gd_n0_m3(), coherence: c.coherence_shape() }
    }
}

/// A stretch of route: its length, optional random roughness and its features.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Length, m.
    pub length_m: f64,
    /// ISO 8608 roughness of the section, if any.
    pub roughness: Option<Roughness>,
    /// Features, positioned from the section's start.
    pub features: Vec<Feature>,
}

/// Grid and generator settings common to a route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RouteGrid {
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Distance between the tracks, m.
    pub track_width_m: f64,
    /// Waviness w of the roughness (PSD slope is -w; dimensionless).
    pub waviness: f64,
    /// Roughness band, cycle/m.
    pub band_cpm: (f64, f64),
    /// Seed (section i uses seed + i).
    pub seed: u64,
    /// Flat run-in before the first section, m (the vehicle starts there).
    pub run_in_m: f64,
}

/// Build a route's profile: a flat run-in, then each section's roughness and features.
pub fn build_route(sections: &[Section], grid: &RouteGrid) -> Result<Profile, TerrainError> {
    if sections.is_empty() {
        return Err(TerrainError::new("section", "a route needs at least one section"));
    }
    let total: f64 = grid.run_in_m + sections.iter().map(|s| s.length_m).sum::<f64>();
    let n = route_samples(total, grid.dx_m, "length_m")?;
    let mut p = Profile::flat(n, grid.dx_m, grid.track_width_m);
    let mut start = grid.run_in_m;
    for (i, sec) in sections.iter().enumerate() {
        if !(sec.length_m.is_finite() && sec.length_m > grid.dx_m) {
            return Err(TerrainError::new(
                format!("section[{i}].length_m"),
                format!("must exceed dx_m = {} m, found {}", num(grid.dx_m), num(sec.length_m)),
            ));
        }
        let k0 = (start / grid.dx_m).round() as usize;
        if let Some(r) = sec.roughness {
            let iso = IsoProfile {
                gd_n0_m3: r.gd_n0_m3,
                waviness: grid.waviness,
                n_min_cpm: grid.band_cpm.0.max(1.0 / sec.length_m),
                n_max_cpm: grid.band_cpm.1,
                length_m: sec.length_m,
                dx_m: grid.dx_m,
                track_width_m: grid.track_width_m,
                coherence: r.coherence,
                seed: grid.seed.wrapping_add(i as u64),
            };
            let rough = iso
                .generate()
                .map_err(|e| TerrainError::new(format!("section[{i}].{}", e.field), e.message))?;
            // Taper the roughness in and out over 5 m so that sections join without steps.
            let taper = (5.0 / grid.dx_m) as usize;
            let m = rough.len();
            for k in 0..m {
                let w = taper_weight(k, m, taper);
                if let (Some(l), Some(r)) = (p.left_m.get_mut(k0 + k), Some(rough.right_m[k] * w)) {
                    *l += rough.left_m[k] * w;
                    p.right_m[k0 + k] += r;
                }
            }
        }
        for (j, f) in sec.features.iter().enumerate() {
            f.shape.check().map_err(|e| {
                TerrainError::new(format!("section[{i}].feature[{j}].{}", e.field), e.message)
            })?;
            let a = start + f.at_m;
            for k in 0..n {
                let x = k as f64 * grid.dx_m;
                let h = f.shape.height(x - a);
                if h != 0.0 {
                    if f.track != Track::Right {
                        p.left_m[k] += h;
                    }
                    if f.track != Track::Left {
                        p.right_m[k] += h;
                    }
                }
            }
        }
        start += sec.length_m;
    }
    Ok(p)
}

fn taper_weight(k: usize, m: usize, taper: usize) -> f64 {
    if taper == 0 {
        return 1.0;
    }
    let edge = k.min(m - 1 - k);
    if edge >= taper {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * edge as f64 / taper as f64).cos())
    }
}
