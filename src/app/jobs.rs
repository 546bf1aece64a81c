//! A run: one scenario, one controller, one model, its summary and time series; the controllers
//! by name; the `bound` command.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mrd::control::{try_controller_by_name, Controller};

use crate::input::scenario::Scenario;
use crate::model::params::VehicleParams;
use crate::model::reference::{ExactSteps, ReferenceModel};
use crate::model::sim::{self, MemoryRecorder, Recorder, RunSummary, Tee};
use crate::Error;

/// Vehicle models a run can use.
pub const MODELS: [&str; 3] = ["reference", "rapier", "bevy"];

/// A controller by name for a scenario's vehicle, or a one-line error (an unknown name lists the
/// known ones).
pub fn make_controller(
    name: &str,
    s: &Scenario,
    vehicle: &VehicleParams,
) -> Result<Box<dyn Controller>, Error> {
    if name == "replay" {
        return match &s.commands {
            Some(c) => Ok(Box::new(mrd::control::Replay::new((**c).clone()))),
            None => Err(Error::Usage(
                "`replay` plays a command file: give --commands FILE (`honker bound` writes one)"
                    .into(),
            )),
        };
    }
    let mut cfg = s.controller;
    cfg.lq.vehicle = *vehicle;
    try_controller_by_name(name, &cfg).map_err(|e| match e {
        // (an unknown name: the command line knows `replay` too)
        mrd::Error::Invalid(m) if m.starts_with("unknown controller") => {
            Error::Usage(format!("{m}, replay"))
        }
        e => Error::Usage(e.to_string()),
    })
}

/// Vehicle parameters for a scenario (its URDF, or the shipped `assets/honker.urdf`).
pub fn vehicle_params(s: &Scenario) -> Result<VehicleParams, Error> {
    Ok(crate::input::urdf::HonkerUrdf::for_scenario(s.urdf.as_ref())?.params)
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

impl TimeSeriesOptions {
    /// Refuse a decimation of 0 (keep one step in none), before any output.
    pub fn check_every(&self) -> Result<(), Error> {
        if self.every == 0 {
            return Err(Error::Usage("--record-every: must be at least 1".into()));
        }
        Ok(())
    }
}

impl Default for TimeSeriesOptions {
    fn default() -> Self {
        Self { path: None, every: 1, off: false, progress: false }
    }
}

/// The largest time series a run writes, bytes (2 GiB): past it, `--record-every` or
/// `--no-timeseries`.
pub const MAX_TIMESERIES_BYTES: u64 = 2 << 30;

/// What a run writes and shares besides its summary ([`run`]). The default writes nothing and
/// shares nothing.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// The folder `summary.json` and the time series go to; `None`: nothing written.
    pub out: Option<&'a Path>,
    /// How the time series is written there.
    pub timeseries: TimeSeriesOptions,
    /// Where the rows are kept in memory too (for plotting).
    pub memory: Option<&'a mut MemoryRecorder>,
    /// Told the steps done after each batch; `None`: a bar of the run's own where
    /// `timeseries.progress` asks for one.
    pub progress: Option<&'a mut dyn FnMut(u64)>,
    /// Exact steps shared with the other runs of a sweep, tuning or bound (reference model).
    pub exact_steps: Option<Arc<ExactSteps>>,
}

impl<'a> RunOptions<'a> {
    /// Write `summary.json` and the time series into `out`.
    pub fn out(mut self, out: &'a Path) -> Self {
        self.out = Some(out);
        self
    }

    /// Keep the rows in `memory` too.
    pub fn memory(mut self, memory: &'a mut MemoryRecorder) -> Self {
        self.memory = Some(memory);
        self
    }

    /// Tell `progress` the steps done.
    pub fn progress(mut self, progress: &'a mut dyn FnMut(u64)) -> Self {
        self.progress = Some(progress);
        self
    }

    /// Share exact steps with the other runs that hold `table`.
    pub fn exact_steps(mut self, table: &Arc<ExactSteps>) -> Self {
        self.exact_steps = Some(table.clone());
        self
    }
}

/// The summary of one run that writes nothing.
pub fn summary(s: &Scenario, controller: &str, model: &str) -> Result<RunSummary, Error> {
    run(s, controller, model, RunOptions::default())
}

