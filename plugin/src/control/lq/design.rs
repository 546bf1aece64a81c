//! The design model of the model-based controllers: the linear 7-DOF vehicle
//! ([`crate::vehicle`]) with the road under each wheel as a state, discretised exactly for a step.
//!
//! State `x = [q (7), q' (7), zeta (4)]` (m, rad, m/s, rad/s, m). The road under wheel j is
//! first-order filtered white noise, `zeta_j' = -omega_c zeta_j + w_j` with
//! `omega_c = 2 pi n_c V`: the ISO 8608 displacement PSD `Gd(n0) (n / n0)^-2` driven at `V`
//! has a white road velocity of one-sided PSD `4 pi² Gd(n0) n0² V`, the filter only keeping the
//! road height bounded below `n_c`. The damper forces `T` (N, tension positive) are held over a
//! step.

use nalgebra::DMatrix;

use crate::vehicle::VehicleParams;

/// Number of design-model states.
pub const NX: usize = 18;
/// Where the road heights start in the state.
pub const ZETA: usize = 14;
/// ISO 8608's reference spatial frequency, cycle/m.
pub const N0_CPM: f64 = 0.1;

/// The design model, continuous and discretised.
#[derive(Clone, Debug)]
pub struct DesignModel {
    /// Continuous `x' = A x + B T + E w`.
    pub a: DMatrix<f64>,
    /// Damper-force input, per N.
    pub b: DMatrix<f64>,
    /// Road-velocity noise input.
    pub e: DMatrix<f64>,
    /// `x_{k+1} = phi x_k + gamma T_k` over one step (T held).
    pub phi: DMatrix<f64>,
    /// Held-force input of one step, per N.
    pub gamma: DMatrix<f64>,
    /// Tyre-load change (N, compression positive) as `dN = c_dn x` (the white part of the road
    /// velocity left out).
    pub c_dn: DMatrix<f64>,
    /// `q''` as `acc_x x + acc_t T` (7 rows).
    pub acc_x: DMatrix<f64>,
    /// See `acc_x`.
    pub acc_t: DMatrix<f64>,
    /// The road filter's corner, rad/s.
    pub omega_c_rps: f64,
}

impl DesignModel {
    /// The model of `vehicle` for step `dt_s` (s), speed `speed_mps` (m/s) and road filter corner
    /// `cutoff_cpm` (cycle/m).
    pub fn new(vehicle: &VehicleParams, dt_s: f64, speed_mps: f64, cutoff_cpm: f64) -> Self {
        let lin = vehicle.linear();
        let crate::vehicle::AccelMaps { aq, aqd, bt, bz, bzd } = lin.accel_maps();
        let omega_c = 2.0 * std::f64::consts::PI * cutoff_cpm * speed_mps;
        let mut a = DMatrix::zeros(NX, NX);
        let mut b = DMatrix::zeros(NX, 4);
        let mut e = DMatrix::zeros(NX, 4);
        for k in 0..7 {
            a[(k, 7 + k)] = 1.0;
        }
        a.view_mut((7, 0), (7, 7)).copy_from(&aq);
        a.view_mut((7, 7), (7, 7)).copy_from(&aqd);
        // zeta' = -omega_c zeta + w feeds the tyre damping.
        a.view_mut((7, ZETA), (7, 4)).copy_from(&(&bz - &bzd * omega_c));
        b.view_mut((7, 0), (7, 4)).copy_from(&bt);
        e.view_mut((7, 0), (7, 4)).copy_from(&bzd);
        for j in 0..4 {
            a[(ZETA + j, ZETA + j)] = -omega_c;
            e[(ZETA + j, j)] = 1.0;
        }
        // Zero-order hold: exp([[A, B], [0, 0]] dt) = [[phi, gamma], [0, I]].
        let mut m = DMatrix::zeros(NX + 4, NX + 4);
        m.view_mut((0, 0), (NX, NX)).copy_from(&(&a * dt_s));
        m.view_mut((0, NX), (NX, 4)).copy_from(&(&b * dt_s));
        let ex = m.exp();
        let phi = ex.view((0, 0), (NX, NX)).into_owned();
        let gamma = ex.view((0, NX), (NX, 4)).into_owned();
        let mut c_dn = DMatrix::zeros(4, NX);
        for j in 0..4 {
            let (kt, ct) = (lin.tyre_rate_npm[j], lin.tyre_damping_nspm[j]);
            for k in 0..7 {
                c_dn[(j, k)] = -kt * lin.tyre_rows[j][k];
                c_dn[(j, 7 + k)] = -ct * lin.tyre_rows[j][k];
            }
            c_dn[(j, ZETA + j)] = kt - ct * omega_c;
        }
        let acc_x = a.view((7, 0), (7, NX)).into_owned();
        Self { a, b, e, phi, gamma, c_dn, acc_x, acc_t: bt, omega_c_rps: omega_c }
    }

    /// Intensity of the road-velocity white noise `w` for an ISO 8608 road of `gd_n0_m3` (m³) at
    /// `speed_mps`: `E[w(t) w(s)] = q delta(t - s)`, `q = 2 pi² Gd(n0) n0² V` (m²/s; half the
    /// one-sided PSD).
    pub fn road_noise_intensity(gd_n0_m3: f64, speed_mps: f64) -> f64 {
        2.0 * std::f64::consts::PI.powi(2) * gd_n0_m3 * N0_CPM * N0_CPM * speed_mps
    }
}
