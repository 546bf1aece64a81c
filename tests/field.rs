//! The field sections' calibration: the stock vehicle's figures on each section, the only
//! figures the sections were chosen to give. These are not a validation (the road was searched
//! for them): they guard the calibration, so that a change to the vehicle model that moves the
//! stock vehicle on these roads is seen, and the predictions (`honker field`) are made again on
//! a road recalibrated. No test asserts the MR-damper figures the paper reports.

use std::path::Path;

/// The stock vehicle's mean W on each section within 1 % of the paper's (0.068, 0.0554), the
/// peak on section 1 within 2 % of 0.45 (the grid the calibration searched holds them to 0.3 %
/// and 0.7 %), no wheel off the ground (the paper saw none), and section 2's W highest from the
/// 5th to the 10th second (at least 1.4 times the rest, as Fig. 14 shows it; 1.7 measured).
#[test]
fn the_stock_vehicle_gives_the_papers_stock_figures_on_the_field_sections() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    for (name, mean, peak) in [
        ("field-1", 0.068, Some(0.45)),
        ("field-1-leaf", 0.068, Some(0.45)),
        ("field-2", 0.0554, None),
        ("field-2-leaf", 0.0554, None),
    ] {
        let sec = honker::app::field::section(&dir.join(format!("{name}.toml"))).unwrap();
        let stock = &sec.runs[0];
        let r = &stock.ride;
        eprintln!(
            "{name}: stock mean W {:.4}, peak {:.4}, 5-10 s {:.4}",
            r.w_mean, r.w_peak, sec.window_w[0]
        );
        assert!((r.w_mean / mean - 1.0).abs() < 0.01, "{name}: mean W {} against {mean}", r.w_mean);
        if let Some(p) = peak {
            assert!((r.w_peak / p - 1.0).abs() < 0.02, "{name}: peak W {} against {p}", r.w_peak);
        }
        let lifted: f64 = r.lift_off_s.iter().sum();
        assert_eq!(lifted, 0.0, "{name}: a wheel left the ground for {lifted} s");
        if peak.is_none() {
            let rest = (r.w_mean * 18.0 - sec.window_w[0] * 5.0) / 13.0;
            assert!(
                sec.window_w[0] > 1.4 * rest,
                "{name}: 5-10 s {} against {rest}",
                sec.window_w[0]
            );
        }
    }
}