/// Mean W (dimensionless) of one run that writes nothing: the figure the examples and tests
/// compare.
pub fn w_mean(s: &Scenario, controller: &str, model: &str) -> Result<f64, Error> {
    Ok(summary(s, controller, model)?.ride.w_mean)
}

/// Run one scenario with one controller on one model, as `opts` says.
pub fn run(
    s: &Scenario,
    controller: &str,
    model: &str,
    opts: RunOptions<'_>,
) -> Result<RunSummary, Error> {
    let RunOptions { out, timeseries: ts, memory, progress: told, exact_steps } = opts;
    let params = vehicle_params(s)?;
    params.check().map_err(|e| Error::Usage(format!("vehicle: {e}")))?;
    let ctrl = make_controller(controller, s, &params)
        .map_err(|e| Error::Usage(format!("--controller: {e}")))?;
    check_plant(s, model)?;
    // the controller designed on the nominal vehicle, the plant the one the scenario departs to
    let params = s.plant.vehicle(&params);
    let steps = s.steps();
    // The vehicle, its road and ground are built (and a bad terrain refused) before any output.
    let plant = build(s, model, &params, ctrl, exact_steps)?;
    let mut file = timeseries_file(s, out, &ts, steps)?;
    let ts_path = file.as_ref().map(|(_, p)| p.display().to_string());
    let mut sinks: Vec<&mut dyn Recorder> = Vec::new();
    if let Some((c, _)) = file.as_mut() {
        sinks.push(c);
    }
    if let Some(m) = memory {
        sinks.push(m);
    }
    let mut tee = Tee(sinks);
    let rec: Option<&mut dyn Recorder> = if tee.0.is_empty() { None } else { Some(&mut tee) };
    let bar = crate::app::progress::Progress::new(
        steps,
        "steps",
        format!("{} {controller} {model}", s.name),
    );
    let mut own = |done: u64| {
        if ts.progress {
            bar.set_position(done);
        }
    };
    let progress: &mut dyn FnMut(u64) = match told {
        Some(p) => p,
        None => &mut own,
    };
    // (the run loop's only writes are the time series')
    let summary = simulate(s, plant, &params, rec, progress).map_err(|e| match (e, &ts_path) {
        (Error::Io(e), Some(p)) => Error::Output(format!("{p}: writing the time series: {e}")),
        (e, _) => e,
    })?;
    drop(tee);
    bar.finish();
    check_finite(s, controller, model, &summary)?;
    if let Some(dir) = out {
        let json =
            serde_json::to_string_pretty(&summary).map_err(|e| Error::Output(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), json + "\n")?;
    }
    Ok(summary)
}

/// Several runs' time series, `steps` steps each, one step in `every` kept, in files like `file`
/// (its extension sets the size of a row), refused when together they would pass
/// [`MAX_TIMESERIES_BYTES`] (each run alone is checked as it starts; many runs inside the limit
/// could still fill the disk one after another). `what` names the input and the flag, `advice`
/// what to do instead.
pub fn check_total_timeseries(
    what: &str,
    steps: &[u64],
    every: usize,
    file: &Path,
    advice: &str,
) -> Result<(), Error> {
    let row = crate::app::record::row_bytes(file);
    let every = every.max(1) as u64;
    let bytes =
        steps.iter().fold(0u64, |b, &n| b.saturating_add(n.div_ceil(every).saturating_mul(row)));
    if bytes > MAX_TIMESERIES_BYTES {
        return Err(Error::Usage(format!(
            "{what}: {} runs would write about {:.1} GB of time series (limit {} GB in all): \
             {advice}",
            steps.len(),
            bytes as f64 / 1e9,
            MAX_TIMESERIES_BYTES >> 30
        )));
    }
    Ok(())
}

/// The time series' recorder (one row in `--record-every`), written to its path.
type TimeSeriesFile = crate::app::record::Decimate<Box<dyn Recorder>>;

