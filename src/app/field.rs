//! `honker field`: the paper's field tests predicted. Each off-road section
//! (`assets/scenarios/field-{1,2}[-leaf].toml`) was calibrated on the stock vehicle alone; the
//! front-only MR-damper runs (`wheel-load`, the paper's controller, and `clipped-lq`, the best
//! shipped one) are predictions on it, printed beside the paper's figures, with W(t) drawn as the
//! paper's Figs. 11 and 14.

use std::path::Path;

use crate::app::jobs::{run, RunOptions};
use crate::app::plots::{self, Series};
use crate::input::scenario::Scenario;
use crate::model::sim::{MemoryRecorder, Row, RunSummary};
use crate::Error;

/// A section's paper figures: mean W stock and MRD, and the peaks (section 1) or the 5-10 s
/// window's reduction (section 2).
struct Paper {
    stock: f64,
    /// The reduction of mean W it states, %.
    cut_pct: f64,
    /// Peak W, stock and MRD (section 1).
    peaks: Option<[f64; 2]>,
    /// The 5-10 s window's reduction, fraction (section 2).
    window: Option<f64>,
}

/// Section 1: 0.068 -> 0.0533, "21.5 % reduction", peaks 0.45 -> 0.22.
const SECTION_1: Paper =
    Paper { stock: 0.068, cut_pct: -21.5, peaks: Some([0.45, 0.22]), window: None };
/// Section 2: 0.0554 -> 0.0469 (-15 %), "smaller ... by about 40 %" from the 5th to the 10th s.
const SECTION_2: Paper = Paper { stock: 0.0554, cut_pct: -15.3, peaks: None, window: Some(0.40) };

/// The controllers run on each section: the stock vehicle and the two MR-damper predictions.
pub const CONTROLLERS: [&str; 3] = ["passive", "wheel-load", "clipped-lq"];

/// One section's runs (in [`CONTROLLERS`] order) and their time series.
pub struct SectionRuns {
    /// The scenario's name.
    pub name: String,
    /// Summaries.
    pub runs: Vec<RunSummary>,
    /// Mean W from the 5th to the 10th second, per run.
    pub window_w: Vec<f64>,
    rows: Vec<Vec<Row>>,
}

/// Mean W of `rows` over `[from, to)` s.
fn mean_w(rows: &[Row], from: f64, to: f64) -> f64 {
    let w: Vec<f64> = rows.iter().filter(|r| r.t_s >= from && r.t_s < to).map(|r| r.w).collect();
    w.iter().sum::<f64>() / w.len().max(1) as f64
}

/// The three runs of one section scenario, side by side on the thread pool.
pub fn section(path: &Path) -> Result<SectionRuns, Error> {
    let s = Scenario::load(path)?;
    let every = ((0.002 / s.dt_s).round() as usize).max(1);
    let results: Vec<Result<(RunSummary, Vec<Row>), Error>> = {
        use rayon::prelude::*;
        CONTROLLERS
            .par_iter()
            .map(|c| {
                let mut m = MemoryRecorder::new(every);
                let r = run(&s, c, "reference", RunOptions::default().memory(&mut m))?;
                Ok((r, m.rows))
            })
            .collect()
    };
    let (mut runs, mut rows) = (Vec::new(), Vec::new());
    for r in results {
        let (summary, r) = r?;
        runs.push(summary);
        rows.push(r);
    }
    let window_w = rows.iter().map(|r| mean_w(r, 5.0, 10.0)).collect();
    Ok(SectionRuns { name: s.name, runs, window_w, rows })
}

fn pct(ours: f64, base: f64) -> String {
    format!("{:+.1} %", 100.0 * (ours / base - 1.0))
}

/// The main job: the four section scenarios under `scenarios`, the table printed, the figure
/// drawn to `out/field-tests.png` (and `.svg`).
pub fn main(scenarios: &Path, out: &Path) -> Result<Vec<SectionRuns>, Error> {
    std::fs::create_dir_all(out)?;
    let mut all = Vec::new();
    for name in ["field-1", "field-1-leaf", "field-2", "field-2-leaf"] {
        all.push(section(&scenarios.join(format!("{name}.toml")))?);
    }
    println!(
        "The paper's field tests, predicted: each section calibrated on the stock vehicle alone"
    );
    println!(
        "(15 km/h, MR dampers front only; W from the tyre forces, W^ the spring-seat estimate"
    );
    println!("from the vehicle's sensors, which is what the paper measured)\n");
    println!(
        "{:<14} {:<11} {:>8} {:>8} {:>8} {:>9} {:>8} {:>9}",
        "section", "controller", "W mean", "W^ mean", "W peak", "5-10 s W", "vs stock", "paper"
    );
    for sec in &all {
        let paper = if sec.name.starts_with("field-1") { &SECTION_1 } else { &SECTION_2 };
        let stock = &sec.runs[0].ride;
        for (k, c) in CONTROLLERS.iter().enumerate() {
            let r = &sec.runs[k].ride;
            let (vs, theirs) = if k == 0 {
                (String::new(), format!("{:.4}", paper.stock))
            } else {
                (pct(r.w_mean, stock.w_mean), format!("{:+.1} %", paper.cut_pct))
            };
            println!(
                "{:<14} {:<11} {:>8.4} {:>8.4} {:>8.4} {:>9.4} {:>8} {:>9}",
                sec.name, c, r.w_mean, r.w_hat_mean, r.w_peak, sec.window_w[k], vs, theirs
            );
        }
        let wl = &sec.runs[1].ride;
        match (paper.peaks, paper.window) {
            (Some([ps, pm]), _) => println!(
                "{:<14} peaks: stock {:.3} -> wheel-load {:.3} (paper {ps} -> {pm})",
                "", stock.w_peak, wl.w_peak
            ),
            (_, Some(cut)) => println!(
                "{:<14} 5-10 s: wheel-load {} against stock (paper about -{:.0} %)",
                "",
                pct(sec.window_w[1], sec.window_w[0]),
                100.0 * cut
            ),
            _ => {}
        }
    }
    draw(&all, out)?;
    println!("\nfigure: {}/field-tests.png (and .svg)", out.display());
    Ok(all)
}

/// W(t) of the stock vehicle and the two MR-damper predictions, one panel per section (the
/// linear springs' sections; the leaf-friction ones look alike).
fn draw(all: &[SectionRuns], out: &Path) -> Result<(), Error> {
    let shown: Vec<&SectionRuns> = all.iter().filter(|s| !s.name.ends_with("-leaf")).collect();
    let points: Vec<Vec<Vec<(f64, f64)>>> =
        shown.iter().map(|s| s.rows.iter().map(|r| plots::w_points(r, 2.0)).collect()).collect();
    let labels = ["stock dampers", "MRD front, wheel-load", "MRD front, clipped-lq"];
    let groups: Vec<Vec<Series>> = points
        .iter()
        .map(|p| {
            p.iter()
                .zip(labels)
                .map(|(points, label)| Series { label: label.into(), points })
                .collect()
        })
        .collect();
    let titles: Vec<String> = shown
        .iter()
        .map(|s| {
            let n = if s.name == "field-1" { "1 (as Fig. 11)" } else { "2 (as Fig. 14)" };
            format!("off-road section {n}: W(t) at 15 km/h")
        })
        .collect();
    plots::panels(&out.join("field-tests"), &titles, "t [s]", "W [-]", &groups)
        .map_err(Error::Output)
}
