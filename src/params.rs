//! Vehicle parameters of the 7-DOF model (MODEL.md §1), shared by the reference model and the
//! rapier Honker (both read them from `assets/honker.urdf`).

use mrd::metrics::G_MPS2;

/// The Honker 2000's parameters. Defaults: MODEL.md §1 (the paper's values).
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
    pub fn check(&self) -> Result<(), String> {
        let scalars = [
            ("body_mass_kg", self.body_mass_kg),
            ("body_roll_inertia_kgm2", self.body_roll_inertia_kgm2),
            ("body_pitch_inertia_kgm2", self.body_pitch_inertia_kgm2),
            ("front_axle_mass_kg", self.front_axle_mass_kg),
            ("rear_axle_mass_kg", self.rear_axle_mass_kg),
            (
                "front_axle_roll_inertia_kgm2",
                self.front_axle_roll_inertia_kgm2,
            ),
            (
                "rear_axle_roll_inertia_kgm2",
                self.rear_axle_roll_inertia_kgm2,
            ),
            ("front_axle_offset_m", self.front_axle_offset_m),
            ("rear_axle_offset_m", self.rear_axle_offset_m),
            ("seat_half_spacing_m", self.seat_half_spacing_m),
            ("half_track_m", self.half_track_m),
        ];
        for (name, v) in scalars {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("`{name}` must be a positive number, found {v}"));
            }
        }
        for (name, arr) in [
            ("spring_rate_npm", self.spring_rate_npm),
            ("tyre_rate_npm", self.tyre_rate_npm),
        ] {
            if let Some(v) = arr.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(format!("`{name}` must be positive, found {v}"));
            }
        }
        if let Some(v) = self
            .tyre_damping_nspm
            .iter()
            .find(|v| !(v.is_finite() && **v >= 0.0))
        {
            return Err(format!("`tyre_damping_nspm` must be >= 0, found {v}"));
        }
        Ok(())
    }
}
