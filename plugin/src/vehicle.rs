//! The vehicle of the 7-DOF model (docs/MODEL.md §1): its parameters, shared by the reference model,
//! the rapier Honker and the model-based controllers (all read them from `assets/honker.urdf`),
//! and its linear equations of motion about static equilibrium ([`VehicleParams::linear`]).
//!
//! Coordinates `q = [z, phi, theta, z01, phi01, z02, phi02]`: body heave, roll, pitch; front axle
//! heave and roll; rear axle heave and roll.
//!
//! ```text
//! M q'' = - sum_i H_i^T (k_i H_i q + T_i) - sum_j Ht_j^T (kt_j (Ht_j q - zeta_j) + ct_j (Ht_j q' - zeta_j'))
//! ```
//!
//! with `H_i` the spring and damper rows (i = FL FR RL RR), `Ht_j` the tyre rows, `T_i` the damper
//! forces (tension positive) and `zeta_j` the road under wheel j. Tyre-load change, compression
//! positive: `dN_j = -(kt_j (Ht_j q - zeta_j) + ct_j (Ht_j q' - zeta_j'))`.

use crate::metrics::G_MPS2;
use fieldcheck::check;
use nalgebra::{DMatrix, DVector};

/// The Honker 2000's parameters. Defaults: docs/MODEL.md §1 (the paper's values).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct VehicleParams {
    /// Sprung mass (body on frame), kg.
    pub body_mass_kg: f64,
    /// Body roll inertia about its centre of mass, kg m².
    pub body_roll_inertia_kgm2: f64,
    /// Body pitch inertia about its centre of mass, kg m².
    pub body_pitch_inertia_kgm2: f64,
    /// Front axle mass with its wheels (unsprung), kg.
    pub front_axle_mass_kg: f64,
    /// Rear axle mass with its wheels (unsprung), kg.
    pub rear_axle_mass_kg: f64,
    /// Front axle roll inertia, kg m².
    pub front_axle_roll_inertia_kgm2: f64,
    /// Rear axle roll inertia, kg m².
    pub rear_axle_roll_inertia_kgm2: f64,
    /// Leaf-spring rate per corner (FL FR RL RR), N/m.
    pub spring_rate_npm: [f64; 4],
    /// Tyre vertical rate per wheel, N/m.
    pub tyre_rate_npm: [f64; 4],
    /// Tyre vertical damping per wheel, N s/m.
    pub tyre_damping_nspm: [f64; 4],
    /// Body centre of mass to the front axle, m.
    pub front_axle_offset_m: f64,
    /// Body centre of mass to the rear axle, m.
    pub rear_axle_offset_m: f64,
    /// Half the lateral spacing of the springs and dampers (seats), m.
    pub seat_half_spacing_m: f64,
    /// Half the wheel track, m.
    pub half_track_m: f64,
    /// Gravity, m/s².
    pub gravity_mps2: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            body_mass_kg: 2350.0,
            body_roll_inertia_kgm2: 2054.0,
            body_pitch_inertia_kgm2: 11_897.0,
            front_axle_mass_kg: 100.0,
            rear_axle_mass_kg: 100.0,
            front_axle_roll_inertia_kgm2: 64.0,
            rear_axle_roll_inertia_kgm2: 64.0,
            spring_rate_npm: [52_000.0; 4],
            tyre_rate_npm: [284_000.0; 4],
            tyre_damping_nspm: [240.0; 4],
            front_axle_offset_m: 1.45,
            rear_axle_offset_m: 1.45,
            seat_half_spacing_m: 0.515,
            half_track_m: 0.815,
            gravity_mps2: G_MPS2,
        }
    }
}

