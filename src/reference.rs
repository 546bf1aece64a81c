//! The 7-DOF reference model of MODEL.md §1: the analytic twin of the rapier Honker.
//!
//! Coordinates `q = [z, phi, theta, z01, phi01, z02, phi02]` (body heave, roll, pitch; front axle
//! heave and roll; rear axle heave and roll), about static equilibrium:
//!
//! ```text
//! M q'' = - sum_i H_i P_i
//! P_i = k_i U_i + T_i                   (springs and dampers, i = 1..4, tension positive)
//! P_j = min(k_j U_j + c_j V_j, N_st,j)  (tyres, j = 5..8: a tyre cannot pull)
//! U_i = H_i q - zeta_i,  V_i = H_i q' - zeta_i'
//! ```
//!
//! Integration is classical RK4 at a fixed step; the damper forces are held over a step (they
//! come from the controller and the damper law, computed once per step), the road and the tyre
//! forces are evaluated at every stage, so tyre lift-off is resolved within the step.

use crate::params::VehicleParams;
use crate::plant::{Plant, PlantTruth, Road};

/// Generalised coordinates and velocities.
pub type State = [f64; 7];

/// The 7-DOF vehicle on its road.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    p: VehicleParams,
    road: Road,
    /// Generalised coordinates (m, rad).
    pub q: State,
    /// Generalised velocities (m/s, rad/s).
    pub qd: State,
    t_s: f64,
    inv_mass: State,
    n_static: [f64; 4],
    seat_accel: [f64; 4],
    body_accel: State,
    seat_point: [f64; 2],
    /// The road under the wheels at `t_s` (heights m, rates m/s), kept from the last step.
    road_now: ([f64; 4], [f64; 4]),
}

/// Rows of H for the springs/dampers (their nonzero pattern is written out in `forces`).
#[inline]
fn spring_rows(p: &VehicleParams, q: &State) -> [f64; 4] {
    let (b, a1, a2) = (
        p.seat_half_spacing_m,
        p.front_axle_offset_m,
        p.rear_axle_offset_m,
    );
    [
        q[0] + b * q[1] - a1 * q[2] - q[3] - b * q[4],
        q[0] - b * q[1] - a1 * q[2] - q[3] + b * q[4],
        q[0] + b * q[1] + a2 * q[2] - q[5] - b * q[6],
        q[0] - b * q[1] + a2 * q[2] - q[5] + b * q[6],
    ]
}

#[inline]
fn tyre_rows(p: &VehicleParams, q: &State) -> [f64; 4] {
    let b0 = p.half_track_m;
    [
        q[3] + b0 * q[4],
        q[3] - b0 * q[4],
        q[5] + b0 * q[6],
        q[5] - b0 * q[6],
    ]
}

impl ReferenceModel {
    /// The vehicle at static equilibrium on its road at t = 0.
    pub fn new(p: VehicleParams, road: Road, seat_point_m: [f64; 2]) -> Self {
        let inv_mass = [
            1.0 / p.body_mass_kg,
            1.0 / p.body_roll_inertia_kgm2,
            1.0 / p.body_pitch_inertia_kgm2,
            1.0 / p.front_axle_mass_kg,
            1.0 / p.front_axle_roll_inertia_kgm2,
            1.0 / p.rear_axle_mass_kg,
            1.0 / p.rear_axle_roll_inertia_kgm2,
        ];
        let road_now0 = road.at(0.0, &p);
        let mut m = Self {
            p,
            road,
            q: [0.0; 7],
            qd: [0.0; 7],
            t_s: 0.0,
            inv_mass,
            n_static: p.static_tyre_load_n(),
            seat_accel: [0.0; 4],
            body_accel: [0.0; 7],
            seat_point: seat_point_m,
            road_now: road_now0,
        };
        // Start on the road as it is at t = 0 (road heights at rest under the wheels).
        let (z, _) = m.road.at(0.0, &m.p);
        let (b0, _) = (m.p.half_track_m, 0);
        m.q[3] = 0.5 * (z[0] + z[1]);
        m.q[4] = (z[0] - z[1]) / (2.0 * b0);
        m.q[5] = 0.5 * (z[2] + z[3]);
        m.q[6] = (z[2] - z[3]) / (2.0 * b0);
        m
    }

