//! ISO 8608 random road profiles by harmonic superposition (evaluated with an inverse FFT).

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::{Profile, TerrainError};
use fieldcheck::check::num;

/// Reference spatial frequency of ISO 8608, cycle/m.
pub const N0_CPM: f64 = 0.1;

/// ISO 8608 road classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// All classes in order.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Parse "A".."H" (case-insensitive).
    pub fn parse(s: &str) -> Result<Self, TerrainError> {
        let idx = ["A", "B", "C", "D", "E", "F", "G", "H"]
            .iter()
            .position(|c| c.eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                TerrainError::new("class", format!("unknown ISO 8608 class `{s}` (A to H)"))
            })?;
        Ok(Self::ALL[idx])
    }

    /// The class's geometric-mean Gd(n0), m³ (A 16e-6, each class 4 times the last).
    pub fn gd_n0_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class limits of Gd(n0), m³ (a factor 2 either side of the mean).
    pub fn limits_m3(self) -> (f64, f64) {
        (0.5 * self.gd_n0_m3(), 2.0 * self.gd_n0_m3())
    }

    /// Shape of the left/right coherence `(Omega_p rad/m, p)` after Ammon for classes A-E
    /// (Project Chrono's table); `None` (uncorrelated tracks) for F-H.
    pub fn coherence_shape(self) -> Option<(f64, f64)> {
        match self {
            RoadClass::A => Some((8.5, 3.5)),
            RoadClass::B => Some((5.3, 2.2)),
            RoadClass::C => Some((3.0, 1.3)),
            RoadClass::D => Some((1.6, 0.8)),
            RoadClass::E => Some((0.8, 0.5)),
            _ => None,
        }
    }
}

/// Parameters of a random two-track ISO 8608 profile. Units in each field.
#[derive(Clone, Debug, PartialEq)]
pub struct IsoProfile {
    /// Gd(n0), m³.
    pub gd_n0_m3: f64,
    /// Waviness w (PSD slope is -w; dimensionless), default 2.
    pub waviness: f64,
    /// Lowest spatial frequency generated, cycle/m (default 0.05 off-road, 0.01 on-road).
    pub n_min_cpm: f64,
    /// Highest spatial frequency generated, cycle/m (default 10).
    pub n_max_cpm: f64,
    /// Profile length, m.
    pub length_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Lateral distance between the two tracks, m.
    pub track_width_m: f64,
    /// Coherence shape `(Omega_p rad/m, p)`; `None` makes the tracks independent.
    pub coherence: Option<(f64, f64)>,
    /// Seed of the phases.
    pub seed: u64,
}

impl IsoProfile {
    /// An off-road profile of a class (band 0.05 to 10 cycle/m, w = 2, the class's coherence).
    pub fn class(class: RoadClass, length_m: f64, dx_m: f64, seed: u64) -> Self {
        Self {
            gd_n0_m3: class.gd_n0_m3(),
            waviness: 2.0,
            n_min_cpm: 0.05,
            n_max_cpm: 10.0,
            length_m,
            dx_m,
            track_width_m: 1.63,
            coherence: class.coherence_shape(),
            seed,
        }
    }

    /// Gd(n) of these parameters, m³.
    pub fn gd(&self, n_cpm: f64) -> f64 {
        self.gd_n0_m3 * (n_cpm / N0_CPM).powf(-self.waviness)
    }

    /// Coherence between the tracks at spatial frequency `n_cpm` (cycle/m):
    /// `xi = (1 + (Omega b / Omega_p)^w)^-p` with `Omega = 2 pi n` (rad/m) and `b` the track width.
    /// This is the magnitude of the normalised cross-spectrum (its square is the
    /// magnitude-squared coherence).
    pub fn coherence_at(&self, n_cpm: f64) -> f64 {
        match self.coherence {
            None => 0.0,
            Some((omega_p, p)) => {
                let omega = 2.0 * PI * n_cpm;
                (1.0 + (omega * self.track_width_m / omega_p).powf(self.waviness)).powf(-p)
            }
        }
    }