impl VehicleParams {
    /// Wheelbase, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.front_axle_offset_m + self.rear_axle_offset_m
    }

    /// The wheels' contact points (x forward, y left; m), FL FR RL RR, with the rear axle at
    /// `rear_axle_x_m`: the axles a wheelbase apart, the wheels at plus and minus the half track.
    pub fn wheel_xy_m(&self, rear_axle_x_m: f64) -> [[f64; 2]; 4] {
        let axle_x = [rear_axle_x_m + self.wheelbase_m(), rear_axle_x_m];
        [0, 1, 2, 3].map(|i| {
            let y = if i % 2 == 0 { self.half_track_m } else { -self.half_track_m };
            [axle_x[i / 2], y]
        })
    }

    /// Q_st = (m + m01 + m02) g, the vehicle's weight, N.
    pub fn q_st_n(&self) -> f64 {
        (self.body_mass_kg + self.front_axle_mass_kg + self.rear_axle_mass_kg) * self.gravity_mps2
    }

    /// Static spring loads per corner, N (compression): the body's weight split by the axle
    /// offsets, half to each side.
    pub fn static_spring_load_n(&self) -> [f64; 4] {
        let l = self.wheelbase_m();
        let w = self.body_mass_kg * self.gravity_mps2;
        let front = 0.5 * w * self.rear_axle_offset_m / l;
        let rear = 0.5 * w * self.front_axle_offset_m / l;
        [front, front, rear, rear]
    }

    /// Static tyre loads per wheel, N: spring load plus half the axle's weight.
    pub fn static_tyre_load_n(&self) -> [f64; 4] {
        let s = self.static_spring_load_n();
        let g = self.gravity_mps2;
        let f = 0.5 * self.front_axle_mass_kg * g;
        let r = 0.5 * self.rear_axle_mass_kg * g;
        [s[0] + f, s[1] + f, s[2] + r, s[3] + r]
    }

    /// Static spring compression per corner (the sag), m.
    pub fn static_spring_sag_m(&self) -> [f64; 4] {
        let s = self.static_spring_load_n();
        [0, 1, 2, 3].map(|i| s[i] / self.spring_rate_npm[i])
    }

    /// Static tyre compression per wheel, m.
    pub fn static_tyre_sag_m(&self) -> [f64; 4] {
        let n = self.static_tyre_load_n();
        [0, 1, 2, 3].map(|i| n[i] / self.tyre_rate_npm[i])
    }

    /// The stock damper coefficient for damping ratio `gamma`: `c = gamma 2 sqrt(k1 m)`, N s/m.
    pub fn damping_for_ratio(&self, gamma: f64) -> f64 {
        gamma * 2.0 * (self.spring_rate_npm[0] * self.body_mass_kg).sqrt()
    }

    /// Check every parameter is finite and positive (offsets and spacings too); the error names
    /// the field.
    pub fn check(&self) -> Result<(), crate::Error> {
        self.check_fields().map_err(crate::Error::Invalid)
    }

    fn check_fields(&self) -> Result<(), String> {
        let scalars = [
            ("body_mass_kg", self.body_mass_kg),
            ("body_roll_inertia_kgm2", self.body_roll_inertia_kgm2),
            ("body_pitch_inertia_kgm2", self.body_pitch_inertia_kgm2),
            ("front_axle_mass_kg", self.front_axle_mass_kg),
            ("rear_axle_mass_kg", self.rear_axle_mass_kg),
            ("front_axle_roll_inertia_kgm2", self.front_axle_roll_inertia_kgm2),
            ("rear_axle_roll_inertia_kgm2", self.rear_axle_roll_inertia_kgm2),
            ("front_axle_offset_m", self.front_axle_offset_m),
            ("rear_axle_offset_m", self.rear_axle_offset_m),
            ("seat_half_spacing_m", self.seat_half_spacing_m),
            ("half_track_m", self.half_track_m),
        ];
        let named = |name: &str, r: Result<f64, String>| r.map_err(|m| format!("`{name}` {m}"));
        for (name, v) in scalars {
            named(name, check::positive(v))?;
        }
        for (name, arr) in
            [("spring_rate_npm", self.spring_rate_npm), ("tyre_rate_npm", self.tyre_rate_npm)]
        {
            for v in arr {
                named(name, check::positive(v))?;
            }
        }
        for v in self.tyre_damping_nspm {
            named("tyre_damping_nspm", check::non_negative(v))?;
        }
        Ok(())
    }
}

/// The accelerations `q''` of the linear model as maps of its inputs (7 rows each, SI units):
/// `q'' = aq q + aqd q' + bt T + bz zeta + bzd zeta'`.
#[derive(Clone, Debug)]
pub struct AccelMaps {
    /// Per coordinate, 1/s².
    pub aq: DMatrix<f64>,
    /// Per velocity, 1/s.
    pub aqd: DMatrix<f64>,
    /// Per damper force (N, tension positive), 1/kg.
    pub bt: DMatrix<f64>,
    /// Per road height under each wheel, 1/s².
    pub bz: DMatrix<f64>,
    /// Per road rate under each wheel, 1/s.
    pub bzd: DMatrix<f64>,
}