    /// The parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.p
    }

    /// Tyre tension forces P_j (N; load change dN_j = -P_j) at a state and time.
    #[inline]
    fn tyre_forces(
        &self,
        q: &State,
        qd: &State,
        road: &([f64; 4], [f64; 4]),
    ) -> ([f64; 4], [bool; 4]) {
        let (z, zd) = road;
        let u = tyre_rows(&self.p, q);
        let v = tyre_rows(&self.p, qd);
        let mut out = [0.0; 4];
        let mut air = [false; 4];
        for j in 0..4 {
            let f = self.p.tyre_rate_npm[j] * (u[j] - z[j])
                + self.p.tyre_damping_nspm[j] * (v[j] - zd[j]);
            if f >= self.n_static[j] {
                out[j] = self.n_static[j];
                air[j] = true;
            } else {
                out[j] = f;
            }
        }
        (out, air)
    }

    /// q'' at a state and time with damper forces `t_n` held.
    #[inline]
    fn accel(
        &self,
        q: &State,
        qd: &State,
        road: &([f64; 4], [f64; 4]),
        damper_n: &[f64; 4],
    ) -> State {
        let p = &self.p;
        let u = spring_rows(p, q);
        let mut s = [0.0; 4];
        for i in 0..4 {
            s[i] = p.spring_rate_npm[i] * u[i] + damper_n[i];
        }
        let (w, _) = self.tyre_forces(q, qd, road);
        let (b, b0, a1, a2) = (
            p.seat_half_spacing_m,
            p.half_track_m,
            p.front_axle_offset_m,
            p.rear_axle_offset_m,
        );
        let gen = [
            -(s[0] + s[1] + s[2] + s[3]),
            -b * (s[0] - s[1] + s[2] - s[3]),
            a1 * (s[0] + s[1]) - a2 * (s[2] + s[3]),
            (s[0] + s[1]) - (w[0] + w[1]),
            b * (s[0] - s[1]) - b0 * (w[0] - w[1]),
            (s[2] + s[3]) - (w[2] + w[3]),
            b * (s[2] - s[3]) - b0 * (w[2] - w[3]),
        ];
        let mut a = [0.0; 7];
        for k in 0..7 {
            a[k] = gen[k] * self.inv_mass[k];
        }
        a
    }

    /// Mechanical energy about static equilibrium, J: kinetic plus spring and tyre strain energy
    /// (tyres in contact). Gravity's work cancels against the static preloads while every tyre
    /// stays on the ground.
    pub fn energy_j(&self) -> f64 {
        let p = &self.p;
        let m = [
            p.body_mass_kg,
            p.body_roll_inertia_kgm2,
            p.body_pitch_inertia_kgm2,
            p.front_axle_mass_kg,
            p.front_axle_roll_inertia_kgm2,
            p.rear_axle_mass_kg,
            p.rear_axle_roll_inertia_kgm2,
        ];
        let kin: f64 = (0..7).map(|k| 0.5 * m[k] * self.qd[k] * self.qd[k]).sum();
        let u = spring_rows(p, &self.q);
        let (z, _) = self.road.at(self.t_s, p);
        let ut = tyre_rows(p, &self.q);
        let spring: f64 = (0..4)
            .map(|i| 0.5 * p.spring_rate_npm[i] * u[i] * u[i])
            .sum();
        let tyre: f64 = (0..4)
            .map(|j| 0.5 * p.tyre_rate_npm[j] * (ut[j] - z[j]).powi(2))
            .sum();
        kin + spring + tyre
    }
}

impl Plant for ReferenceModel {
    fn time_s(&self) -> f64 {
        self.t_s
    }

    fn truth(&self) -> PlantTruth {
        let p = &self.p;
        let u = spring_rows(p, &self.q);
        let v = spring_rows(p, &self.qd);
        let (w, air) = self.tyre_forces(&self.q, &self.qd, &self.road_now);
        let (b, a1, a2) = (
            p.seat_half_spacing_m,
            p.front_axle_offset_m,
            p.rear_axle_offset_m,
        );
        let qd = &self.qd;
        let body_v = [
            qd[0] + b * qd[1] - a1 * qd[2],
            qd[0] - b * qd[1] - a1 * qd[2],
            qd[0] + b * qd[1] + a2 * qd[2],
            qd[0] - b * qd[1] + a2 * qd[2],
        ];
        let axle_v = [
            qd[3] + b * qd[4],
            qd[3] - b * qd[4],
            qd[5] + b * qd[6],
            qd[5] - b * qd[6],
        ];
        let ba = &self.body_accel;
        let (sx, sy) = (self.seat_point[0], self.seat_point[1]);
        PlantTruth {
            damper_velocity_mps: v,
            spring_deflection_m: u,
            spring_force_n: [0, 1, 2, 3].map(|i| p.spring_rate_npm[i] * u[i]),
            seat_accel_mps2: self.seat_accel,
            body_velocity_mps: body_v,
            axle_velocity_mps: axle_v,
            dn_n: [-w[0], -w[1], -w[2], -w[3]],
            airborne: air,
            seat_point_accel_mps2: ba[0] + sy * ba[1] - sx * ba[2],
        }
    }

    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        let t = self.t_s;
        let (q0, v0) = (self.q, self.qd);
        let add = |x: &State, k: &State, h: f64| -> State {
            let mut o = *x;
            for i in 0..7 {
                o[i] += h * k[i];
            }
            o
        };
        // The road at the three RK4 times (stages 2 and 3 share the midpoint).
        let r0 = self.road_now;
        let rh = self.road.at(t + 0.5 * dt, &self.p);
        let r1 = self.road.at(t + dt, &self.p);
        let k1v = self.accel(&q0, &v0, &r0, damper_n);
        let k1q = v0;
        let q2 = add(&q0, &k1q, 0.5 * dt);
        let v2 = add(&v0, &k1v, 0.5 * dt);
        let k2v = self.accel(&q2, &v2, &rh, damper_n);
        let q3 = add(&q0, &v2, 0.5 * dt);
        let v3 = add(&v0, &k2v, 0.5 * dt);
        let k3v = self.accel(&q3, &v3, &rh, damper_n);
        let q4 = add(&q0, &v3, dt);
        let v4 = add(&v0, &k3v, dt);
        let k4v = self.accel(&q4, &v4, &r1, damper_n);
        for i in 0..7 {
            self.q[i] = q0[i] + dt / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            self.qd[i] = v0[i] + dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        self.t_s = t + dt;
        self.road_now = r1;
        // Measured accelerations: the mean over the step just taken (what a sampled accelerometer
        // gives the controller at the next step: one step old).
        let p = &self.p;
        let b = p.seat_half_spacing_m;
        let mut acc = [0.0; 7];
        for i in 0..7 {
            acc[i] = (self.qd[i] - v0[i]) / dt;
        }
        self.seat_accel = [
            acc[3] + b * acc[4],
            acc[3] - b * acc[4],
            acc[5] + b * acc[6],
            acc[5] - b * acc[6],
        ];
        self.body_accel = acc;
    }
}
