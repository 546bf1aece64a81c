//! `honker paper` (and `cargo run --release`): the paper's sine case with `passive` and
//! `wheel-load`, printed beside the paper's figures, its Fig. 6 and Fig. 7 drawn.

use std::path::Path;

use mrd::control::CORNER_NAMES;

use crate::app::jobs::{run, RunOptions};
use crate::app::plots::{self, Series};
use crate::input::scenario::Scenario;
use crate::model::sim::{MemoryRecorder, Row, RunSummary};
use crate::Error;

// The paper's reported figures for its simulation case (Makowski & Knap 2018).
/// Mean W with the stock dampers.
pub const W_MEAN_STOCK: f64 = 0.139;
/// Peak W with the stock dampers.
pub const W_PEAK_STOCK: f64 = 0.158;
/// Mean W with the controlled MR dampers.
pub const W_MEAN_CONTROLLED: f64 = 0.0845;
/// Peak W with the controlled MR dampers.
pub const W_PEAK_CONTROLLED: f64 = 0.102;

/// The main job: the paper's case with `passive` and `wheel-load`, printed beside the paper's
/// figures, with the paper's Fig. 6 (W(t)) and Fig. 7 (currents) drawn to `out/`.
pub fn paper_case(out: &Path) -> Result<(RunSummary, RunSummary), Error> {
    let s = Scenario::paper();
    std::fs::create_dir_all(out)?;
    let every = ((0.002 / s.dt_s).round() as usize).max(1);
    let mut m_p = MemoryRecorder::new(every);
    let mut m_c = MemoryRecorder::new(every);
    let case = |controller: &str, mem: &mut MemoryRecorder| {
        let dir = out.join(controller);
        let opts = RunOptions::default().out(&dir).memory(mem);
        run(&s, controller, "reference", opts)
    };
    // The two runs side by side on the thread pool (each the run `honker run` makes).
    let (passive, control) =
        rayon::join(|| case("passive", &mut m_p), || case("wheel-load", &mut m_c));
    let (passive, control) = (passive?, control?);
    println!("Honker 2000: {} (reference 7-DOF model)", s.description);
    println!("{:<28} {:>10} {:>10} {:>10} {:>10}", "", "W mean", "paper", "W peak", "paper");
    for (label, r, paper) in [
        ("stock dampers (passive)", &passive, [W_MEAN_STOCK, W_PEAK_STOCK]),
        ("controlled MRD (wheel-load)", &control, [W_MEAN_CONTROLLED, W_PEAK_CONTROLLED]),
    ] {
        println!(
            "{label:<28} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
            r.ride.w_mean, paper[0], r.ride.w_peak, paper[1]
        );
    }
    let ours = 100.0 * (1.0 - control.ride.w_mean / passive.ride.w_mean);
    let theirs = 100.0 * (1.0 - W_MEAN_CONTROLLED / W_MEAN_STOCK);
    println!("mean W reduction: {ours:.1} % (paper {theirs:.1} %)");
    println!(
        "real-time factor: {:.0}x passive, {:.0}x wheel-load{}",
        passive.real_time_factor,
        control.real_time_factor,
        // (two loops at once share the machine: each alone runs faster, `honker run`)
        if rayon::current_num_threads() > 1 { " (the two runs side by side)" } else { "" }
    );
    draw(&s, &m_p.rows, &m_c.rows, out)?;
    println!("figures: {0}/fig6_w.png, {0}/fig7_currents.png (and .svg)", out.display());
    Ok((passive, control))
}

/// The paper's Fig. 6 (W(t) of both runs) and Fig. 7 (the controlled run's currents, the last
/// two seconds) into `out`.
fn draw(s: &Scenario, passive: &[Row], control: &[Row], out: &Path) -> Result<(), Error> {
    let wp = plots::w_points(passive, s.settle_s);
    let wc = plots::w_points(control, s.settle_s);
    plots::line_chart(
        &out.join("fig6_w"),
        "Fig. 6: ratio of wheel-load variation W(t)",
        "t [s]",
        "W [-]",
        &[
            Series { label: "stock dampers".into(), points: &wp },
            Series { label: "controlled MRD (wheel-load)".into(), points: &wc },
        ],
        false,
    )
    .map_err(Error::Output)?;
    // The last two seconds, so that the four currents can be told apart.
    let from = (s.duration_s - 2.0).max(s.settle_s);
    let cur: Vec<Vec<(f64, f64)>> =
        (0..4).map(|i| plots::current_points(control, i, from)).collect();
    let series: Vec<Series> = cur
        .iter()
        .enumerate()
        .map(|(i, p)| Series { label: CORNER_NAMES[i].into(), points: p })
        .collect();
    plots::line_chart(
        &out.join("fig7_currents"),
        "Fig. 7: MR damper coil currents",
        "t [s]",
        "I [A]",
        &series,
        false,
    )
    .map_err(Error::Output)?;
    Ok(())
}