    /// Check the parameters; errors name the field.
    pub fn check(&self) -> Result<(), TerrainError> {
        let pos = TerrainError::check_positive;
        pos("gd_n0_m3", self.gd_n0_m3)?;
        pos("waviness", self.waviness)?;
        pos("length_m", self.length_m)?;
        pos("dx_m", self.dx_m)?;
        pos("track_width_m", self.track_width_m)?;
        pos("band_cpm", self.n_min_cpm)?;
        if self.dx_m >= self.length_m {
            return Err(TerrainError::new(
                "dx_m",
                format!("{} m is not below length_m = {} m", num(self.dx_m), num(self.length_m)),
            ));
        }
        if self.n_max_cpm <= self.n_min_cpm {
            return Err(TerrainError::new(
                "band_cpm",
                format!("upper limit {} is not above lower {}", self.n_max_cpm, self.n_min_cpm),
            ));
        }
        let nyquist = 0.5 / self.dx_m;
        if self.n_max_cpm > nyquist {
            return Err(TerrainError::new(
                "band_cpm",
                format!(
                    "upper limit {} cycle/m is above the Nyquist limit {} cycle/m of dx_m = {} m",
                    num(self.n_max_cpm),
                    num(nyquist),
                    num(self.dx_m)
                ),
            ));
        }
        if self.n_min_cpm < 1.0 / self.length_m {
            return Err(TerrainError::new(
                "band_cpm",
                format!(
                    "lower limit {} cycle/m is below 1/length_m = {} cycle/m",
                    self.n_min_cpm,
                    1.0 / self.length_m
                ),
            ));
        }
        if let Some((op, p)) = self.coherence {
            pos("coherence", op)?;
            pos("coherence", p)?;
        }
        Ok(())
    }

    /// Generate the two tracks.
    ///
    /// Harmonic superposition `h(x) = sum_k sqrt(2 Gd(n_k) dn) cos(2 pi n_k x + phi_k)` on the
    /// frequencies `n_k = k / L` of the profile's own period (so that `dn = 1 / L`), phases uniform
    /// in [0, 2 pi). The one-sided PSD of the result is Gd(n): each cosine of amplitude `A` carries
    /// variance `A² / 2 = Gd dn`. The right track shares each left phase with weight `xi(n)` and
    /// adds an independent phase with weight `sqrt(1 - xi²)`, so its PSD is Gd as well and the
    /// normalised cross-spectrum is `xi`. Evaluated exactly with an inverse FFT.
    pub fn generate(&self) -> Result<Profile, TerrainError> {
        self.check()?;
        let n = (self.length_m / self.dx_m).round() as usize + 1;
        let period = n as f64 * self.dx_m;
        let dn = 1.0 / period;
        let k_min = (self.n_min_cpm / dn).ceil().max(1.0) as usize;
        let k_max = ((self.n_max_cpm / dn).floor() as usize).min(n / 2);
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut left = vec![Complex::new(0.0, 0.0); n];
        let mut right = vec![Complex::new(0.0, 0.0); n];
        for k in k_min..=k_max {
            let nk = k as f64 * dn;
            let amp = (2.0 * self.gd(nk) * dn).sqrt();
            let phi: f64 = rng.random::<f64>() * 2.0 * PI;
            let psi: f64 = rng.random::<f64>() * 2.0 * PI;
            let xi = self.coherence_at(nk);
            left[k] = Complex::from_polar(amp, phi);
            right[k] = Complex::from_polar(amp * xi, phi)
                + Complex::from_polar(amp * (1.0 - xi * xi).sqrt(), psi);
        }
        let mut planner = FftPlanner::new();
        let fft = planner.plan_fft_inverse(n);
        fft.process(&mut left);
        fft.process(&mut right);
        Ok(Profile {
            dx_m: self.dx_m,
            x0_m: 0.0,
            track_width_m: self.track_width_m,
            left_m: left.iter().map(|c| c.re).collect(),
            right_m: right.iter().map(|c| c.re).collect(),
        })
    }
}
