use super::{wheel_load_norm, RunningStats, WkFilter};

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
    /// Mean of W.
    pub w_mean: f64,
    /// Peak of W.
    pub w_peak: f64,
    /// Mean of W_hat.
    pub w_hat_mean: f64,
    /// Peak of W_hat.
    pub w_hat_peak: f64,
    /// Dynamic load coefficient RMS(dN_i) / N_static,i per wheel.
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

/// Streaming RMS and peak of the absolute value of four corners' signals, taken together.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct CornerStats {
    n: u64,
    sum_sq: [f64; 4],
    peak_abs: [f64; 4],
}

impl CornerStats {
    #[inline]
    fn push(&mut self, x: &[f64; 4]) {
        self.n += 1;
        for i in 0..4 {
            self.sum_sq[i] += x[i] * x[i];
            self.peak_abs[i] = crate::select::larger(self.peak_abs[i], x[i].abs());
        }
    }

    /// RMS per corner (0 when empty).
    fn rms(&self) -> [f64; 4] {
        let n = self.n.max(1) as f64;
        let mut r = [0.0; 4];
        for i in 0..4 {
            r[i] = (self.sum_sq[i] / n).sqrt();
        }
        r
    }
}

/// Streaming ride metrics of one run.
#[derive(Clone, Debug)]
pub struct RideMetrics {
    /// `1 / Q_st`, 1/N.
    inv_q_st: f64,
    n_static_n: [f64; 4],
    settle_s: f64,
    dt_s: f64,
    w: RunningStats,
    w_hat: RunningStats,
    dn: CornerStats,
    travel: CornerStats,
    a_w: RunningStats,
    wk: WkFilter,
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
            w: RunningStats::default(),
            w_hat: RunningStats::default(),
            dn: CornerStats::default(),
            travel: CornerStats::default(),
            a_w: RunningStats::default(),
            wk: WkFilter::new(dt_s),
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
            self.w.push(w);
            self.w_hat.push(w_hat);
            self.a_w.push(aw);
            self.dn.push(&s.dn_n);
            self.travel.push(&s.travel_m);
            for i in 0..4 {
                if s.airborne[i] {
                    self.lift_off_s[i] += self.dt_s;
                }
            }
        }
        (w, w_hat)
    }

    /// The summary so far.
    pub fn summary(&self) -> RideSummary {
        let mut out = RideSummary {
            w_mean: self.w.mean(),
            w_peak: self.w.max,
            w_hat_mean: self.w_hat.mean(),
            w_hat_peak: self.w_hat.max,
            a_w_mps2: self.a_w.rms(),
            lift_off_s: self.lift_off_s,
            ..Default::default()
        };
        let dn_rms = self.dn.rms();
        for i in 0..4 {
            out.dlc[i] = dn_rms[i] / self.n_static_n[i];
        }
        out.travel_rms_m = self.travel.rms();
        out.travel_peak_m = self.travel.peak_abs;
        out
    }
}
