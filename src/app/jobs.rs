//! The command line's jobs: run, compare, the paper's case.

use std::path::Path;

use mrd::control::{try_controller_by_name, Controller, CORNER_NAMES};

use crate::params::VehicleParams;
use crate::plots::{self, Series};
use crate::reference::ReferenceModel;
use crate::scenario::Scenario;
use crate::sim::{self, MemoryRecorder, Recorder, RunSummary, Tee};
use crate::Error;

/// The paper's reported figures for its simulation case (Makowski & Knap 2018).
pub mod paper {
    /// Mean W with the stock dampers.
    pub const W_MEAN_STOCK: f64 = 0.139;
    /// Peak W with the stock dampers.
    pub const W_PEAK_STOCK: f64 = 0.158;
    /// Mean W with the controlled MR dampers.
    pub const W_MEAN_CONTROLLED: f64 = 0.0845;
    /// Peak W with the controlled MR dampers.
    pub const W_PEAK_CONTROLLED: f64 = 0.102;
}

/// Vehicle models a run can use.
pub const MODELS: [&str; 3] = ["reference", "rapier", "bevy"];

/// A controller by name for a scenario's vehicle, or a one-line error (an unknown name lists the
/// known ones).
pub fn make_controller(
    name: &str,
    s: &Scenario,
    vehicle: &VehicleParams,
) -> Result<Box<dyn Controller>, Error> {
    let mut cfg = s.controller;
    cfg.lq.vehicle = *vehicle;
    try_controller_by_name(name, &cfg).map_err(|e| Error::Other(format!("--controller: {e}")))
}

/// Vehicle parameters for a scenario (its URDF, or the shipped `assets/honker.urdf`).
pub fn vehicle_params(s: &Scenario) -> Result<VehicleParams, Error> {
    Ok(crate::urdf::HonkerUrdf::for_scenario(s.urdf.as_ref())?.params)
}

/// How `honker run` writes a run's time series.
#[derive(Clone, Debug)]
pub struct TimeSeriesOptions {
    /// The file, `.csv` or `.parquet` by its extension; `None`: `timeseries.csv` in the output
    /// folder.
    pub path: Option<std::path::PathBuf>,
    /// Keep one step in this many (1: every step).
    pub every: usize,
    /// Write no time series.
    pub off: bool,
    /// Draw a progress bar on stderr once a run has taken two seconds.
    pub progress: bool,
}

impl Default for TimeSeriesOptions {
    fn default() -> Self {
        Self {
            path: None,
            every: 1,
            off: false,
            progress: false,
        }
    }
}

/// The largest time series a run writes, bytes (2 GiB): past it, `--record-every` or
/// `--no-timeseries`.
pub const MAX_TIMESERIES_BYTES: u64 = 2 << 30;

/// Run one scenario with one controller on one model. With `out`, writes `summary.json` and
/// `timeseries.csv` there; `memory` keeps rows for plotting.
pub fn run(
    s: &Scenario,
    controller: &str,
    model: &str,
    out: Option<&Path>,
    memory: Option<&mut MemoryRecorder>,
) -> Result<RunSummary, Error> {
    run_with(
        s,
        controller,
        model,
        out,
        &TimeSeriesOptions::default(),
        memory,
    )
}

