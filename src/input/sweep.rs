//! Parameter sweeps: a base scenario, controllers and values to vary, as a cartesian product, run
//! in parallel; sharded across machines and merged back.
//!
//! ```toml
//! scenario = "paper.toml"              # relative to this file
//! controllers = ["passive", "wheel-load"]
//! model = "reference"
//! [vary]
//! "excitation.frequency_hz" = { from = 0.5, to = 10.0, step = 0.5 }
//! "excitation.amplitude_m" = [0.01, 0.02, 0.05]
//! ```
//!
//! `runs.csv` has one row per run: its index, the varied values, the controller and every field
//! of `summary.json` but the wall-clock ones (`wall_s`, `real_time_factor`), which go to
//! `timing.csv`: so the same file gives the same `runs.csv`, byte for byte, whatever the thread
//! count or the sharding.

use fieldcheck::check::num;
use std::path::{Path, PathBuf};

use fieldcheck::{FieldError, Fields};
use rayon::prelude::*;
use serde::Deserialize;

use crate::input::scenario::Scenario;
use crate::model::sim::RunSummary;
use crate::Error;

/// A checked sweep.
pub struct Sweep {
    /// The sweep file.
    pub file: String,
    base_text: toml::Table,
    base_dir: PathBuf,
    base_file: String,
    /// Controllers.
    pub controllers: Vec<String>,
    /// Model.
    pub model: String,
    /// Varied keys and their values, in file order.
    pub vary: Vec<(String, Vec<toml::Value>)>,
}

/// One run of a sweep.
#[derive(Clone, Debug)]
pub struct RunSpec {
    /// Index in the full product.
    pub index: usize,
    /// Varied values, in the order of `Sweep::vary`.
    pub values: Vec<toml::Value>,
    /// Controller.
    pub controller: String,
}

use crate::input::scenario::set_path;

/// The most runs a sweep may have (the product of its values times its controllers): each is
/// checked before the first runs, and a million runs of the paper case are some three hours.
pub const MAX_RUNS: usize = 1_000_000;

/// A sweep file as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    /// The base scenario, relative to the sweep file.
    scenario: String,
    /// Controllers to run on every case.
    controllers: Vec<String>,
    /// The model (default `reference`).
    model: Option<String>,
    /// Varied keys: a list of values, or `{ from, to, step }`.
    #[serde(default)]
    vary: toml::Table,
}

/// `{ from, to, step }` of a varied key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeToml {
    from: f64,
    to: f64,
    step: f64,
}

impl RangeToml {
    /// `from, from + step, ...` up to `to`: a positive step, a range that is not empty and has
    /// at most [`MAX_RUNS`] values.
    fn values(&self, f: &Fields, key: &str) -> Result<Vec<toml::Value>, FieldError> {
        let (from, to) = (f.finite(key, self.from)?, f.finite(key, self.to)?);
        let step = f.positive(&format!("{key}.step"), self.step)?;
        if to < from {
            return Err(
                f.err(key, format!("empty range: to = {} is below from = {}", num(to), num(from)))
            );
        }
        let n = ((to - from) / step + 1e-9).floor() + 1.0;
        if n > MAX_RUNS as f64 {
            return Err(f.err(key, format!("{n:.3e} values, above the limit of {MAX_RUNS} runs")));
        }
        Ok((0..n as usize).map(|i| toml::Value::Float(from + step * i as f64)).collect())
    }
}

