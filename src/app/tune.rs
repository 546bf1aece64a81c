//! `honker tune`: tune a controller's gains or weights on a training set of scenarios.
//!
//! A tune file (TOML, paths relative to it):
//!
//! ```toml
//! controller = "clipped-lq"
//! model = "reference"                      # optional
//! train = ["train-d-25kmh.toml", "train-e-10kmh.toml"]
//! validate = ["../scenarios/offroad-1-paper-sim.toml"]
//! max_evaluations = 30                     # optional, default 30
//! [parameters]                             # keys of a scenario's [controller] table
//! lq_force_weight = { min = 1e-4, max = 3.0, start = 0.1 }
//! ```
//!
//! Every parameter is positive and searched on a log scale by Nelder-Mead (the `argmin` crate),
//! clamped to its range. The objective of a parameter set is the mean over the training scenarios
//! of the controller's mean W as a fraction of the stock passive damper's on the same scenario
//! (so that every road weighs alike), plus, with `--objective w+aw=L`, `L` times the same mean of
//! ISO 2631 a_w as a fraction of passive's. The training scenarios of one evaluation run in
//! parallel (rayon). The result is written to `OUT/tuned.toml` as a `[controller]` table that a
//! scenario takes with `[controller] include = "OUT/tuned.toml"`; the validation scenarios are run
//! with the defaults and with the tuned values and both figures printed and written to
//! `OUT/tune.json`; `OUT/evaluations.csv` has every evaluation.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::Deserialize;

use crate::input::scenario::Scenario;
use crate::Error;
use fieldcheck::check::num;

/// One tuned parameter's range.
#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Smallest value (> 0).
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Where the search starts.
    pub start: f64,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct TuneToml {
    controller: String,
    model: Option<String>,
    train: Vec<String>,
    validate: Vec<String>,
    max_evaluations: Option<u64>,
    parameters: toml::Table,
}

/// A checked tune file.
#[derive(Debug, Clone)]
pub struct Tune {
    /// The file.
    pub file: String,
    /// The controller tuned.
    pub controller: String,
    /// The model runs use.
    pub model: String,
    /// Training scenario files.
    pub train: Vec<PathBuf>,
    /// Validation scenario files.
    pub validate: Vec<PathBuf>,
    /// Budget of objective evaluations.
    pub max_evaluations: u64,
    /// The exact steps its runs share.
    pub exact_steps: std::sync::Arc<crate::model::reference::ExactSteps>,
    /// The parameters, by `[controller]` key, in file order.
    pub parameters: Vec<(String, Range)>,
}

/// What the objective weighs: mean W alone, or with a_w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objective {
    /// Weight of a_w (as a fraction of passive's) beside mean W (the same).
    pub comfort: f64,
}

impl Objective {
    /// `w` or `w+aw=L`.
    pub fn parse(s: &str) -> Result<Self, Error> {
        let bad =
            || Error::Usage(format!("--objective: `{s}` (expected `w`, or `w+aw=L` with L >= 0)"));
        if s == "w" {
            return Ok(Self { comfort: 0.0 });
        }
        let l: f64 = s.strip_prefix("w+aw=").ok_or_else(bad)?.parse().map_err(|_| bad())?;
        if !(l.is_finite() && l >= 0.0) {
            return Err(bad());
        }
        Ok(Self { comfort: l })
    }
}

