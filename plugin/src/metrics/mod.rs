//! Ride metrics, streaming: nothing here stores a time series.
//!
//! - [`wheel_load_variation`]: W(t) = sqrt(sum dN_i²) / Q_st (the paper's eq. 15), for the true
//!   tyre loads (W) and the controller's estimate (W_hat);
//! - [`WkFilter`]: the ISO 2631-1 Wk frequency weighting for vertical whole-body vibration, from
//!   the standard's transfer functions, and [`wk_magnitude`] for its analogue gain;
//! - [`RideMetrics`]: all of them for one run (W, W_hat, DLC per corner, a_w, travel per corner,
//!   lift-off time per wheel).

mod ride;
mod wk;

pub use ride::{RideMetrics, RideSample, RideSummary};
pub use wk::{wk_magnitude, WkFilter};

/// Standard gravity, m/s².
pub const G_MPS2: f64 = 9.81;

/// W = sqrt(sum dN_i²) / Q_st: tyre-load changes in N, Q_st in N; dimensionless.
#[inline]
pub fn wheel_load_variation(dn_n: &[f64; 4], q_st_n: f64) -> f64 {
    wheel_load_norm(dn_n) / q_st_n
}

/// `sqrt(sum dN_i²)`, N, of tyre-load changes in N: W's numerator.
#[inline]
pub fn wheel_load_norm(dn_n: &[f64; 4]) -> f64 {
    (dn_n[0] * dn_n[0] + dn_n[1] * dn_n[1] + dn_n[2] * dn_n[2] + dn_n[3] * dn_n[3]).sqrt()
}