impl Sweep {
    /// Read and check a sweep file: the base scenario, every varied key and value, every
    /// controller, and every run's scenario, before anything runs.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let file = path.display().to_string();
        let text = fieldcheck::read_text(path)?;
        let raw: SweepToml = fieldcheck::from_toml(&file, &text)?;
        let f = Fields::new(&file);
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&raw.scenario);
        let base_src = std::fs::read_to_string(&base_path)
            .map_err(|e| f.err("scenario", format!("{}: {e}", base_path.display())))?;
        let base_text: toml::Table =
            fieldcheck::from_toml(&base_path.display().to_string(), &base_src)?;
        if raw.controllers.is_empty() {
            return Err(f.err("controllers", "needs a non-empty list of controller names").into());
        }
        let model = raw.model.unwrap_or_else(|| "reference".into());
        f.one_of("model", "model", &model, &crate::app::jobs::MODELS)?;
        let mut vary = Vec::new();
        let mut runs = raw.controllers.len();
        for (k, spec) in &raw.vary {
            let key = format!("vary.{k}");
            let values = match spec {
                toml::Value::Array(a) if a.is_empty() => {
                    return Err(f.err(&key, "empty list of values").into())
                }
                toml::Value::Array(a) => a.clone(),
                toml::Value::Table(_) => RangeToml::deserialize(spec.clone())
                    .map_err(|e| f.err(&key, e.message()))?
                    .values(&f, &key)?,
                _ => return Err(f.err(&key, "expected a list or { from, to, step }").into()),
            };
            runs = runs.saturating_mul(values.len());
            if runs > MAX_RUNS {
                return Err(f
                    .err(&key, format!("the sweep would have more than {MAX_RUNS} runs"))
                    .into());
            }
            vary.push((k.clone(), values));
        }
        let s = Sweep {
            file: file.clone(),
            base_text,
            base_dir: base_path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            base_file: base_path.display().to_string(),
            controllers: raw.controllers,
            model,
            vary,
        };
        s.check_every_run()?;
        Ok(s)
    }

    /// Every varied value alone and every run's scenario, and every controller on the base case.
    /// A value that is invalid in every run it is part of (it gives the same error alone, on the
    /// base case, as in the run) is named by its key; a run whose values are valid alone but not
    /// together is named by its values. Values that are invalid alone may be valid together (a
    /// short `duration_s` with a short `settle_s`): only the runs decide.
    fn check_every_run(&self) -> Result<(), Error> {
        let file = &self.file;
        let mut alone: Vec<Vec<Option<String>>> = Vec::with_capacity(self.vary.len());
        for (k, values) in &self.vary {
            let mut errors = Vec::with_capacity(values.len());
            for v in values {
                let mut t = self.base_text.clone();
                set_path(&mut t, k, v.clone())
                    .map_err(|m| Error::field(file, &format!("vary.{k}"), m))?;
                errors.push(
                    Scenario::parse_edited(&self.base_file, &t, &self.base_dir)
                        .err()
                        .map(|e| e.to_string()),
                );
            }
            alone.push(errors);
        }
        let value_error = |key: usize, value: &toml::Value, e: &str| {
            Error::field(
                file,
                &format!("vary.{}", self.vary[key].0),
                format!("value {} does not make a valid scenario: {e}", value_text(value)),
            )
        };
        if self.vary.len() == 1 {
            if let Some((j, e)) =
                alone[0].iter().enumerate().find_map(|(j, e)| e.as_ref().map(|e| (j, e)))
            {
                return Err(value_error(0, &self.vary[0].1[j], e));
            }
        } else {
            for r in self.runs().iter().filter(|r| r.controller == self.controllers[0]) {
                let Err(e) = self.scenario(r) else { continue };
                let e = e.to_string();
                // The run's value index for each key: the product's digits, first key slowest.
                let mut rest = r.index / self.controllers.len();
                let mut at = vec![0; self.vary.len()];
                for (key, (_, values)) in self.vary.iter().enumerate().rev() {
                    at[key] = rest % values.len();
                    rest /= values.len();
                }
                for (key, &j) in at.iter().enumerate() {
                    if alone[key][j].as_deref() == Some(e.as_str()) {
                        return Err(value_error(key, &r.values[key], &e));
                    }
                }
                return Err(Error::field(
                    file,
                    "vary",
                    format!("run {} ({}) is not a valid scenario: {e}", r.index, self.label(r)),
                ));
            }
        }
        let probe = Scenario::parse_edited(&self.base_file, &self.base_text, &self.base_dir)?;
        let params = crate::app::jobs::vehicle_params(&probe)?;
        for c in &self.controllers {
            crate::app::jobs::make_controller(c, &probe, &params)
                .map_err(|e| Error::field(file, "controllers", e.to_string()))?;
        }
        Ok(())
    }

    /// A run's varied values as `key = value, ...`.
    pub fn label(&self, r: &RunSpec) -> String {
        self.vary
            .iter()
            .zip(&r.values)
            .map(|((k, _), v)| format!("{k} = {}", value_text(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Every run, in a fixed order: the varied keys' product (first key slowest), then controllers.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut combos: Vec<Vec<toml::Value>> = vec![vec![]];
        for (_, values) in &self.vary {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut n = c.clone();
                        n.push(v.clone());
                        n
                    })
                })
                .collect();
        }
        let mut out = Vec::new();
        for c in combos {
            for ctrl in &self.controllers {
                out.push(RunSpec { index: out.len(), values: c.clone(), controller: ctrl.clone() });
            }
        }
        out
    }

    /// The scenario of one run.
    pub fn scenario(&self, r: &RunSpec) -> Result<Scenario, Error> {
        let mut t = self.base_text.clone();
        for ((k, _), v) in self.vary.iter().zip(&r.values) {
            set_path(&mut t, k, v.clone()).map_err(|m| Error::field(&self.file, k, m))?;
        }
        Ok(Scenario::parse_edited(&self.base_file, &t, &self.base_dir)?)
    }

    /// The CSV header of runs.csv.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string()];
        h.extend(self.vary.iter().map(|(k, _)| k.clone()));
        h.push("controller".into());
        h.extend(SUMMARY_COLUMNS.iter().map(|s| s.to_string()));
        h
    }
}

