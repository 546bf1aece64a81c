//! A steady-state Kalman filter on the design model: the vehicle's states and the road under each
//! wheel from the sensors a vehicle carries.
//!
//! Measurements, per corner (FL FR RL RR), 16 in all: spring deflection `U_i = H_i q` (m), damper
//! velocity `V_i = H_i q'` (m/s), the body's vertical velocity at the corner (m/s, as a skyhook
//! controller integrates it from a body accelerometer) and the spring seat's vertical
//! acceleration (m/s²). The seat velocities are not used: they follow from the body velocity and
//! the damper velocity. The damper forces applied over the last step are an input (the controller
//! knows the currents it commanded and the damper law).
//!
//! The gain is computed once, from the Riccati equation of the filter, for the step, the road's
//! noise and the sensors' noise ([`EstimatorNoise`]). A measurement that is not finite is replaced
//! by its prediction: that measurement then adds nothing, and the estimate runs on the others and
//! the model.

use nalgebra::DMatrix;

use super::design::{DesignModel, NX};
use super::riccati::dare;
use crate::vehicle::VehicleParams;

/// Number of measurements.
pub const NY: usize = 16;

/// The noise the filter is designed for. Units in each field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorNoise {
    /// Spring deflection noise, m (standard deviation).
    pub deflection_m: f64,
    /// Damper and body velocity noise, m/s.
    pub velocity_mps: f64,
    /// Seat acceleration noise, m/s². Besides the sensor's own noise this covers what the design
    /// model leaves out of the measured acceleration (the road's white velocity through the tyre
    /// damping, the mean over a step), so keep it above about 1 m/s².
    pub accel_mps2: f64,
    /// Uncertainty of the damper force the controller computes from its currents, N.
    pub force_n: f64,
    /// Gd(n0) of the road the filter expects, m³ (ISO 8608; class D is 1024e-6).
    pub road_gd_n0_m3: f64,
}

impl Default for EstimatorNoise {
    fn default() -> Self {
        Self {
            deflection_m: 2e-4,
            velocity_mps: 5e-3,
            accel_mps2: 1.5,
            force_n: 100.0,
            road_gd_n0_m3: 1024e-6,
        }
    }
}

/// The steady-state Kalman filter. A step (`update`) allocates nothing.
#[derive(Clone, Debug)]
pub struct Estimator {
    /// `(I - L C) phi`, row-major NX x NX.
    m1: Vec<f64>,
    /// `(I - L C) gamma - L D`, row-major NX x 4.
    m2: Vec<f64>,
    /// The gain `L`, row-major NX x NY.
    l: Vec<f64>,
    /// `C phi` and `C gamma + D`: a measurement's prediction, for a missing one.
    c_phi: Vec<f64>,
    c_gamma: Vec<f64>,
    /// Tyre-load change rows, 4 x NX.
    c_dn: Vec<f64>,
    /// The estimate.
    x: [f64; NX],
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.nrows() * m.ncols());
    for r in 0..m.nrows() {
        for c in 0..m.ncols() {
            v.push(m[(r, c)]);
        }
    }
    v
}

#[inline]
fn mat_vec_acc(m: &[f64], cols: usize, x: &[f64], out: &mut [f64]) {
    for (r, o) in out.iter_mut().enumerate() {
        let row = &m[r * cols..(r + 1) * cols];
        let mut s = 0.0;
        for (a, b) in row.iter().zip(x.iter()) {
            s += a * b;
        }
        *o += s;
    }
}