/// The time-series file of a run, decimated: checked (its extension, and a size that would not
/// fill the disk) before any output is written, then created with the output directory. `None`
/// without an output directory or with `--no-timeseries`; with its path.
fn timeseries_file(
    s: &Scenario,
    out: Option<&Path>,
    ts: &TimeSeriesOptions,
    steps: u64,
) -> Result<Option<(TimeSeriesFile, PathBuf)>, Error> {
    ts.check_every()?;
    let ts_path = match (out, ts.off) {
        (Some(dir), false) => Some(ts.path.clone().unwrap_or_else(|| dir.join("timeseries.csv"))),
        _ => None,
    };
    if let Some(p) = &ts_path {
        crate::app::record::check_timeseries_path(p).map_err(Error::Usage)?;
        let rows = steps.div_ceil(ts.every as u64);
        let bytes = rows.saturating_mul(crate::app::record::row_bytes(p));
        if bytes > MAX_TIMESERIES_BYTES {
            return Err(Error::Usage(format!(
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
            .map_err(|e| Error::Output(format!("{}: {e}", dir.display())))?;
    }
    match ts_path {
        Some(p) => Ok(Some((
            crate::app::record::Decimate::new(
                ts.every,
                crate::app::record::create_timeseries(&p).map_err(Error::Output)?,
            ),
            p,
        ))),
        None => Ok(None),
    }
}

/// A scenario's `[plant]` departures on a model that simulates them: the vehicle's own
/// parameters on the reference model only, and none on the bevy model (whose suspension step
/// runs inside the plugin).
fn check_plant(s: &Scenario, model: &str) -> Result<(), Error> {
    if s.drive.is_some() && model != "bevy" {
        return Err(Error::Usage(format!(
            "{}: `[drive]`: only the bevy model steers and holds a speed (use --model bevy)",
            s.source
        )));
    }
    let d = &s.plant;
    if model == "bevy" && *d != crate::input::scenario::PlantDeparture::default() {
        return Err(Error::Usage(format!(
            "{}: `[plant]`: the bevy model does not simulate a departed plant (use --model \
             reference or rapier)",
            s.source
        )));
    }
    if model != "reference" && d.changes_the_vehicle() {
        return Err(Error::Usage(format!(
            "{}: `plant.body_mass_scale`, `plant.tyre_rate_scale`: only the reference model \
             simulates them (--model reference)",
            s.source
        )));
    }
    Ok(())
}

/// A vehicle model built for a scenario with its controller, ready to run.
enum Built {
    Reference(Box<ReferenceModel>, Box<dyn Controller>),
    Rapier(Box<crate::model::rapier_model::RapierHonker>, Box<dyn Controller>),
    /// The bevy App with the vehicle on its ground, its controller inside it (the plugin runs
    /// it).
    Bevy(Box<crate::model::bevy_model::BevyHonker>),
}

/// The scenario's vehicle on `model`, with its road and ground, and `ctrl`.
fn build(
    s: &Scenario,
    model: &str,
    params: &VehicleParams,
    ctrl: Box<dyn Controller>,
    exact_steps: Option<Arc<ExactSteps>>,
) -> Result<Built, Error> {
    Ok(match model {
        "reference" => {
            let road = crate::model::road_for(s, params)?;
            let mut plant = ReferenceModel::new(*params, road, [s.seat_x_m, s.seat_y_m])
                .with_integrator(s.reference_integrator);
            if let Some(table) = exact_steps {
                plant = plant.with_exact_steps(table);
            }
            Built::Reference(Box::new(plant), ctrl)
        }
        "rapier" => {
            let urdf = crate::input::urdf::HonkerUrdf::for_scenario(s.urdf.as_ref())?;
            let (road, hf) = crate::model::road_and_ground(s, params, true)?;
            let plant = crate::model::rapier_model::RapierHonker::new(
                &urdf,
                road,
                s.dt_s,
                [s.seat_x_m, s.seat_y_m],
                crate::model::rapier_model::RapierOptions {
                    solver_iterations: s.rapier_solver_iterations,
                    ..Default::default()
                },
                hf.as_ref(),
            );
            Built::Rapier(Box::new(plant), ctrl)
        }
        "bevy" => {
            let plant = crate::model::bevy_model::BevyHonker::new(s, ctrl, false)?;
            Built::Bevy(Box::new(plant))
        }
        other => {
            return Err(Error::Usage(format!(
                "--model: unknown model `{other}` (known: {})",
                MODELS.join(", ")
            )))
        }
    })
}

/// One run of the built model, rows to `rec`.
fn simulate(
    s: &Scenario,
    plant: Built,
    params: &VehicleParams,
    rec: Option<&mut dyn Recorder>,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary, Error> {
    match plant {
        Built::Reference(mut plant, mut ctrl) => {
            Ok(sim::run(plant.as_mut(), params, s, ctrl.as_mut(), "reference", rec, progress)?.0)
        }
        Built::Rapier(mut plant, mut ctrl) => {
            Ok(sim::run(plant.as_mut(), params, s, ctrl.as_mut(), "rapier", rec, progress)?.0)
        }
        Built::Bevy(m) => crate::model::bevy_model::run(s, *m, rec, progress),
    }
}

/// A run whose metrics are not finite diverged: an error, and no summary.
fn check_finite(
    s: &Scenario,
    controller: &str,
    model: &str,
    summary: &RunSummary,
) -> Result<(), Error> {
    let r = &summary.ride;
    match [
        ("W mean", r.w_mean),
        ("W peak", r.w_peak),
        ("W_hat mean", r.w_hat_mean),
        ("a_w", r.a_w_mps2),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
    {
        Some((name, v)) => Err(Error::Diverged(format!(
            "{}: the run with {controller} on {model} diverged ({name} is {v}): no summary written",
            s.source
        ))),
        None => Ok(()),
    }
}

/// `honker bound`: the best admissible command found for a scenario with the whole road known,
/// printed beside the stock damper's and the starts' figures, written to `out/bound.json` and
/// `out/commands.csv` (which `honker run --controller replay --commands` plays back).
pub fn bound(
    s: &Scenario,
    opts: &crate::app::bound::BoundOptions,
    out: &Path,
) -> Result<(), Error> {
    let params = vehicle_params(s)?;
    params.check().map_err(|e| Error::Usage(format!("vehicle: {e}")))?;
    // bad options, a bad window or damper are refused before any output
    opts.check()?;
    crate::app::bound::Problem::new(s, &params, opts.block_s)?;
    let steps = s.steps();
    let bar = crate::app::progress::Progress::new(
        steps + crate::app::bound::most_steps(s, opts),
        "steps",
        format!("bound {}", s.name),
    );
    let mut told = bar.share();
    let passive = run(s, "passive", "reference", RunOptions::default().progress(&mut told))?;
    let b = crate::app::bound::bound_reporting(s, &params, opts, &bar)?;
    bar.finish();
    let p = passive.ride.w_mean;
    println!("{:<44} {:>9} {:>10}", "", "W mean", "x passive");
    println!("{:<44} {:>9.4} {:>10.3}", "stock dampers (passive)", p, 1.0);
    for st in &b.starts {
        println!(
            "{:<44} {:>9.4} {:>10.3}",
            format!("start: {}", st.start),
            st.w_mean_start,
            st.w_mean_start / p
        );
        println!(
            "{:<44} {:>9.4} {:>10.3}",
            format!("  found from it ({} iterations)", st.iterations),
            st.w_mean,
            st.w_mean / p
        );
    }
    println!(
        "{:<44} {:>9.4} {:>10.3}",
        "active LQ, 0.5 s preview (not a bound)",
        b.active_lq_w_mean,
        b.active_lq_w_mean / p
    );
    println!(
        "bound {:.4} ({:.3} x passive): {}",
        b.optimum_upper_w_mean,
        b.optimum_upper_w_mean / p,
        crate::app::bound::WHAT
    );
    std::fs::create_dir_all(out).map_err(|e| Error::Output(format!("{}: {e}", out.display())))?;
    let mut v = serde_json::to_value(&b).map_err(|e| Error::Output(e.to_string()))?;
    v["passive_w_mean"] = serde_json::json!(p);
    v["commands_file"] = serde_json::json!("commands.csv");
    let json = serde_json::to_string_pretty(&v).map_err(|e| Error::Output(e.to_string()))?;
    let file = out.join("bound.json");
    std::fs::write(&file, json + "\n")
        .map_err(|e| Error::Output(format!("{}: {e}", file.display())))?;
    let file = out.join("commands.csv");
    std::fs::write(&file, b.commands.to_csv())
        .map_err(|e| Error::Output(format!("{}: {e}", file.display())))?;
    println!("wrote {0}/bound.json and {0}/commands.csv", out.display());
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
