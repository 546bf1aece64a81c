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

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::scenario::Scenario;
use crate::sim::RunSummary;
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

fn err(file: &str, key: &str, msg: impl Into<String>) -> Error {
    Error::Other(format!("{file}: `{key}`: {}", msg.into()))
}

use crate::scenario::set_path;

impl Sweep {
    /// Read and check a sweep file (the base scenario and every varied key included).
    pub fn load(path: &Path) -> Result<Self, Error> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Other(format!("{file}: cannot read: {e}")))?;
        let t: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            Error::Other(format!(
                "{file}: {}",
                e.message().split_whitespace().collect::<Vec<_>>().join(" ")
            ))
        })?;
        for k in t.keys() {
            if !["scenario", "controllers", "model", "vary"].contains(&k.as_str()) {
                return Err(err(
                    &file,
                    k,
                    "unknown key (scenario, controllers, model, vary)",
                ));
            }
        }
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let scen = t.get("scenario").and_then(|v| v.as_str()).ok_or_else(|| {
            err(
                &file,
                "scenario",
                "missing (a scenario file relative to this one)",
            )
        })?;
        let base_path = dir.join(scen);
        let base_src = std::fs::read_to_string(&base_path)
            .map_err(|e| err(&file, "scenario", format!("{}: {e}", base_path.display())))?;
        let base_text: toml::Table = base_src
            .parse()
            .map_err(|e: toml::de::Error| err(&file, "scenario", e.message().to_string()))?;
        let controllers: Vec<String> = match t.get("controllers") {
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| err(&file, "controllers", "expected names"))
                })
                .collect::<Result<_, _>>()?,
            _ => {
                return Err(err(
                    &file,
                    "controllers",
                    "needs a non-empty list of controller names",
                ))
            }
        };
        let model = t
            .get("model")
            .and_then(|v| v.as_str())
            .unwrap_or("reference")
            .to_string();
        if !crate::jobs::MODELS.contains(&model.as_str()) {
            return Err(err(&file, "model", format!("unknown model `{model}`")));
        }
        let mut vary = Vec::new();
        if let Some(v) = t.get("vary") {
            let vt = v
                .as_table()
                .ok_or_else(|| err(&file, "vary", "expected a table"))?;
            for (k, spec) in vt {
                let key = format!("vary.{k}");
                let values: Vec<toml::Value> = match spec {
                    toml::Value::Array(a) => {
                        if a.is_empty() {
                            return Err(err(&file, &key, "empty list of values"));
                        }
                        a.clone()
                    }
                    toml::Value::Table(r) => {
                        let num = |n: &str| -> Result<f64, Error> {
                            r.get(n)
                                .and_then(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                                .ok_or_else(|| err(&file, &format!("{key}.{n}"), "missing number"))
                        };
                        for rk in r.keys() {
                            if !["from", "to", "step"].contains(&rk.as_str()) {
                                return Err(err(
                                    &file,
                                    &format!("{key}.{rk}"),
                                    "unknown (from, to, step)",
                                ));
                            }
                        }
                        let (from, to, step) = (num("from")?, num("to")?, num("step")?);
                        if !(step.is_finite() && step > 0.0) {
                            return Err(err(
                                &file,
                                &format!("{key}.step"),
                                format!("must be > 0, found {step}"),
                            ));
                        }
                        if to.is_nan() || from.is_nan() || to < from {
                            return Err(err(
                                &file,
                                &key,
                                format!("empty range: to = {to} is below from = {from}"),
                            ));
                        }
                        let n = ((to - from) / step + 1e-9).floor() as usize + 1;
                        (0..n)
                            .map(|i| toml::Value::Float(from + step * i as f64))
                            .collect()
                    }
                    _ => return Err(err(&file, &key, "expected a list or { from, to, step }")),
                };
                vary.push((k.clone(), values));
            }
        }
        let s = Sweep {
            file: file.clone(),
            base_text,
            base_dir: base_path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            base_file: base_path.display().to_string(),
            controllers,
            model,
            vary,
        };
        // Check every varied key and value, and every controller, before anything runs.
        for (k, values) in &s.vary {
            for v in values {
                let mut t = s.base_text.clone();
                set_path(&mut t, k, v.clone()).map_err(|m| err(&file, &format!("vary.{k}"), m))?;
                let text = toml::to_string(&t).map_err(|e| Error::Other(e.to_string()))?;
                Scenario::parse(&s.base_file, &text, &s.base_dir).map_err(|e| {
                    err(
                        &file,
                        &format!("vary.{k}"),
                        format!("value {v} does not make a valid scenario: {e}"),
                    )
                })?;
            }
        }
        let probe = Scenario::parse(
            &s.base_file,
            &toml::to_string(&s.base_text).unwrap_or_default(),
            &s.base_dir,
        )?;
        for c in &s.controllers {
            crate::jobs::make_controller(c, &probe, &crate::jobs::vehicle_params(&probe)?)
                .map_err(|e| err(&file, "controllers", e.to_string()))?;
        }
        Ok(s)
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
                out.push(RunSpec {
                    index: out.len(),
                    values: c.clone(),
                    controller: ctrl.clone(),
                });
            }
        }
        out
    }

    /// The scenario of one run.
    pub fn scenario(&self, r: &RunSpec) -> Result<Scenario, Error> {
        let mut t = self.base_text.clone();
        for ((k, _), v) in self.vary.iter().zip(&r.values) {
            set_path(&mut t, k, v.clone()).map_err(|m| err(&self.file, k, m))?;
        }
        let text = toml::to_string(&t).map_err(|e| Error::Other(e.to_string()))?;
        Ok(Scenario::parse(&self.base_file, &text, &self.base_dir)?)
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

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        other => other.to_string(),
    }
}