/// [`run`] with the time series' options.
pub fn run_with(
    s: &Scenario,
    controller: &str,
    model: &str,
    out: Option<&Path>,
    ts: &TimeSeriesOptions,
    memory: Option<&mut MemoryRecorder>,
) -> Result<RunSummary, Error> {
    let params = vehicle_params(s)?;
    params
        .check()
        .map_err(|e| Error::Other(format!("vehicle: {e}")))?;
    let mut ctrl = make_controller(controller, s, &params)?;
    if ts.every == 0 {
        return Err(Error::Other("--record-every: must be at least 1".into()));
    }
    let steps = (s.duration_s / s.dt_s).round() as u64;
    let ts_path = match (out, ts.off) {
        (Some(dir), false) => Some(
            ts.path
                .clone()
                .unwrap_or_else(|| dir.join("timeseries.csv")),
        ),
        _ => None,
    };
    if let Some(p) = &ts_path {
        crate::record::check_timeseries_path(p).map_err(Error::Other)?;
        // Before any output: a time series that would fill the disk is refused.
        let rows = steps.div_ceil(ts.every as u64);
        let bytes = rows.saturating_mul(crate::record::row_bytes(p));
        if bytes > MAX_TIMESERIES_BYTES {
            return Err(Error::Other(format!(
                "{}: `duration_s`: {steps} steps would write a time series of about {:.1} GB \
                 (limit {} GB): give --record-every N (N >= {}) or --no-timeseries",
                s.source,
                bytes as f64 / 1e9,
                MAX_TIMESERIES_BYTES >> 30,
                bytes.div_ceil(MAX_TIMESERIES_BYTES) * ts.every as u64
            )));
        }
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Other(format!("{}: {e}", dir.display())))?;
    }
    let mut file = match &ts_path {
        Some(p) => Some(crate::record::Decimate::new(
            ts.every,
            crate::record::create_timeseries(p).map_err(Error::Other)?,
        )),
        None => None,
    };
    let mut sinks: Vec<&mut dyn Recorder> = Vec::new();
    if let Some(c) = file.as_mut() {
        sinks.push(c);
    }
    if let Some(m) = memory {
        sinks.push(m);
    }
    let mut tee = Tee(sinks);
    let rec: Option<&mut dyn Recorder> = if tee.0.is_empty() {
        None
    } else {
        Some(&mut tee)
    };
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} {controller} {model}", s.name));
    let started = std::time::Instant::now();
    let mut shown = false;
    let mut progress = |done: u64| {
        if ts.progress && !shown && started.elapsed().as_secs_f64() > 2.0 {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position(done);
    };
    let summary = match model {
        "reference" => {
            let road = crate::road_for(s, &params)?;
            let mut plant = ReferenceModel::new(params, road, [s.seat_x_m, s.seat_y_m])
                .with_integrator(s.reference_integrator);
            sim::run_with_progress(
                &mut plant,
                &params,
                s,
                ctrl.as_mut(),
                "reference",
                rec,
                &mut progress,
            )?
            .0
        }
        "rapier" => {
            let urdf = crate::urdf::HonkerUrdf::for_scenario(s.urdf.as_ref())?;
            let (road, hf) = crate::road_and_ground(s, &params, true)?;
            let mut plant = crate::rapier_model::RapierHonker::new(
                &urdf,
                road,
                s.dt_s,
                [s.seat_x_m, s.seat_y_m],
                crate::rapier_model::RapierOptions {
                    solver_iterations: s.rapier_solver_iterations,
                },
                hf.as_ref(),
            );
            sim::run_with_progress(
                &mut plant,
                &params,
                s,
                ctrl.as_mut(),
                "rapier",
                rec,
                &mut progress,
            )?
            .0
        }
        "bevy" => crate::bevy_model::run(s, ctrl, rec)?,
        other => {
            return Err(Error::Other(format!(
                "--model: unknown model `{other}` (known: {})",
                MODELS.join(", ")
            )))
        }
    };
    drop(tee);
    bar.finish_and_clear();
    let r = &summary.ride;
    if let Some((name, v)) = [
        ("W mean", r.w_mean),
        ("W peak", r.w_peak),
        ("W_hat mean", r.w_hat_mean),
        ("a_w", r.a_w_mps2),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
    {
        return Err(Error::Diverged(format!(
            "{}: the run with {controller} on {model} diverged ({name} is {v}): no summary written",
            s.source
        )));
    }
    if let Some(dir) = out {
        let json =
            serde_json::to_string_pretty(&summary).map_err(|e| Error::Other(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), json + "\n")?;
    }
    Ok(summary)
}

/// `honker bound`: the semi-active bound and the active floor of a scenario, printed beside the
/// stock damper's and written to `out/bound.json`.
pub fn bound(s: &Scenario, out: &Path) -> Result<(), Error> {
    let params = vehicle_params(s)?;
    params
        .check()
        .map_err(|e| Error::Other(format!("vehicle: {e}")))?;
    let passive = run(s, "passive", "reference", None, None)?;
    let b = crate::bound::bound(s, &params)?;
    let p = passive.ride.w_mean;
    println!("{:<38} {:>9} {:>10}", "", "W mean", "x passive");
    println!("{:<38} {:>9.4} {:>10.3}", "stock dampers (passive)", p, 1.0);
    for r in &b.runs {
        let what = match r.kind.as_str() {
            "active" => format!("active floor, {:.2} s preview", r.horizon_s),
            "semi-active" => format!(
                "semi-active oracle, {:.3} s, r {:.3}",
                r.horizon_s, r.force_weight
            ),
            other => other.to_string(),
        };
        println!(
            "{what:<38} {:>9.4} {:>10.3}",
            r.ride.w_mean,
            r.ride.w_mean / p
        );
    }
    println!(
        "semi-active bound {:.4} ({:.3} x passive), active floor {:.4} ({:.3} x)",
        b.semi_active_w_mean,
        b.semi_active_w_mean / p,
        b.active_w_mean,
        b.active_w_mean / p
    );
    std::fs::create_dir_all(out).map_err(|e| Error::Other(format!("{}: {e}", out.display())))?;
    let mut v = serde_json::to_value(&b).map_err(|e| Error::Other(e.to_string()))?;
    v["passive_w_mean"] = serde_json::json!(p);
    let json = serde_json::to_string_pretty(&v).map_err(|e| Error::Other(e.to_string()))?;
    let file = out.join("bound.json");
    std::fs::write(&file, json + "\n")
        .map_err(|e| Error::Other(format!("{}: {e}", file.display())))?;
    Ok(())
}

/// Print a table of summaries.
pub fn print_table(rows: &[RunSummary]) {
    println!(
        "{:<12} {:>8} {:>8} {:>8} {:>8} {:>9} {:>10} {:>7}",
        "controller",
        "W mean",
        "W peak",
        "W^ mean",
        "a_w m/s2",
        "lift-off s",
        "real-time",
        "faults"
    );
    for r in rows {
        println!(
            "{:<12} {:>8.4} {:>8.4} {:>8.4} {:>8.3} {:>10.3} {:>9.0}x {:>7}",
            r.controller,
            r.ride.w_mean,
            r.ride.w_peak,
            r.ride.w_hat_mean,
            r.ride.a_w_mps2,
            r.ride.lift_off_s.iter().sum::<f64>(),
            r.real_time_factor,
            r.faults
        );
    }
}

/// Run several controllers on one scenario; write each run under `out/<controller>/`, print a
/// table (with each controller's mean W as a fraction of passive's and, with `with_bound`, of the
/// semi-active bound of [`crate::bound`]) and draw: mean and peak W as bars with passive and the
/// bound marked (`w_bars`), W(t) smoothed over a second (`w`), the coil currents (`currents`).
pub fn compare(
    s: &Scenario,
    controllers: &[String],
    model: &str,
    out: &Path,
    with_bound: bool,
) -> Result<Vec<RunSummary>, Error> {
    let params = vehicle_params(s)?;
    for c in controllers {
        make_controller(c, s, &params)?;
    }
    let mut summaries = Vec::new();
    let mut kept = Vec::new();
    let every = ((0.005 / s.dt_s).round() as usize).max(1);
    for c in controllers {
        let mut mem = MemoryRecorder::new(every);
        summaries.push(run(s, c, model, Some(&out.join(c)), Some(&mut mem))?);
        kept.push(mem.rows);
    }
    let passive = match summaries.iter().find(|r| r.controller == "passive") {
        Some(p) => p.ride.w_mean,
        None => run(s, "passive", model, None, None)?.ride.w_mean,
    };
    let bound = if with_bound {
        Some(crate::bound::bound(s, &params)?)
    } else {
        None
    };
    print_table(&summaries);
    println!();
    println!(
        "{:<12} {:>8} {:>10} {:>10}",
        "controller", "W mean", "x passive", "x bound"
    );
    for r in &summaries {
        let xb = bound.as_ref().map_or("-".to_string(), |b| {
            format!("{:.3}", r.ride.w_mean / b.semi_active_w_mean)
        });
        println!(
            "{:<12} {:>8.4} {:>10.3} {:>10}",
            r.controller,
            r.ride.w_mean,
            r.ride.w_mean / passive,
            xb
        );
    }
    if let Some(b) = &bound {
        println!(
            "semi-active bound {:.4} ({:.3} x passive); active floor {:.4} ({:.3} x passive)",
            b.semi_active_w_mean,
            b.semi_active_w_mean / passive,
            b.active_w_mean,
            b.active_w_mean / passive
        );
    }
    let bars: Vec<plots::Bar> = summaries
        .iter()
        .map(|r| plots::Bar {
            label: r.controller.clone(),
            left: r.ride.w_mean,
            right: r.ride.w_peak,
        })
        .collect();
    let mut marks = vec![("passive".to_string(), passive)];
    if let Some(b) = &bound {
        marks.push(("semi-active bound".to_string(), b.semi_active_w_mean));
    }
    plots::bars(
        &out.join("w_bars"),
        [&format!("mean W: {}", s.name), "peak W"],
        &bars,
        &marks,
    )
    .map_err(Error::Other)?;
    let w: Vec<Vec<(f64, f64)>> = kept
        .iter()
        .map(|r| plots::moving_mean(&plots::w_points(r, s.settle_s), 1.0))
        .collect();
    let series: Vec<Series> = controllers
        .iter()
        .zip(&w)
        .map(|(c, p)| Series {
            label: c.clone(),
            points: p,
        })
        .collect();
    plots::line_chart(
        &out.join("w"),
        &format!("W(t), moving mean over 1 s: {}", s.name),
        "t [s]",
        "W [-]",
        &series,
        false,
    )
    .map_err(Error::Other)?;
    let currents: Vec<Vec<Vec<(f64, f64)>>> = kept
        .iter()
        .map(|r| {
            (0..4)
                .map(|i| plots::current_points(r, i, s.settle_s))
                .collect()
        })
        .collect();
    let groups: Vec<Vec<Series>> = currents
        .iter()
        .map(|per| {
            per.iter()
                .enumerate()
                .map(|(i, p)| Series {
                    label: CORNER_NAMES[i].to_string(),
                    points: p,
                })
                .collect()
        })
        .collect();
    let titles: Vec<String> = controllers
        .iter()
        .map(|c| format!("coil currents: {c}"))
        .collect();
    plots::panels(&out.join("currents"), &titles, "t [s]", "I [A]", &groups)
        .map_err(Error::Other)?;
    let mut v = serde_json::json!({ "runs": summaries, "passive_w_mean": passive });
    if let Some(b) = &bound {
        v["bound"] = serde_json::to_value(b).map_err(|e| Error::Other(e.to_string()))?;
    }
    let json = serde_json::to_string_pretty(&v).map_err(|e| Error::Other(e.to_string()))?;
    std::fs::write(out.join("compare.json"), json + "\n")?;
    Ok(summaries)
}

/// The main job: the paper's case with `passive` and `wheel-load`, printed beside the paper's
/// figures, with the paper's Fig. 6 (W(t)) and Fig. 7 (currents) drawn to `out/`.
pub fn paper_case(out: &Path) -> Result<(RunSummary, RunSummary), Error> {
    let s = Scenario::paper();
    std::fs::create_dir_all(out)?;
    let every = ((0.002 / s.dt_s).round() as usize).max(1);
    let mut m_p = MemoryRecorder::new(every);
    let mut m_c = MemoryRecorder::new(every);
    let passive = run(
        &s,
        "passive",
        "reference",
        Some(&out.join("passive")),
        Some(&mut m_p),
    )?;
    let control = run(
        &s,
        "wheel-load",
        "reference",
        Some(&out.join("wheel-load")),
        Some(&mut m_c),
    )?;
    println!(
        "Honker 2000, paper case: sine {} (reference 7-DOF model)",
        s.description
    );
    println!(
        "{:<28} {:>10} {:>10} {:>10} {:>10}",
        "", "W mean", "paper", "W peak", "paper"
    );
    println!(
        "{:<28} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
        "stock dampers (passive)",
        passive.ride.w_mean,
        paper::W_MEAN_STOCK,
        passive.ride.w_peak,
        paper::W_PEAK_STOCK
    );
    println!(
        "{:<28} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
        "controlled MRD (wheel-load)",
        control.ride.w_mean,
        paper::W_MEAN_CONTROLLED,
        control.ride.w_peak,
        paper::W_PEAK_CONTROLLED
    );
    let ours = 100.0 * (1.0 - control.ride.w_mean / passive.ride.w_mean);
    let theirs = 100.0 * (1.0 - paper::W_MEAN_CONTROLLED / paper::W_MEAN_STOCK);
    println!("mean W reduction: {ours:.1} % (paper {theirs:.1} %)");
    println!(
        "real-time factor: {:.0}x passive, {:.0}x wheel-load",
        passive.real_time_factor, control.real_time_factor
    );
    let wp = plots::w_points(&m_p.rows, s.settle_s);
    let wc = plots::w_points(&m_c.rows, s.settle_s);
    plots::line_chart(
        &out.join("fig6_w"),
        "Fig. 6: ratio of wheel-load variation W(t)",
        "t [s]",
        "W [-]",
        &[
            Series {
                label: "stock dampers".into(),
                points: &wp,
            },
            Series {
                label: "controlled MRD (wheel-load)".into(),
                points: &wc,
            },
        ],
        false,
    )
    .map_err(Error::Other)?;
    // The last two seconds, so that the four currents can be told apart.
    let from = (s.duration_s - 2.0).max(s.settle_s);
    let cur: Vec<Vec<(f64, f64)>> = (0..4)
        .map(|i| plots::current_points(&m_c.rows, i, from))
        .collect();
    let series: Vec<Series> = cur
        .iter()
        .enumerate()
        .map(|(i, p)| Series {
            label: CORNER_NAMES[i].into(),
            points: p,
        })
        .collect();
    plots::line_chart(
        &out.join("fig7_currents"),
        "Fig. 7: MR damper coil currents",
        "t [s]",
        "I [A]",
        &series,
        false,
    )
    .map_err(Error::Other)?;
    println!(
        "figures: {0}/fig6_w.png, {0}/fig7_currents.png (and .svg)",
        out.display()
    );
    Ok((passive, control))
}
