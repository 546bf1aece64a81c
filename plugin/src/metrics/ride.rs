use super::{wheel_load_norm, WkFilter};
use crate::select::larger;

/// What a plant reports of one step for the metrics. Units in each field.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RideSample {
    /// Time, s.
    pub t_s: f64,
    /// True tyre-load change from static per wheel, N, compression positive (FL FR RL RR).
    pub dn_n: [f64; 4],
    /// The controller's estimate of the same, N.
    pub dn_hat_n: [f64; 4],
    /// Vertical body acceleration at the seat point, m/s².
    pub seat_accel_mps2: f64,
    /// Suspension deflection from static per corner, m, extension positive.
    pub travel_m: [f64; 4],
    /// Whether each wheel is off the ground.
    pub airborne: [bool; 4],
}

/// Summary of a run's ride metrics (all after the settling time).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RideSummary {
    /// Mean of W (dimensionless).
    pub w_mean: f64,
    /// Peak of W (dimensionless).
    pub w_peak: f64,
    /// Mean of W_hat (dimensionless).
    pub w_hat_mean: f64,
    /// Peak of W_hat (dimensionless).
    pub w_hat_peak: f64,
    /// Dynamic load coefficient RMS(dN_i) / N_static,i per wheel (dimensionless).
    pub dlc: [f64; 4],
    /// ISO 2631-1 Wk-weighted RMS vertical acceleration at the seat point, m/s².
    pub a_w_mps2: f64,
    /// RMS suspension travel per corner, m.
    pub travel_rms_m: [f64; 4],
    /// Peak suspension travel per corner, m.
    pub travel_peak_m: [f64; 4],
    /// Time each wheel spent off the ground, s.
    pub lift_off_s: [f64; 4],
}

/// Streaming ride metrics of one run.
#[derive(Clone, Debug)]
pub struct RideMetrics {
    /// `1 / Q_st`, 1/N.
    inv_q_st: f64,
    n_static_n: [f64; 4],
    settle_s: f64,
    dt_s: f64,
    wk: WkFilter,
    /// Samples taken in the window (from `settle_s` on).
    n: u64,
    /// Sums of W and W_hat over the window.
    w_sum: f64,
    w_hat_sum: f64,
    /// Largest W and W_hat in the window (`-inf` before the first sample; a NaN sample is
    /// passed over).
    w_max: f64,
    w_hat_max: f64,
    /// Sum of the squared Wk-weighted seat acceleration, m²/s⁴.
    a_w_sum_sq: f64,
    /// Sums of the squared tyre-load changes per wheel, N².
    dn_sum_sq: [f64; 4],
    /// Sums of the squared suspension travel per corner, m².
    travel_sum_sq: [f64; 4],
    /// Largest absolute suspension travel per corner, m.
    travel_peak_m: [f64; 4],
    /// Time each wheel spent off the ground, s.
    lift_off_s: [f64; 4],
}

impl RideMetrics {
    /// Metrics normalised by `q_st_n` (N, the vehicle's weight) and the static tyre loads
    /// `n_static_n` (N), counted from `settle_s` (s), for samples every `dt_s` (s).
    pub fn new(q_st_n: f64, n_static_n: [f64; 4], settle_s: f64, dt_s: f64) -> Self {
        Self {
            inv_q_st: 1.0 / q_st_n,
            n_static_n,
            settle_s,
            dt_s,
            wk: WkFilter::new(dt_s),
            n: 0,
            w_sum: 0.0,
            w_hat_sum: 0.0,
            w_max: f64::NEG_INFINITY,
            w_hat_max: f64::NEG_INFINITY,
            a_w_sum_sq: 0.0,
            dn_sum_sq: [0.0; 4],
            travel_sum_sq: [0.0; 4],
            travel_peak_m: [0.0; 4],
            lift_off_s: [0.0; 4],
        }
    }

    /// Take one step's sample; returns `(W, W_hat)` at this step.
    #[inline]
    pub fn push(&mut self, s: &RideSample) -> (f64, f64) {
        let w = wheel_load_norm(&s.dn_n) * self.inv_q_st;
        let w_hat = wheel_load_norm(&s.dn_hat_n) * self.inv_q_st;
        // The Wk filter runs from the start so that it has settled when the window opens.
        let aw = self.wk.run(s.seat_accel_mps2);
        if s.t_s + 1e-12 >= self.settle_s {
            // Only what the summary reports is kept: sums for the means and RMS values, the
            // largest W and W_hat, the travel's peaks.
            self.n += 1;
            self.w_sum += w;
            self.w_hat_sum += w_hat;
            self.w_max = larger(self.w_max, w);
            self.w_hat_max = larger(self.w_hat_max, w_hat);
            self.a_w_sum_sq += aw * aw;
            for i in 0..4 {
                self.dn_sum_sq[i] += s.dn_n[i] * s.dn_n[i];
                self.travel_sum_sq[i] += s.travel_m[i] * s.travel_m[i];
                self.travel_peak_m[i] = larger(self.travel_peak_m[i], s.travel_m[i].abs());
                if s.airborne[i] {
                    self.lift_off_s[i] += self.dt_s;
                }
            }
        }
        (w, w_hat)
    }

    /// The summary so far (all zero before the window opens).
    pub fn summary(&self) -> RideSummary {
        if self.n == 0 {
            return RideSummary::default();
        }
        let n = self.n as f64;
        let rms = |sum_sq: f64| (sum_sq / n).sqrt();
        // A window of NaN samples only leaves the maxima at -inf: reported as NaN, not as a
        // number that looks measured.
        let peak = |m: f64| if m == f64::NEG_INFINITY { f64::NAN } else { m };
        let mut out = RideSummary {
            w_mean: self.w_sum / n,
            w_peak: peak(self.w_max),
            w_hat_mean: self.w_hat_sum / n,
            w_hat_peak: peak(self.w_hat_max),
            a_w_mps2: rms(self.a_w_sum_sq),
            lift_off_s: self.lift_off_s,
            travel_peak_m: self.travel_peak_m,
            ..Default::default()
        };
        for i in 0..4 {
            out.dlc[i] = rms(self.dn_sum_sq[i]) / self.n_static_n[i];
            out.travel_rms_m[i] = rms(self.travel_sum_sq[i]);
        }
        out
    }
}