fn row(spec: &RunSpec, s: &RunSummary) -> Vec<String> {
    let f = |x: f64| format!("{x:.9e}");
    let mut r = vec![spec.index.to_string()];
    r.extend(spec.values.iter().map(value_text));
    r.push(spec.controller.clone());
    r.extend([
        f(s.ride.w_mean),
        f(s.ride.w_peak),
        f(s.ride.w_hat_mean),
        f(s.ride.w_hat_peak),
    ]);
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
    std::fs::create_dir_all(out)?;
    let all = sweep.runs();
    let mine: Vec<RunSpec> = match shard {
        Some((i, n)) => all.into_iter().filter(|r| r.index % n == i - 1).collect(),
        None => all,
    };
    if timeseries {
        std::fs::create_dir_all(out.join("runs"))?;
    }
    let bar = indicatif::ProgressBar::new(mine.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results: Vec<Result<(RunSpec, RunSummary), Error>> = mine
        .par_iter()
        .map(|spec| {
            let s = sweep.scenario(spec)?;
            let dir = out.join("runs").join(format!("{:05}", spec.index));
            let summary = crate::jobs::run(
                &s,
                &spec.controller,
                &sweep.model,
                if timeseries { Some(&dir) } else { None },
                None,
            )?;
            bar.inc(1);
            Ok((spec.clone(), summary))
        })
        .collect();
    bar.finish_and_clear();
    let mut w =
        csv::Writer::from_path(out.join("runs.csv")).map_err(|e| Error::Other(e.to_string()))?;
    let mut timing =
        csv::Writer::from_path(out.join("timing.csv")).map_err(|e| Error::Other(e.to_string()))?;
    w.write_record(sweep.header())
        .map_err(|e| Error::Other(e.to_string()))?;
    timing
        .write_record(["run", "wall_s", "real_time_factor"])
        .map_err(|e| Error::Other(e.to_string()))?;
    let mut ok = Vec::new();
    for r in results {
        let (spec, s) = r?;
        w.write_record(row(&spec, &s))
            .map_err(|e| Error::Other(e.to_string()))?;
        timing
            .write_record([
                spec.index.to_string(),
                format!("{:.6}", s.wall_s),
                format!("{:.1}", s.real_time_factor),
            ])
            .map_err(|e| Error::Other(e.to_string()))?;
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
        let x = spec.values[0]
            .as_float()
            .or(spec.values[0].as_integer().map(|i| i as f64));
        let Some(x) = x else { continue };
        let label = curve_label(sweep, spec);
        curves.entry(label).or_default().push((x, s.ride.w_mean));
    }
    // the comfort trade-off: a_w against mean W along the same curves
    let mut tradeoff: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (spec, s) in runs {
        let label = curve_label(sweep, spec);
        tradeoff
            .entry(label)
            .or_default()
            .push((s.ride.w_mean, s.ride.a_w_mps2));
    }
    let charts = [
        (
            &curves,
            "sweep_w",
            format!("mean W against {key}"),
            key.as_str(),
            "mean W [-]",
        ),
        (
            &tradeoff,
            "sweep_aw_w",
            format!("comfort against road holding, along {key}"),
            "mean W [-]",
            "a_w [m/s²]",
        ),
    ];
    for (data, stem, title, x_label, y_label) in charts {
        let series: Vec<crate::plots::Series> = data
            .iter()
            .map(|(l, p)| crate::plots::Series {
                label: l.clone(),
                points: p,
            })
            .collect();
        crate::plots::line_chart(&out.join(stem), &title, x_label, y_label, &series, false)
            .map_err(Error::Other)?;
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
            .map_err(|e| Error::Other(format!("{}: {e}", f.display())))?;
        let h = r
            .headers()
            .map_err(|e| Error::Other(format!("{}: {e}", f.display())))?
            .clone();
        match &header {
            None => header = Some(h),
            Some(h0) if *h0 != h => {
                return Err(Error::Other(format!(
                    "{}: header differs from the first shard's",
                    f.display()
                )))
            }
            _ => {}
        }
        for rec in r.records() {
            let rec = rec.map_err(|e| Error::Other(format!("{}: {e}", f.display())))?;
            let idx: usize = rec
                .get(0)
                .unwrap_or("")
                .parse()
                .map_err(|_| Error::Other(format!("{}: bad `run` index", f.display())))?;
            rows.push((idx, rec));
        }
    }
    rows.sort_by_key(|(i, _)| *i);
    for (k, (i, _)) in rows.iter().enumerate() {
        if *i != k {
            return Err(Error::Other(format!(
                "merge: run {k} is {} (missing or duplicated shard)",
                if *i > k { "missing" } else { "duplicated" }
            )));
        }
    }
    std::fs::create_dir_all(out)?;
    let mut w =
        csv::Writer::from_path(out.join("runs.csv")).map_err(|e| Error::Other(e.to_string()))?;
    if let Some(h) = header {
        w.write_record(&h)
            .map_err(|e| Error::Other(e.to_string()))?;
    }
    for (_, r) in &rows {
        w.write_record(r).map_err(|e| Error::Other(e.to_string()))?;
    }
    w.flush()?;
    Ok(rows.len())
}