impl Tune {
    /// Read and check a tune file (every scenario loaded, the controller built once).
    pub fn load(path: &Path) -> Result<Self, Error> {
        let file = path.display().to_string();
        let text = fieldcheck::read_text(path)?;
        let raw: TuneToml = fieldcheck::from_toml(&file, &text)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if raw.train.is_empty() {
            return Err(Error::field(&file, "train", "needs at least one scenario"));
        }
        let mut parameters = Vec::new();
        for (k, v) in &raw.parameters {
            let r: Range = v.clone().try_into().map_err(|e: toml::de::Error| {
                Error::field(&file, &format!("parameters.{k}"), e.message())
            })?;
            let ok = r.min.is_finite()
                && r.max.is_finite()
                && r.min > 0.0
                && r.max >= r.min
                && (r.min..=r.max).contains(&r.start);
            if !ok {
                return Err(Error::field(
                    &file,
                    &format!("parameters.{k}"),
                    format!(
                        "needs 0 < min <= start <= max, found min {} start {} max {}",
                        num(r.min),
                        num(r.start),
                        num(r.max)
                    ),
                ));
            }
            parameters.push((k.clone(), r));
        }
        if parameters.is_empty() {
            return Err(Error::field(&file, "parameters", "needs at least one parameter"));
        }
        let max_evaluations = raw.max_evaluations.unwrap_or(30);
        if !(2..=10_000).contains(&max_evaluations) {
            return Err(Error::field(
                &file,
                "max_evaluations",
                format!("must be between 2 and 10000, found {max_evaluations}"),
            ));
        }
        let t = Tune {
            file: file.clone(),
            controller: raw.controller,
            model: raw.model.unwrap_or_else(|| "reference".into()),
            train: raw.train.iter().map(|p| dir.join(p)).collect(),
            validate: raw.validate.iter().map(|p| dir.join(p)).collect(),
            max_evaluations,
            parameters,
            exact_steps: crate::model::reference::ExactSteps::shared(),
        };
        // every scenario, with every parameter at its start, must load and build the controller
        let start: Vec<f64> = t.parameters.iter().map(|(_, r)| r.start).collect();
        // and each parameter's range must be the key's own at both ends (the search clamps to
        // the range, so a range inside the key's is one the search cannot leave)
        for (i, (k, r)) in t.parameters.iter().enumerate() {
            for (end, v) in [("min", r.min), ("max", r.max)] {
                let mut at = start.clone();
                at[i] = v;
                if let Some(p) = t.train.first() {
                    t.scenario(p, Some(&at)).map_err(|e| {
                        Error::field(&file, &format!("parameters.{k}.{end}"), e.to_string())
                    })?;
                }
            }
        }
        for (set, key) in [(&t.train, "train"), (&t.validate, "validate")] {
            for p in set {
                let s = t
                    .scenario(p, Some(&start))
                    .map_err(|e| Error::field(&file, key, e.to_string()))?;
                let params = crate::app::jobs::vehicle_params(&s)?;
                crate::app::jobs::make_controller(&t.controller, &s, &params)
                    .map_err(|e| Error::field(&file, "controller", e.to_string()))?;
            }
        }
        if !crate::app::jobs::MODELS.contains(&t.model.as_str()) {
            return Err(Error::field(&file, "model", format!("unknown model `{}`", t.model)));
        }
        Ok(t)
    }

    /// A scenario with the parameters set (`None`: as the file has them).
    fn scenario(&self, path: &Path, values: Option<&[f64]>) -> Result<Scenario, Error> {
        let sets: Vec<(String, toml::Value)> = match values {
            None => Vec::new(),
            Some(v) => self
                .parameters
                .iter()
                .zip(v)
                .map(|((k, _), x)| (format!("controller.{k}"), toml::Value::Float(*x)))
                .collect(),
        };
        Ok(Scenario::load_with(path, &sets)?)
    }
}

/// The ratios of one scenario's run to passive's: (mean W, a_w).
fn ratios(tune: &Tune, s: &Scenario, passive: (f64, f64)) -> Result<(f64, f64), Error> {
    let opts = crate::app::jobs::RunOptions::default().exact_steps(&tune.exact_steps);
    let r = crate::app::jobs::run(s, &tune.controller, &tune.model, opts)?;
    Ok((r.ride.w_mean / passive.0, r.ride.a_w_mps2 / passive.1))
}

/// Passive's (mean W, a_w) on each scenario.
fn passive(tune: &Tune, set: &[PathBuf]) -> Result<Vec<(f64, f64)>, Error> {
    set.par_iter()
        .map(|p| {
            let s = tune.scenario(p, None)?;
            let opts = crate::app::jobs::RunOptions::default().exact_steps(&tune.exact_steps);
            let r = crate::app::jobs::run(&s, "passive", &tune.model, opts)?;
            Ok((r.ride.w_mean, r.ride.a_w_mps2))
        })
        .collect()
}

/// Mean ratios over a set for parameter values `v` (`None`: the controller's defaults).
fn evaluate(
    tune: &Tune,
    set: &[PathBuf],
    pass: &[(f64, f64)],
    v: Option<&[f64]>,
) -> Result<(f64, f64), Error> {
    let r: Vec<(f64, f64)> = set
        .par_iter()
        .zip(pass.par_iter())
        .map(|(p, ps)| {
            let s = match v {
                Some(v) => tune.scenario(p, Some(v))?,
                None => Scenario::load(p)?,
            };
            ratios(tune, &s, *ps)
        })
        .collect::<Result<_, Error>>()?;
    let n = r.len().max(1) as f64;
    Ok((r.iter().map(|x| x.0).sum::<f64>() / n, r.iter().map(|x| x.1).sum::<f64>() / n))
}