/// The linear 7-DOF model about static equilibrium (tyres never leave the road), as matrices.
/// Units: SI throughout (m, rad, N, s).
#[derive(Clone, Debug)]
pub struct LinearVehicle {
    /// Diagonal of the mass matrix `M`: `m, Jx, Jy, m01, Jx01, m02, Jx02` (kg, kg m²).
    pub mass: [f64; 7],
    /// Spring and damper rows `H_i` (FL FR RL RR): spring deflection `U_i = H_i q` (m).
    pub spring_rows: [[f64; 7]; 4],
    /// Tyre rows `Ht_j`: wheel height `Ht_j q` (m).
    pub tyre_rows: [[f64; 7]; 4],
    /// Spring-seat rows `Hs_i`: seat height on the axle `Hs_i q` (m).
    pub seat_rows: [[f64; 7]; 4],
    /// Body rows: the body's height at each corner's seat (m).
    pub body_rows: [[f64; 7]; 4],
    /// Leaf-spring rates, N/m.
    pub spring_rate_npm: [f64; 4],
    /// Tyre rates, N/m.
    pub tyre_rate_npm: [f64; 4],
    /// Tyre damping, N s/m.
    pub tyre_damping_nspm: [f64; 4],
}

impl LinearVehicle {
    /// `q''` (7) as a linear map: `q'' = Aq q + Aqd q' + Bt T + Bz zeta + Bzd zeta'`.
    pub fn accel_maps(&self) -> AccelMaps {
        let mut aq = DMatrix::zeros(7, 7);
        let mut aqd = DMatrix::zeros(7, 7);
        let mut bt = DMatrix::zeros(7, 4);
        let mut bz = DMatrix::zeros(7, 4);
        let mut bzd = DMatrix::zeros(7, 4);
        for i in 0..4 {
            let h = DVector::from_row_slice(&self.spring_rows[i]);
            let ht = DVector::from_row_slice(&self.tyre_rows[i]);
            aq -= &h * h.transpose() * self.spring_rate_npm[i];
            aq -= &ht * ht.transpose() * self.tyre_rate_npm[i];
            aqd -= &ht * ht.transpose() * self.tyre_damping_nspm[i];
            for r in 0..7 {
                bt[(r, i)] -= h[r];
                bz[(r, i)] += ht[r] * self.tyre_rate_npm[i];
                bzd[(r, i)] += ht[r] * self.tyre_damping_nspm[i];
            }
        }
        for r in 0..7 {
            let inv = 1.0 / self.mass[r];
            for m in [&mut aq, &mut aqd, &mut bt, &mut bz, &mut bzd] {
                m.row_mut(r).scale_mut(inv);
            }
        }
        AccelMaps { aq, aqd, bt, bz, bzd }
    }
}

impl VehicleParams {
    /// The linear 7-DOF model of these parameters.
    pub fn linear(&self) -> LinearVehicle {
        let (b, b0, a1, a2) = (
            self.seat_half_spacing_m,
            self.half_track_m,
            self.front_axle_offset_m,
            self.rear_axle_offset_m,
        );
        LinearVehicle {
            mass: [
                self.body_mass_kg,
                self.body_roll_inertia_kgm2,
                self.body_pitch_inertia_kgm2,
                self.front_axle_mass_kg,
                self.front_axle_roll_inertia_kgm2,
                self.rear_axle_mass_kg,
                self.rear_axle_roll_inertia_kgm2,
            ],
            spring_rows: [
                [1.0, b, -a1, -1.0, -b, 0.0, 0.0],
                [1.0, -b, -a1, -1.0, b, 0.0, 0.0],
                [1.0, b, a2, 0.0, 0.0, -1.0, -b],
                [1.0, -b, a2, 0.0, 0.0, -1.0, b],
            ],
            tyre_rows: [
                [0.0, 0.0, 0.0, 1.0, b0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0, -b0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, b0],
                [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -b0],
            ],
            seat_rows: [
                [0.0, 0.0, 0.0, 1.0, b, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0, -b, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, b],
                [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -b],
            ],
            body_rows: [
                [1.0, b, -a1, 0.0, 0.0, 0.0, 0.0],
                [1.0, -b, -a1, 0.0, 0.0, 0.0, 0.0],
                [1.0, b, a2, 0.0, 0.0, 0.0, 0.0],
                [1.0, -b, a2, 0.0, 0.0, 0.0, 0.0],
            ],
            spring_rate_npm: self.spring_rate_npm,
            tyre_rate_npm: self.tyre_rate_npm,
            tyre_damping_nspm: self.tyre_damping_nspm,
        }
    }
}
