//! `honker compare`: several controllers on one scenario, side by side, against the stock damper
//! and the semi-active bound.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use mrd::control::CORNER_NAMES;

use crate::app::bound::Bound;
use crate::app::jobs::{
    make_controller, print_table, run, vehicle_params, RunOptions, TimeSeriesOptions,
};
use crate::app::plots::{self, Series};
use crate::input::scenario::Scenario;
use crate::model::sim::{MemoryRecorder, Row, RunSummary};
use crate::Error;

/// Run several controllers on one scenario; write each run under `out/<controller>/`, print a
/// table (with each controller's mean W as a fraction of passive's and, with `with_bound`, of the
/// semi-active bound of [`crate::app::bound`]) and draw: mean and peak W as bars with passive and the
/// bound marked (`w_bars`), W(t) smoothed over a second (`w`), the coil currents (`currents`).
/// Each controller's time series goes to `out/<controller>/` as `ts` says: its `path` is the
/// file's name there (`timeseries.csv` when `None`; `.csv` or `.parquet`), one step in
/// `ts.every` kept, none with `ts.off`.
pub fn compare(
    s: &Scenario,
    controllers: &[String],
    model: &str,
    out: &Path,
    with_bound: bool,
    ts: &TimeSeriesOptions,
) -> Result<Vec<RunSummary>, Error> {
    let params = vehicle_params(s)?;
    ts.check_every()?;
    let ts_name = ts.path.clone().unwrap_or_else(|| PathBuf::from("timeseries.csv"));
    check(s, controllers, &params, ts, &ts_name)?;
    let steps = s.steps();
    let every = ((0.005 / s.dt_s).round() as usize).max(1);
    // One progress over every run: the controllers', passive's if not among them, the bound's.
    let with_passive = !controllers.iter().any(|c| c == "passive");
    let opts = crate::app::bound::BoundOptions::default();
    let runs = controllers.len() as u64 + with_passive as u64;
    let bound_steps = if with_bound { crate::app::bound::most_steps(s, &opts) } else { 0 };
    let bar = crate::app::progress::Progress::new(
        runs * steps + bound_steps,
        "steps",
        format!("compare {}", s.name),
    );
    // The controllers' runs side by side on the thread pool, and beside them the stock damper's
    // (when it is not among them) and the bound's: each run is the one `honker run` makes, on
    // whichever thread, and the results come back in the controllers' order.
    // the runs share one vehicle and step: their exact steps are built once
    let exact_steps = crate::model::reference::ExactSteps::shared();
    let (done, (own_passive, bound)) = rayon::join(
        || {
            controllers
                .par_iter()
                .map(|c| {
                    let mut mem = MemoryRecorder::new(every);
                    let dir = out.join(c);
                    let ts = TimeSeriesOptions { path: Some(dir.join(&ts_name)), ..*ts };
                    let mut told = bar.share();
                    let opts = RunOptions {
                        out: Some(&dir),
                        timeseries: ts,
                        memory: Some(&mut mem),
                        progress: Some(&mut told),
                        exact_steps: Some(exact_steps.clone()),
                    };
                    let r = run(s, c, model, opts);
                    r.map(|r| (r, mem.rows))
                })
                .collect::<Result<Vec<_>, Error>>()
        },
        || {
            let passive = with_passive
                .then(|| {
                    let mut told = bar.share();
                    run(
                        s,
                        "passive",
                        model,
                        RunOptions::default().progress(&mut told).exact_steps(&exact_steps),
                    )
                })
                .transpose();
            let bound = with_bound
                .then(|| crate::app::bound::bound_reporting(s, &params, &opts, &bar))
                .transpose();
            (passive, bound)
        },
    );
    let (summaries, kept): (Vec<RunSummary>, Vec<Vec<Row>>) = done?.into_iter().unzip();
    let (own_passive, bound) = (own_passive?, bound?);
    let passive = match summaries.iter().find(|r| r.controller == "passive") {
        Some(p) => p.ride.w_mean,
        None => own_passive.map_or(f64::NAN, |r| r.ride.w_mean),
    };
    bar.finish();
    print_comparison(&summaries, passive, bound.as_ref());
    draw(s, controllers, &summaries, &kept, passive, bound.as_ref(), out)?;
    write_json(&summaries, passive, bound.as_ref(), out)?;
    Ok(summaries)
}