/// Columns of a run's summary in runs.csv.
pub const SUMMARY_COLUMNS: [&str; 28] = [
    "w_mean",
    "w_peak",
    "w_hat_mean",
    "w_hat_peak",
    "dlc_fl",
    "dlc_fr",
    "dlc_rl",
    "dlc_rr",
    "a_w_mps2",
    "travel_rms_fl_m",
    "travel_rms_fr_m",
    "travel_rms_rl_m",
    "travel_rms_rr_m",
    "travel_peak_fl_m",
    "travel_peak_fr_m",
    "travel_peak_rl_m",
    "travel_peak_rr_m",
    "lift_off_fl_s",
    "lift_off_fr_s",
    "lift_off_rl_s",
    "lift_off_rr_s",
    "faults",
    "sim_s",
    "steps",
    "scenario",
    "model",
    "dampers",
    "version",
];

/// A varied value as labels and messages show it (a string without its quotes, a number in
/// [`num`]'s form).
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => num(*f).to_string(),
        toml::Value::Array(a) => {
            format!("[{}]", a.iter().map(value_text).collect::<Vec<_>>().join(", "))
        }
        toml::Value::Table(t) => format!(
            "{{ {} }}",
            t.iter()
                .map(|(k, v)| format!("{k} = {}", value_text(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        other => other.to_string(),
    }
}

fn row(spec: &RunSpec, s: &RunSummary) -> Vec<String> {
    let f = |x: f64| format!("{x:.9e}");
    let mut r = vec![spec.index.to_string()];
    r.extend(spec.values.iter().map(value_text));
    r.push(spec.controller.clone());
    r.extend([f(s.ride.w_mean), f(s.ride.w_peak), f(s.ride.w_hat_mean), f(s.ride.w_hat_peak)]);
    r.extend(s.ride.dlc.iter().map(|x| f(*x)));
    r.push(f(s.ride.a_w_mps2));
    r.extend(s.ride.travel_rms_m.iter().map(|x| f(*x)));
    r.extend(s.ride.travel_peak_m.iter().map(|x| f(*x)));
    r.extend(s.ride.lift_off_s.iter().map(|x| f(*x)));
    r.push(s.faults.to_string());
    r.push(f(s.sim_s));
    r.push(s.steps.to_string());
    r.push(s.scenario.clone());
    r.push(s.model.clone());
    r.push(s.dampers.join("/"));
    r.push(s.version.clone());
    r
}

/// Run a sweep (or shard `(i, n)` of it, 1-based) into `out`: runs.csv, timing.csv, the plot.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    shard: Option<(usize, usize)>,
    timeseries: bool,
) -> Result<usize, Error> {
    let all = sweep.runs();
    let mine: Vec<RunSpec> = match shard {
        Some((i, n)) => all.into_iter().filter(|r| r.index % n == i - 1).collect(),
        None => all,
    };
    if timeseries {
        let steps = mine
            .iter()
            .map(|spec| {
                let s = sweep.scenario(spec)?;
                Ok(s.steps())
            })
            .collect::<Result<Vec<u64>, Error>>()?;
        crate::app::jobs::check_total_timeseries(
            &format!("{}: --timeseries", sweep.file),
            &steps,
            1,
            std::path::Path::new("timeseries.csv"),
            "leave --timeseries off, shorten `duration_s` or sweep fewer runs",
        )?;
    }
    std::fs::create_dir_all(out)?;
    if timeseries {
        std::fs::create_dir_all(out.join("runs"))?;
    }
    let bar = crate::app::progress::Progress::new(mine.len() as u64, "runs", "sweep");
    let exact_steps = crate::model::reference::ExactSteps::shared();
    let results: Vec<Result<(RunSpec, RunSummary), Error>> = mine
        .par_iter()
        // One run a job: the runs' costs differ (a sweep's high frequencies make the wheels
        // hop), and halves split by index left one core idle for the last 5-10 % of the sweep.
        .with_max_len(1)
        .map(|spec| {
            let s = sweep.scenario(spec)?;
            let dir = out.join("runs").join(format!("{:05}", spec.index));
            let opts = crate::app::jobs::RunOptions {
                out: timeseries.then_some(dir.as_path()),
                exact_steps: Some(exact_steps.clone()),
                ..Default::default()
            };
            let summary = crate::app::jobs::run(&s, &spec.controller, &sweep.model, opts)?;
            bar.inc(1);
            Ok((spec.clone(), summary))
        })
        .collect();
    bar.finish();
    let mut w =
        csv::Writer::from_path(out.join("runs.csv")).map_err(|e| Error::Output(e.to_string()))?;
    let mut timing =
        csv::Writer::from_path(out.join("timing.csv")).map_err(|e| Error::Output(e.to_string()))?;
    w.write_record(sweep.header()).map_err(|e| Error::Output(e.to_string()))?;
    timing
        .write_record(["run", "wall_s", "real_time_factor"])
        .map_err(|e| Error::Output(e.to_string()))?;
    let mut ok = Vec::new();
    for r in results {
        let (spec, s) = r?;
        w.write_record(row(&spec, &s)).map_err(|e| Error::Output(e.to_string()))?;
        timing
            .write_record([
                spec.index.to_string(),
                format!("{:.6}", s.wall_s),
                format!("{:.1}", s.real_time_factor),
            ])
            .map_err(|e| Error::Output(e.to_string()))?;
        ok.push((spec, s));
    }
    w.flush()?;
    timing.flush()?;
    if shard.is_none() && !sweep.vary.is_empty() {
        plot(sweep, &ok, out)?;
    }
    Ok(ok.len())
}

/// A curve of the sweep's figures: the controller and the values of every varied key but the first.
fn curve_label(sweep: &Sweep, spec: &RunSpec) -> String {
    let others: Vec<String> = sweep.vary[1..]
        .iter()
        .zip(&spec.values[1..])
        .map(|((k, _), v)| format!("{k}={}", value_text(v)))
        .collect();
    if others.is_empty() {
        spec.controller.clone()
    } else {
        format!("{}, {}", spec.controller, others.join(", "))
    }
}

fn plot(sweep: &Sweep, runs: &[(RunSpec, RunSummary)], out: &Path) -> Result<(), Error> {
    use std::collections::BTreeMap;
    let key = &sweep.vary[0].0;
    let mut curves: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (spec, s) in runs {
        let x = spec.values[0].as_float().or(spec.values[0].as_integer().map(|i| i as f64));
        let Some(x) = x else { continue };
        let label = curve_label(sweep, spec);
        curves.entry(label).or_default().push((x, s.ride.w_mean));
    }
    // the comfort trade-off: a_w against mean W along the same curves
    let mut tradeoff: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (spec, s) in runs {
        let label = curve_label(sweep, spec);
        tradeoff.entry(label).or_default().push((s.ride.w_mean, s.ride.a_w_mps2));
    }
    let charts = [
        (&curves, "sweep_w", format!("mean W against {key}"), key.as_str(), "mean W [-]"),
        (
            &tradeoff,
            "sweep_aw_w",
            format!("comfort against road holding, along {key}"),
            "mean W [-]",
            "a_w [m/s²]",
        ),
    ];
    for (data, stem, title, x_label, y_label) in charts {
        let series: Vec<crate::app::plots::Series> = data
            .iter()
            .map(|(l, p)| crate::app::plots::Series { label: l.clone(), points: p })
            .collect();
        crate::app::plots::line_chart(&out.join(stem), &title, x_label, y_label, &series, false)
            .map_err(Error::Output)?;
    }
    Ok(())
}

/// Join shard outputs into one runs.csv equal to the unsharded one.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, Error> {
    let mut header: Option<csv::StringRecord> = None;
    let mut rows: Vec<(usize, csv::StringRecord)> = Vec::new();
    for d in dirs {
        let f = d.join("runs.csv");
        let mut r = csv::Reader::from_path(&f)
            .map_err(|e| Error::Usage(format!("{}: {e}", f.display())))?;
        let h = r.headers().map_err(|e| Error::Usage(format!("{}: {e}", f.display())))?.clone();
        match &header {
            None => header = Some(h),
            Some(h0) if *h0 != h => {
                return Err(Error::Usage(format!(
                    "{}: header differs from the first shard's",
                    f.display()
                )))
            }
            _ => {}
        }
        for rec in r.records() {
            let rec = rec.map_err(|e| Error::Usage(format!("{}: {e}", f.display())))?;
            let idx: usize = rec
                .get(0)
                .unwrap_or("")
                .parse()
                .map_err(|_| Error::Usage(format!("{}: bad `run` index", f.display())))?;
            rows.push((idx, rec));
        }
    }
    rows.sort_by_key(|(i, _)| *i);
    for (k, (i, _)) in rows.iter().enumerate() {
        if *i != k {
            return Err(Error::Usage(format!(
                "merge: run {k} is {} (missing or duplicated shard)",
                if *i > k { "missing" } else { "duplicated" }
            )));
        }
    }
    std::fs::create_dir_all(out)?;
    let mut w =
        csv::Writer::from_path(out.join("runs.csv")).map_err(|e| Error::Output(e.to_string()))?;
    if let Some(h) = header {
        w.write_record(&h).map_err(|e| Error::Output(e.to_string()))?;
    }
    for (_, r) in &rows {
        w.write_record(r).map_err(|e| Error::Output(e.to_string()))?;
    }
    w.flush()?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::value_text;

    /// A varied value is printed with its numbers in their short form, inside lists and tables
    /// too (a table in a list is a value a run would set, and an error names it).
    #[test]
    fn values_print_their_numbers_short() {
        let v: toml::Value =
            toml::from_str::<toml::Table>("v = [0.01, { from = 5, to = 1e-300, step = 0.5 }]")
                .unwrap()["v"]
                .clone();
        assert_eq!(value_text(&v), "[0.01, { from = 5, to = 1e-300, step = 0.5 }]");
    }
}
