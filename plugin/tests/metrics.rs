//! Ride metrics: W, DLC, travel, ISO 2631-1 Wk and a_w.

use std::f64::consts::PI;

use mrd::metrics::{wheel_load_variation, wk_magnitude, RideMetrics, RideSample, WkFilter};

#[test]
fn w_of_a_hand_computed_series() {
    let q = 25_016.0;
    assert!((wheel_load_variation(&[3000.0, -4000.0, 0.0, 0.0], 25_000.0) - 0.2).abs() < 1e-12);
    // dN alternates between two states after settling; mean and peak by hand.
    let mut m = RideMetrics::new(q, [6000.0; 4], 1.0, 0.5);
    let states = [[1200.0, -1600.0, 0.0, 0.0], [600.0, 0.0, 0.0, -800.0]];
    let mut t = 0.0;
    for k in 0..6 {
        let s =
            RideSample { t_s: t, dn_n: states[k % 2], dn_hat_n: [0.0; 4], ..Default::default() };
        m.push(&s);
        t += 0.5;
    }
    // Counted from t = 1.0: samples k = 2..5 -> states 0,1,0,1.
    let s = m.summary();
    let (w0, w1) = (2000.0 / q, 1000.0 / q);
    assert!(
        (s.w_mean - 0.5 * (w0 + w1)).abs() < 1e-12,
        "mean W {} vs {}",
        s.w_mean,
        0.5 * (w0 + w1)
    );
    assert!((s.w_peak - w0).abs() < 1e-12, "peak W {} vs {w0}", s.w_peak);
    let dlc0 = ((1200.0f64.powi(2) + 600.0f64.powi(2)) / 2.0).sqrt() / 6000.0;
    assert!((s.dlc[0] - dlc0).abs() < 1e-12, "DLC FL {} vs {dlc0}", s.dlc[0]);
    assert_eq!(s.w_hat_mean, 0.0);
}

/// A run shorter than its settling time has no window: every figure is zero, none NaN. A
/// window whose W samples are all NaN (a plant gone wrong) reports NaN for its mean and peak,
/// not a zero that would read as a perfect suspension.
#[test]
fn an_empty_window_reads_zero_and_a_nan_window_reads_nan() {
    let mut m = RideMetrics::new(25_016.0, [6000.0; 4], 10.0, 0.5);
    for k in 0..4 {
        m.push(&RideSample {
            t_s: 0.5 * k as f64,
            dn_n: [1000.0; 4],
            travel_m: [0.01; 4],
            airborne: [true; 4],
            ..Default::default()
        });
    }
    let s = m.summary();
    assert_eq!(
        (s.w_mean, s.w_peak, s.dlc, s.travel_peak_m, s.lift_off_s),
        (0.0, 0.0, [0.0; 4], [0.0; 4], [0.0; 4]),
        "before the window: {s:?}"
    );
    let mut m = RideMetrics::new(25_016.0, [6000.0; 4], 0.0, 0.5);
    for k in 0..3 {
        m.push(&RideSample { t_s: 0.5 * k as f64, dn_n: [f64::NAN; 4], ..Default::default() });
    }
    let s = m.summary();
    assert!(
        s.w_mean.is_nan() && s.w_peak.is_nan(),
        "NaN loads: mean W {}, peak W {}",
        s.w_mean,
        s.w_peak
    );
}

#[test]
fn wk_magnitude_matches_the_standard_table() {
    for (f, want) in [(1.0, 0.482), (6.3, 1.05), (0.5, 0.418), (16.0, 0.768)] {
        let got = wk_magnitude(f);
        assert!((got - want).abs() / want < 0.02, "|Wk({f} Hz)| = {got}, table {want}");
    }
}

#[test]
fn discrete_wk_filter_follows_the_analogue_gain() {
    let dt = 0.0005;
    for f in [0.5, 1.0, 2.0, 6.3, 12.5, 40.0] {
        let mut wk = WkFilter::new(dt);
        let n = (20.0 / dt) as usize;
        let (mut sx, mut sy) = (0.0, 0.0);
        for k in 0..n {
            let x = (2.0 * PI * f * k as f64 * dt).sin();
            let y = wk.run(x);
            if k > n / 2 {
                sx += x * x;
                sy += y * y;
            }
        }
        let gain = (sy / sx).sqrt();
        let want = wk_magnitude(f);
        assert!(
            (gain - want).abs() / want < 0.02,
            "discrete |Wk({f} Hz)| = {gain}, analogue {want}"
        );
    }
}

#[test]
fn a_w_of_a_pure_1_hz_sine_of_known_rms() {
    let dt = 0.0005;
    let rms = 1.5;
    let amp = rms * 2f64.sqrt();
    let mut m = RideMetrics::new(25_016.0, [6000.0; 4], 10.0, dt);
    let n = (40.0 / dt) as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        m.push(&RideSample {
            t_s: t,
            seat_accel_mps2: amp * (2.0 * PI * t).sin(),
            ..Default::default()
        });
    }
    let a_w = m.summary().a_w_mps2;
    let want = rms * 0.482;
    assert!((a_w - want).abs() / want < 0.02, "a_w {a_w} m/s², expected {want} m/s²");
}

#[test]
fn travel_and_lift_off_are_counted_after_settling() {
    let dt = 0.01;
    let mut m = RideMetrics::new(25_016.0, [6000.0; 4], 1.0, dt);
    for k in 0..300 {
        let t = k as f64 * dt;
        let x = 0.02 * (2.0 * PI * t).sin();
        m.push(&RideSample {
            t_s: t,
            travel_m: [x, -x, 0.0, 0.0],
            airborne: [k % 4 == 0 && t >= 1.0, false, false, false],
            ..Default::default()
        });
    }
    let s = m.summary();
    assert!(
        (s.travel_rms_m[0] - 0.02 / 2f64.sqrt()).abs() < 1e-4,
        "travel RMS {}",
        s.travel_rms_m[0]
    );
    assert!((s.travel_peak_m[1] - 0.02).abs() < 1e-4, "travel peak {}", s.travel_peak_m[1]);
    assert!((s.lift_off_s[0] - 0.5).abs() < 1e-9, "lift-off {} s, expected 0.5 s", s.lift_off_s[0]);
}