/// The controllers, each once and each one that builds, and their time series inside the limit,
/// before any run.
fn check(
    s: &Scenario,
    controllers: &[String],
    params: &crate::model::params::VehicleParams,
    ts: &TimeSeriesOptions,
    ts_name: &Path,
) -> Result<(), Error> {
    crate::app::record::check_timeseries_path(ts_name).map_err(Error::Usage)?;
    for (i, c) in controllers.iter().enumerate() {
        make_controller(c, s, params).map_err(|e| Error::Usage(format!("--controllers: {e}")))?;
        if controllers[..i].contains(c) {
            return Err(Error::Usage(format!(
                "--controllers: `{c}` twice (each controller's runs go to OUT/<controller>/)"
            )));
        }
    }
    if !ts.off {
        crate::app::jobs::check_total_timeseries(
            &format!("{}: --controllers", s.source),
            &vec![s.steps(); controllers.len()],
            ts.every,
            ts_name,
            "give --record-every N or --no-timeseries, compare fewer controllers at once or \
             shorten `duration_s`",
        )?;
    }
    Ok(())
}

/// `compare.json`: every run's summary, passive's mean W and the bound, if asked for.
fn write_json(
    summaries: &[RunSummary],
    passive: f64,
    bound: Option<&crate::app::bound::Bound>,
    out: &Path,
) -> Result<(), Error> {
    let mut v = serde_json::json!({ "runs": summaries, "passive_w_mean": passive });
    if let Some(b) = bound {
        v["bound"] = serde_json::to_value(b).map_err(|e| Error::Output(e.to_string()))?;
    }
    let json = serde_json::to_string_pretty(&v).map_err(|e| Error::Output(e.to_string()))?;
    std::fs::write(out.join("compare.json"), json + "\n")?;
    Ok(())
}

/// The runs' table, then each controller's mean W against passive's and the bound's.
fn print_comparison(summaries: &[RunSummary], passive: f64, bound: Option<&Bound>) {
    print_table(summaries);
    let threads = rayon::current_num_threads();
    if threads > 1 {
        // (each run alone, as `honker run` makes it, runs faster)
        println!("(real-time: each run's own, up to {threads} runs at a time)");
    }
    println!();
    println!("{:<12} {:>8} {:>10} {:>10}", "controller", "W mean", "x passive", "x bound");
    for r in summaries {
        let xb = bound
            .map_or("-".to_string(), |b| format!("{:.3}", r.ride.w_mean / b.optimum_upper_w_mean));
        println!(
            "{:<12} {:>8.4} {:>10.3} {:>10}",
            r.controller,
            r.ride.w_mean,
            r.ride.w_mean / passive,
            xb
        );
    }
    if let Some(b) = bound {
        println!(
            "bound (best admissible command, whole road known) {:.4} ({:.3} x passive); active \
             LQ {:.4} ({:.3} x passive)",
            b.optimum_upper_w_mean,
            b.optimum_upper_w_mean / passive,
            b.active_lq_w_mean,
            b.active_lq_w_mean / passive
        );
    }
}

/// `w_bars`, `w` and `currents`, as PNG and SVG in `out`.
fn draw(
    s: &Scenario,
    controllers: &[String],
    summaries: &[RunSummary],
    kept: &[Vec<Row>],
    passive: f64,
    bound: Option<&Bound>,
    out: &Path,
) -> Result<(), Error> {
    let bars: Vec<plots::Bar> = summaries
        .iter()
        .map(|r| plots::Bar {
            label: r.controller.clone(),
            left: r.ride.w_mean,
            right: r.ride.w_peak,
        })
        .collect();
    let mut marks = vec![("passive".to_string(), passive)];
    if let Some(b) = bound {
        marks.push(("bound".to_string(), b.optimum_upper_w_mean));
    }
    plots::bars(&out.join("w_bars"), [&format!("mean W: {}", s.name), "peak W"], &bars, &marks)
        .map_err(Error::Output)?;
    let w: Vec<Vec<(f64, f64)>> =
        kept.iter().map(|r| plots::moving_mean(&plots::w_points(r, s.settle_s), 1.0)).collect();
    let series: Vec<Series> =
        controllers.iter().zip(&w).map(|(c, p)| Series { label: c.clone(), points: p }).collect();
    plots::line_chart(
        &out.join("w"),
        &format!("W(t), moving mean over 1 s: {}", s.name),
        "t [s]",
        "W [-]",
        &series,
        false,
    )
    .map_err(Error::Output)?;
    let currents: Vec<Vec<Vec<(f64, f64)>>> = kept
        .iter()
        .map(|r| (0..4).map(|i| plots::current_points(r, i, s.settle_s)).collect())
        .collect();
    let groups: Vec<Vec<Series>> = currents
        .iter()
        .map(|per| {
            per.iter()
                .enumerate()
                .map(|(i, p)| Series { label: CORNER_NAMES[i].to_string(), points: p })
                .collect()
        })
        .collect();
    let titles: Vec<String> = controllers.iter().map(|c| format!("coil currents: {c}")).collect();
    plots::panels(&out.join("currents"), &titles, "t [s]", "I [A]", &groups).map_err(Error::Output)
}