impl Estimator {
    /// The filter for `model` of `vehicle`, at speed `speed_mps` (m/s) and step `dt_s` (s).
    pub fn new(
        model: &DesignModel,
        vehicle: &VehicleParams,
        noise: &EstimatorNoise,
        speed_mps: f64,
        dt_s: f64,
    ) -> Result<Self, crate::Error> {
        let lin = vehicle.linear();
        let mut c = DMatrix::zeros(NY, NX);
        let mut d = DMatrix::zeros(NY, 4);
        for i in 0..4 {
            for k in 0..7 {
                c[(i, k)] = lin.spring_rows[i][k];
                c[(4 + i, 7 + k)] = lin.spring_rows[i][k];
                c[(8 + i, 7 + k)] = lin.body_rows[i][k];
            }
            // seat acceleration Hs q'' = Hs (acc_x x + acc_t T)
            for col in 0..NX {
                c[(12 + i, col)] =
                    (0..7).map(|k| lin.seat_rows[i][k] * model.acc_x[(k, col)]).sum();
            }
            for j in 0..4 {
                d[(12 + i, j)] = (0..7).map(|k| lin.seat_rows[i][k] * model.acc_t[(k, j)]).sum();
            }
        }
        let mut rv = DMatrix::zeros(NY, NY);
        for i in 0..4 {
            rv[(i, i)] = noise.deflection_m.powi(2);
            rv[(4 + i, 4 + i)] = noise.velocity_mps.powi(2);
            rv[(8 + i, 8 + i)] = noise.velocity_mps.powi(2);
            rv[(12 + i, 12 + i)] = noise.accel_mps2.powi(2);
        }
        let qw = DesignModel::road_noise_intensity(noise.road_gd_n0_m3, speed_mps);
        let qd = &model.e * model.e.transpose() * (qw * dt_s)
            + &model.gamma * model.gamma.transpose() * noise.force_n.powi(2);
        // The filter's Riccati equation is the control one of (phi', C').
        let p = dare(&model.phi.transpose(), &c.transpose(), &qd, &rv)
            .map_err(|e| format!("estimator: {e}"))?;
        let s = &c * &p * c.transpose() + &rv;
        let s_inv = s.try_inverse().ok_or("estimator: singular innovation covariance")?;
        let l = &p * c.transpose() * s_inv;
        let i_lc = DMatrix::<f64>::identity(NX, NX) - &l * &c;
        let m1 = &i_lc * &model.phi;
        let m2 = &i_lc * &model.gamma - &l * &d;
        Ok(Self {
            m1: flat(&m1),
            m2: flat(&m2),
            l: flat(&l),
            c_phi: flat(&(&c * &model.phi)),
            c_gamma: flat(&(&c * &model.gamma + &d)),
            c_dn: flat(&model.c_dn),
            x: [0.0; NX],
        })
    }

    /// Take this step's measurements `y` (see the module) and the damper forces applied over the
    /// last step (N); returns the new estimate.
    #[inline]
    pub fn update(&mut self, y: &[f64; NY], t_prev_n: &[f64; 4]) -> &[f64; NX] {
        let mut y = *y;
        if y.iter().any(|v| !v.is_finite()) {
            for j in 0..NY {
                if !y[j].is_finite() {
                    let mut p = [0.0];
                    mat_vec_acc(&self.c_phi[j * NX..(j + 1) * NX], NX, &self.x, &mut p);
                    mat_vec_acc(&self.c_gamma[j * 4..(j + 1) * 4], 4, t_prev_n, &mut p);
                    y[j] = p[0];
                }
            }
        }
        let mut next = [0.0; NX];
        mat_vec_acc(&self.m1, NX, &self.x, &mut next);
        mat_vec_acc(&self.m2, 4, t_prev_n, &mut next);
        mat_vec_acc(&self.l, NY, &y, &mut next);
        self.x = next;
        &self.x
    }

    /// The estimate now: `[q, q', zeta]`.
    pub fn state(&self) -> &[f64; NX] {
        &self.x
    }

    /// The estimated tyre-load changes, N (compression positive).
    pub fn tyre_load_change_n(&self) -> [f64; 4] {
        let mut dn = [0.0; 4];
        mat_vec_acc(&self.c_dn, NX, &self.x, &mut dn);
        dn
    }

    /// Forget the estimate.
    pub fn reset(&mut self) {
        self.x = [0.0; NX];
    }
}