/// Every evaluation: parameter values, mean W / passive, a_w / passive, objective.
type History = Arc<Mutex<Vec<(Vec<f64>, f64, f64, f64)>>>;

struct Problem<'a> {
    tune: &'a Tune,
    objective: Objective,
    passive: Vec<(f64, f64)>,
    history: History,
    bar: &'a crate::app::progress::Progress,
    /// The first evaluation that failed: the search goes on past it (as the worst point, since
    /// argmin's Nelder-Mead panics on a failed first simplex), the tuning then stops with it.
    failed: Arc<Mutex<Option<String>>>,
}

/// The parameter values of a point of the search (log scale), clamped to their ranges.
fn values(tune: &Tune, x: &[f64]) -> Vec<f64> {
    tune.parameters.iter().zip(x).map(|((_, r), l)| l.exp().clamp(r.min, r.max)).collect()
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, argmin::core::Error> {
        let v = values(self.tune, x);
        let (w, aw) = match evaluate(self.tune, &self.tune.train, &self.passive, Some(&v)) {
            Ok(x) => x,
            Err(e) => {
                if let Ok(mut f) = self.failed.lock() {
                    f.get_or_insert_with(|| e.to_string());
                }
                return Ok(f64::INFINITY);
            }
        };
        let j = w + self.objective.comfort * aw;
        if let Ok(mut h) = self.history.lock() {
            h.push((v, w, aw, j));
        }
        self.bar.inc(1);
        Ok(j)
    }
}

/// What a tuning found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TuneResult {
    /// Tuned values by `[controller]` key.
    pub values: Vec<(String, f64)>,
    /// Training set (mean W / passive, a_w / passive) with the defaults and tuned.
    pub train_default: (f64, f64),
    /// See `train_default`.
    pub train_tuned: (f64, f64),
    /// Validation set, the same.
    pub validate_default: (f64, f64),
    /// See `validate_default`.
    pub validate_tuned: (f64, f64),
    /// The objective's comfort weight.
    pub comfort_weight: f64,
    /// Objective evaluations made.
    pub evaluations: usize,
}

/// Run the tuning, write `tuned.toml`, `tune.json` and `evaluations.csv` to `out`.
pub fn run(tune: &Tune, objective: Objective, out: &Path) -> Result<TuneResult, Error> {
    std::fs::create_dir_all(out).map_err(|e| Error::Output(format!("{}: {e}", out.display())))?;
    let train_passive = passive(tune, &tune.train)?;
    let val_passive = passive(tune, &tune.validate)?;
    let bar = crate::app::progress::Progress::new(tune.max_evaluations, "evaluations", "tune");
    let history = Arc::new(Mutex::new(Vec::new()));
    let failed = Arc::new(Mutex::new(None));
    let problem = Problem {
        tune,
        objective,
        passive: train_passive.clone(),
        history: history.clone(),
        bar: &bar,
        failed: failed.clone(),
    };

    let simplex = first_simplex(tune);
    let x0 = simplex[0].clone();
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-4)
        .map_err(|e| Error::Failed(format!("tune: {e}")))?;
    let iters = tune.max_evaluations.saturating_sub(x0.len() as u64 + 1).max(1) / 2;
    let res = Executor::new(problem, solver)
        .configure(|state| state.max_iters(iters.max(1)))
        .run()
        .map_err(|e| Error::Failed(format!("tune: {e}")))?;
    bar.finish();
    if let Some(e) = failed.lock().ok().and_then(|mut f| f.take()) {
        return Err(Error::Failed(format!("tune: an evaluation failed: {e}")));
    }
    let best = res
        .state()
        .best_param
        .clone()
        .ok_or_else(|| Error::Failed("tune: no evaluation succeeded".into()))?;
    let values = values(tune, &best);
    let train_tuned = evaluate(tune, &tune.train, &train_passive, Some(&values))?;
    let train_default = evaluate(tune, &tune.train, &train_passive, None)?;
    let validate_default = evaluate(tune, &tune.validate, &val_passive, None)?;
    let validate_tuned = evaluate(tune, &tune.validate, &val_passive, Some(&values))?;
    let history = history.lock().map(|h| h.clone()).unwrap_or_default();
    let result = TuneResult {
        values: tune
            .parameters
            .iter()
            .map(|(k, _)| k.clone())
            .zip(values.iter().copied())
            .collect(),
        train_default,
        train_tuned,
        validate_default,
        validate_tuned,
        comfort_weight: objective.comfort,
        evaluations: history.len(),
    };
    write_results(tune, objective, &result, &history, out)?;
    Ok(result)
}

