use super::{wheel_load_variation, RunningStats, WkFilter};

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

/// Streaming ride metrics of one run.
#[derive(Clone, Debug)]
pub struct RideMetrics {
    q_st_n: f64,
    n_static_n: [f64; 4],
    settle_s: f64,
    dt_s: f64,
    w: RunningStats,
    w_hat: RunningStats,
    dn: [RunningStats; 4],
    travel: [RunningStats; 4],
    a_w: RunningStats,
    wk: WkFilter,
    lift_off_s: [f64; 4],
}

impl RideMetrics {
    /// Metrics normalised by `q_st_n` (N, the vehicle's weight) and the static tyre loads
    /// `n_static_n` (N), counted from `settle_s` (s), for samples every `dt_s` (s).
    pub fn new(q_st_n: f64, n_static_n: [f64; 4], settle_s: f64, dt_s: f64) -> Self {
        Self {
            q_st_n,
            n_static_n,
            settle_s,
            dt_s,
            w: RunningStats::default(),
            w_hat: RunningStats::default(),
            dn: [RunningStats::default(); 4],
            travel: [RunningStats::default(); 4],
            a_w: RunningStats::default(),
            wk: WkFilter::new(dt_s),
            lift_off_s: [0.0; 4],
        }
    }

    /// Take one step's sample; returns `(W, W_hat)` at this step.
    #[inline]
    pub fn push(&mut self, s: &RideSample) -> (f64, f64) {
        let w = wheel_load_variation(&s.dn_n, self.q_st_n);
        let w_hat = wheel_load_variation(&s.dn_hat_n, self.q_st_n);
        // The Wk filter runs from the start so that it has settled when the window opens.
        let aw = self.wk.run(s.seat_accel_mps2);
        if s.t_s + 1e-12 >= self.settle_s {
            self.w.push(w);
            self.w_hat.push(w_hat);
            self.a_w.push(aw);
            for i in 0..4 {
                self.dn[i].push(s.dn_n[i]);
                self.travel[i].push(s.travel_m[i]);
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
        for i in 0..4 {
            out.dlc[i] = self.dn[i].rms() / self.n_static_n[i];
            out.travel_rms_m[i] = self.travel[i].rms();
            out.travel_peak_m[i] = self.travel[i].peak_abs;
        }
        out
    }
}
