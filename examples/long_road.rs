//! The hour of `assets/scenarios/hour-class-d.toml` (14.8 km of class D at 15 km/h, then 200 m of
//! flat) with `wheel-load` on the three vehicle models, five minutes at a time: a Markdown table
//! to stdout and the figure
//!
//!     cargo run --release --example long_road -- docs/long-road-w
//!
//! (`docs/long-road-w.png` and `.svg`: mean W in each five minutes on the reference model, rapier
//! and bevy). rapier and bevy keep positions in f32 and keep their world's origin under the
//! vehicle (`mrd::origin`); without it they drove 5 % fast 4-8 km out and 6 % slow beyond, and
//! their W strayed from the reference model's by up to 12 and 15 %. Takes about a minute and a
//! half (bevy's hour is most of it).

mod common;

use honker::app::plots::{line_chart, Series};
use honker::input::scenario::Scenario;
use honker::model::sim::MemoryRecorder;

/// Length of a window, s.
const WINDOW_S: f64 = 300.0;
const MODELS: [&str; 3] = ["reference", "rapier", "bevy"];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (out, root) = common::out_and_root("out/long-road-w");
    let s = Scenario::load(root.join("assets/scenarios/hour-class-d.toml"))?;
    let mut windows: Vec<Vec<(f64, f64)>> = Vec::new();
    for model in MODELS {
        eprintln!("{model}: an hour of class D ...");
        // One row in ten (every 10 ms) is plenty for a five-minute mean.
        let mut rows = MemoryRecorder::new(10);
        let summary = honker::app::jobs::run(
            &s,
            "wheel-load",
            model,
            honker::app::jobs::RunOptions::default().memory(&mut rows),
        )?;
        eprintln!(
            "{model}: mean W {:.4}, {:.0}x real time",
            summary.ride.w_mean, summary.real_time_factor
        );
        let n = (s.duration_s / WINDOW_S).ceil() as usize;
        let mut sums = vec![(0.0, 0u64); n];
        for r in &rows.rows {
            let k = ((r.t_s / WINDOW_S) as usize).min(n - 1);
            sums[k].0 += r.w;
            sums[k].1 += 1;
        }
        windows.push(
            sums.iter()
                .enumerate()
                .map(|(k, (sum, count))| ((k as f64 + 0.5) * WINDOW_S / 60.0, sum / *count as f64))
                .collect(),
        );
    }
    println!("| minutes | reference | rapier | bevy |");
    println!("|---|---|---|---|");
    for (k, &(_, reference)) in windows[0].iter().enumerate() {
        let cell = |m: usize| {
            let w = windows[m][k].1;
            format!("{w:.4} ({:+.1} %)", 100.0 * (w / reference - 1.0))
        };
        println!(
            "| {:.0}-{:.0} | {reference:.4} | {} | {} |",
            k as f64 * WINDOW_S / 60.0,
            (k + 1) as f64 * WINDOW_S / 60.0,
            cell(1),
            cell(2)
        );
    }
    let series: Vec<Series> = MODELS
        .iter()
        .zip(&windows)
        .map(|(m, points)| Series { label: m.to_string(), points })
        .collect();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    line_chart(
        &out,
        "An hour of class D at 15 km/h, wheel-load: mean W in each five minutes",
        "time, min (the last 48 s on the flat)",
        "mean W",
        &series,
        false,
    )?;
    eprintln!("wrote {}.png and .svg", out.display());
    Ok(())
}