/// The Nelder-Mead simplex in log parameters: the starts, and a step of a factor 3 along each
/// (inwards where the start is at its upper end).
fn first_simplex(tune: &Tune) -> Vec<Vec<f64>> {
    let x0: Vec<f64> = tune.parameters.iter().map(|(_, r)| r.start.ln()).collect();
    let mut simplex = vec![x0.clone()];
    for (i, (_, r)) in tune.parameters.iter().enumerate() {
        let mut x = x0.clone();
        x[i] += if r.start * 3.0 <= r.max { 3f64.ln() } else { -(3f64.ln()) };
        simplex.push(x);
    }
    simplex
}

/// `tuned.toml` (the values, for a scenario's `include`), `tune.json` and `evaluations.csv`.
fn write_results(
    tune: &Tune,
    objective: Objective,
    result: &TuneResult,
    history: &[(Vec<f64>, f64, f64, f64)],
    out: &Path,
) -> Result<(), Error> {
    let (train_default, train_tuned) = (result.train_default, result.train_tuned);
    let (validate_default, validate_tuned) = (result.validate_default, result.validate_tuned);
    let mut toml_out = format!(
        "# `honker tune {}` for {}: objective mean W{} as fractions of passive.\n\
         # training {:.3} -> {:.3}, validation {:.3} -> {:.3} (defaults -> tuned).\n\
         # A scenario takes these with `[controller] include = \"<this file>\"`.\n[controller]\n",
        tune.file,
        tune.controller,
        if objective.comfort > 0.0 {
            format!(" + {} a_w", objective.comfort)
        } else {
            String::new()
        },
        train_default.0,
        train_tuned.0,
        validate_default.0,
        validate_tuned.0
    );
    for (k, v) in &result.values {
        toml_out.push_str(&format!("{k} = {v:.6e}\n"));
    }
    let write = |name: &str, text: String| -> Result<(), Error> {
        let f = out.join(name);
        std::fs::write(&f, text).map_err(|e| Error::Output(format!("{}: {e}", f.display())))
    };
    write("tuned.toml", toml_out)?;
    let json = serde_json::to_string_pretty(result).map_err(|e| Error::Output(e.to_string()))?;
    write("tune.json", json + "\n")?;
    let mut csv = String::from("evaluation");
    for (k, _) in &tune.parameters {
        csv.push(',');
        csv.push_str(k);
    }
    csv.push_str(",w_over_passive,aw_over_passive,objective\n");
    for (i, (v, w, aw, j)) in history.iter().enumerate() {
        csv.push_str(&i.to_string());
        for x in v {
            csv.push_str(&format!(",{x:.6e}"));
        }
        csv.push_str(&format!(",{w:.6},{aw:.6},{j:.6}\n"));
    }
    write("evaluations.csv", csv)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An evaluation that fails inside the search (here every one: the controller cannot be
    /// built) ends the tuning with that failure on one line, before any output; argmin's
    /// Nelder-Mead unwraps the cost of its first simplex, so a failure returned to it panicked.
    #[test]
    fn a_failed_evaluation_stops_the_tuning_with_its_error() {
        let dir = std::env::temp_dir().join(format!("honker-tune-fail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let train = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tune/train-e-10kmh.toml");
        let file = dir.join("t.toml");
        std::fs::write(
            &file,
            format!(
                "controller = \"hybrid\"\ntrain = [\"{}\"]\nvalidate = []\nmax_evaluations = 4\n\
                 [parameters]\nhybrid_alpha = {{ min = 0.1, max = 0.9, start = 0.5 }}\n",
                train.display()
            ),
        )
        .unwrap();
        let mut t = Tune::load(&file).unwrap();
        t.controller = "clairvoyant".into();
        let out = dir.join("out");
        let e = run(&t, Objective::parse("w").unwrap(), &out).unwrap_err().to_string();
        assert!(
            e.contains("an evaluation failed") && e.contains("clairvoyant") && !e.contains('\n'),
            "{e}"
        );
        assert!(!out.join("tuned.toml").exists(), "a tuned table was written: {e}");
    }
}
