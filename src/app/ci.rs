//! `honker ci`: headless terrain simulations as a regression gate for a team's CI.
//!
//! A suite file (TOML, paths relative to it) names cases and the summary metrics to gate:
//!
//! ```toml
//! [gate]                                   # for every case
//! w_mean = { relative = 0.02 }             # at most 2 % above the baseline
//! a_w_mps2 = { relative = 0.05 }
//! lift_off_s = { absolute = 0.01 }         # arrays: every element
//!
//! [[case]]
//! name = "offroad-1 wheel-load"
//! scenario = "../scenarios/offroad-1.toml"
//! controller = "wheel-load"
//! model = "reference"                      # optional, default reference
//! gate = { w_mean = { max = 0.08 } }       # replaces the suite's gate of that metric
//!
//! [[case]]
//! name = "frequency sweep"
//! sweep = "../sweeps/paper-frequency.toml" # a sweep: one case per run, named `name/#index`
//! ```
//!
//! A gate is any of `relative = R` (the new value at most `(1 + R)` times the baseline's),
//! `absolute = A` (at most the baseline's plus `A`), `max = L`, `min = L`. Every ride metric
//! here is better lower, so a regression is an increase; a limit holds in both cases. Gated
//! fields are those of `summary.json` that a run computes (`w_mean`, `w_peak`, `w_hat_mean`,
//! `w_hat_peak`, `dlc`, `a_w_mps2`, `travel_rms_m`, `travel_peak_m`, `lift_off_s`, `faults`);
//! wall time, real-time factor and memory are never gated (they depend on the machine).
//!
//! Runs are deterministic, so a suite against its own baseline never fails by noise. The baseline
//! folder holds one small JSON summary per case, keys sorted, machine-dependent fields left out.
//! Exit codes: 0 every case passes, 1 a case regressed, 2 bad input (a malformed suite, a missing
//! baseline without `--update-baseline`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Deserialize;

use crate::input::scenario::Scenario;
use crate::Error;
use fieldcheck::check::num;

/// One metric's gate. Units: the metric's.
#[derive(Deserialize, Debug, Clone, Copy, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gate {
    /// The new value at most `(1 + relative)` times the baseline's.
    pub relative: Option<f64>,
    /// The new value at most the baseline's plus `absolute`.
    pub absolute: Option<f64>,
    /// The new value at most this.
    pub max: Option<f64>,
    /// The new value at least this.
    pub min: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CaseToml {
    name: String,
    scenario: Option<String>,
    sweep: Option<String>,
    controller: Option<String>,
    model: Option<String>,
    #[serde(default)]
    gate: BTreeMap<String, Gate>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SuiteToml {
    #[serde(default)]
    gate: BTreeMap<String, Gate>,
    case: Vec<CaseToml>,
}

/// One case to run.
#[derive(Debug, Clone)]
pub struct Case {
    /// Its name (the baseline file is named after it).
    pub name: String,
    /// The scenario, checked.
    pub scenario: Scenario,
    /// Controller.
    pub controller: String,
    /// Model.
    pub model: String,
    /// Its gates by metric.
    pub gate: BTreeMap<String, Gate>,
}

/// Fields a gate may name.
pub const GATED: [&str; 10] = [
    "w_mean",
    "w_peak",
    "w_hat_mean",
    "w_hat_peak",
    "dlc",
    "a_w_mps2",
    "travel_rms_m",
    "travel_peak_m",
    "lift_off_s",
    "faults",
];

/// Fields of a summary that depend on the machine: never in a baseline, never gated.
const MACHINE: [&str; 4] = ["wall_s", "real_time_factor", "peak_rss_mb", "version"];

fn check_gate(file: &str, key: &str, metric: &str, g: &Gate) -> Result<(), Error> {
    if MACHINE.contains(&metric) {
        return Err(Error::field(
            file,
            key,
            "wall time, real-time factor and memory are never gated",
        ));
    }
    if !GATED.contains(&metric) {
        return Err(Error::field(
            file,
            key,
            format!("unknown metric `{metric}` (known: {})", GATED.join(", ")),
        ));
    }
    let all = [g.relative, g.absolute, g.max, g.min];
    if all.iter().all(|v| v.is_none()) {
        return Err(Error::field(file, key, "needs one of relative, absolute, max, min"));
    }
    for v in all.into_iter().flatten() {
        if !v.is_finite() {
            return Err(Error::field(file, key, format!("not a finite number: {v}")));
        }
    }
    // Every gated metric is a magnitude, a duration or a count: a negative bound is a gate no
    // run can pass (or every run passes), and so is a tolerance below zero.
    for v in [g.relative, g.absolute, g.max, g.min].into_iter().flatten() {
        if v < 0.0 {
            return Err(Error::field(
                file,
                key,
                format!("a tolerance or bound must be >= 0, found {}", num(v)),
            ));
        }
    }
    Ok(())
}

/// Read and check a suite: every scenario loaded, every controller built, before any run.
pub fn load(path: &Path) -> Result<Vec<Case>, Error> {
    let file = path.display().to_string();
    let text = fieldcheck::read_text(path)?;
    let raw: SuiteToml = fieldcheck::from_toml(&file, &text)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    for (m, g) in &raw.gate {
        check_gate(&file, &format!("gate.{m}"), m, g)?;
    }
    let mut cases = Vec::new();
    let mut names = std::collections::BTreeSet::new();
    let mut files = std::collections::BTreeMap::<String, String>::new();
    for (i, c) in raw.case.iter().enumerate() {
        let at = |k: &str| format!("case[{i}].{k}");
        if c.name.trim().is_empty() || c.name.contains(['\\', '\0']) {
            return Err(Error::field(&file, &at("name"), "needs a name"));
        }
        let mut gate = raw.gate.clone();
        for (m, g) in &c.gate {
            check_gate(&file, &at(&format!("gate.{m}")), m, g)?;
            gate.insert(m.clone(), *g);
        }
        let runs = case_runs(&file, dir, i, c)?;
        for (name, sc, controller, model) in runs {
            if !crate::app::jobs::MODELS.contains(&model.as_str()) {
                return Err(Error::field(&file, &at("model"), format!("unknown model `{model}`")));
            }
            let p = crate::app::jobs::vehicle_params(&sc)?;
            crate::app::jobs::make_controller(&controller, &sc, &p)
                .map_err(|e| Error::field(&file, &at("controller"), e.to_string()))?;
            if !names.insert(name.clone()) {
                return Err(Error::field(&file, &at("name"), format!("`{name}` twice")));
            }
            // Two names that differ only where the baseline's file name has `_` would share
            // one baseline file.
            if let Some(earlier) = files.insert(baseline_file(&name), name.clone()) {
                return Err(Error::field(
                    &file,
                    &at("name"),
                    format!(
                        "`{name}` and `{earlier}` share the baseline file {}",
                        baseline_file(&name)
                    ),
                ));
            }
            cases.push(Case { name, scenario: sc, controller, model, gate: gate.clone() });
        }
    }
    if cases.is_empty() {
        return Err(Error::field(&file, "case", "no case"));
    }
    Ok(cases)
}

/// A case's runs, as (name, scenario, controller, model): its scenario's one, or its sweep's.
fn case_runs(
    file: &str,
    dir: &Path,
    i: usize,
    c: &CaseToml,
) -> Result<Vec<(String, Scenario, String, String)>, Error> {
    let at = |k: &str| format!("case[{i}].{k}");
    Ok(match (&c.scenario, &c.sweep) {
        (Some(s), None) => {
            let controller = c
                .controller
                .clone()
                .ok_or_else(|| Error::field(file, &at("controller"), "missing"))?;
            let model = c.model.clone().unwrap_or_else(|| "reference".into());
            let sc = Scenario::load(dir.join(s))
                .map_err(|e| Error::field(file, &at("scenario"), e.to_string()))?;
            vec![(c.name.clone(), sc, controller, model)]
        }
        (None, Some(sw)) => {
            if c.controller.is_some() || c.model.is_some() {
                return Err(Error::field(
                    file,
                    &at("sweep"),
                    "a sweep names its own controllers and model",
                ));
            }
            let sweep = crate::input::sweep::Sweep::load(&dir.join(sw))
                .map_err(|e| Error::field(file, &at("sweep"), e.to_string()))?;
            sweep
                .runs()
                .iter()
                .map(|r| {
                    Ok((
                        format!("{}/#{:04} {}", c.name, r.index, r.controller),
                        sweep.scenario(r)?,
                        r.controller.clone(),
                        sweep.model.clone(),
                    ))
                })
                .collect::<Result<_, Error>>()?
        }
        _ => {
            return Err(Error::field(
                file,
                &at("scenario"),
                "needs `scenario` or `sweep`, not both",
            ))
        }
    })
}

/// A case's baseline file name: its name with anything but letters, digits, `-` and `_` as `_`.
pub fn baseline_file(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' })
        .collect();
    format!("{s}.json")
}

/// A summary as the baseline keeps it: keys sorted, machine-dependent fields out.
fn baseline_value(s: &crate::model::sim::RunSummary) -> Result<serde_json::Value, Error> {
    let v = serde_json::to_value(s).map_err(|e| Error::Output(e.to_string()))?;
    let mut m: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    if let serde_json::Value::Object(o) = v {
        for (k, v) in o {
            if !MACHINE.contains(&k.as_str()) {
                m.insert(k, v);
            }
        }
    }
    serde_json::to_value(m).map_err(|e| Error::Output(e.to_string()))
}

/// The values of a metric in a summary (one, or one per corner).
fn values(v: &serde_json::Value, metric: &str) -> Vec<f64> {
    match &v[metric] {
        serde_json::Value::Number(n) => n.as_f64().into_iter().collect(),
        serde_json::Value::Array(a) => a.iter().filter_map(|x| x.as_f64()).collect(),
        _ => Vec::new(),
    }
}

/// What a case did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The case's name.
    pub name: String,
    /// Wall time of the run, s.
    pub time_s: f64,
    /// One line per broken gate (empty: passed).
    pub failures: Vec<String>,
    /// mean W of the run (for the summary table).
    pub w_mean: f64,
    /// mean W of the baseline, if any.
    pub base_w_mean: Option<f64>,
}

/// Compare a run with its baseline under the case's gates.
fn judge(case: &Case, new: &serde_json::Value, base: Option<&serde_json::Value>) -> Vec<String> {
    let mut out = Vec::new();
    for (metric, g) in &case.gate {
        let nv = values(new, metric);
        let bv = base.map(|b| values(b, metric));
        for (i, x) in nv.iter().enumerate() {
            let at = if nv.len() > 1 { format!("{metric}[{i}]") } else { metric.clone() };
            if let Some(l) = g.max {
                if *x > l {
                    out.push(format!("{at} = {x:.6} above its limit {l}"));
                }
            }
            if let Some(l) = g.min {
                if *x < l {
                    out.push(format!("{at} = {x:.6} below its limit {l}"));
                }
            }
            let Some(b) = bv.as_ref().and_then(|b| b.get(i)) else {
                continue;
            };
            if let Some(r) = g.relative {
                if *x > b + r * b.abs() {
                    out.push(format!(
                        "{at} regressed: {x:.6} against the baseline's {b:.6} (+{:.2} %, tolerance {:.2} %)",
                        100.0 * (x - b) / b.abs().max(f64::MIN_POSITIVE),
                        100.0 * r
                    ));
                }
            }
            if let Some(a) = g.absolute {
                if *x > b + a {
                    out.push(format!(
                        "{at} regressed: {x:.6} against the baseline's {b:.6} (+{:.6}, tolerance {a})",
                        x - b
                    ));
                }
            }
        }
    }
    out
}

/// Run every case (in parallel, with a progress bar), compare with `baseline` (or write it).
pub fn run(cases: &[Case], baseline: &Path, update: bool) -> Result<Vec<Outcome>, Error> {
    if !update {
        for c in cases {
            let f = baseline.join(baseline_file(&c.name));
            if !f.exists() {
                return Err(Error::Usage(format!(
                    "{}: no baseline for case `{}` (run with --update-baseline to write it)",
                    f.display(),
                    c.name
                )));
            }
        }
    }
    let bar = crate::app::progress::Progress::new(cases.len() as u64, "cases", "ci");
    let exact_steps = crate::model::reference::ExactSteps::shared();
    let runs: Vec<Result<(serde_json::Value, f64), Error>> = cases
        .par_iter()
        // one case a job, as a sweep's runs: their lengths differ
        .with_max_len(1)
        .map(|c| {
            let start = std::time::Instant::now();
            let opts = crate::app::jobs::RunOptions::default().exact_steps(&exact_steps);
            let s = crate::app::jobs::run(&c.scenario, &c.controller, &c.model, opts)?;
            bar.inc(1);
            Ok((baseline_value(&s)?, start.elapsed().as_secs_f64()))
        })
        .collect();
    bar.finish();
    if update {
        std::fs::create_dir_all(baseline)
            .map_err(|e| Error::Output(format!("{}: {e}", baseline.display())))?;
    }
    let mut out = Vec::new();
    for (c, r) in cases.iter().zip(runs) {
        let (v, time_s) = r?;
        let f = baseline.join(baseline_file(&c.name));
        let base = if update {
            let text =
                serde_json::to_string_pretty(&v).map_err(|e| Error::Output(e.to_string()))?;
            std::fs::write(&f, text + "\n")
                .map_err(|e| Error::Output(format!("{}: {e}", f.display())))?;
            Some(v.clone())
        } else {
            let text = std::fs::read_to_string(&f)
                .map_err(|e| Error::Usage(format!("{}: {e}", f.display())))?;
            Some(
                serde_json::from_str(&text)
                    .map_err(|e| Error::Usage(format!("{}: not a summary: {e}", f.display())))?,
            )
        };
        out.push(Outcome {
            name: c.name.clone(),
            time_s,
            failures: judge(c, &v, base.as_ref()),
            w_mean: values(&v, "w_mean").first().copied().unwrap_or(f64::NAN),
            base_w_mean: base.as_ref().and_then(|b| values(b, "w_mean").first().copied()),
        });
    }
    Ok(out)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// JUnit XML of the outcomes (`testsuites` / `testsuite` / `testcase`, `failure` per broken case).
pub fn junit(suite: &str, outcomes: &[Outcome]) -> String {
    let failures = outcomes.iter().filter(|o| !o.failures.is_empty()).count();
    let time: f64 = outcomes.iter().map(|o| o.time_s).sum();
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<testsuites name=\"honker ci\" tests=\"{}\" failures=\"{failures}\" time=\"{time:.3}\">\n",
        outcomes.len()
    ));
    s.push_str(&format!(
        "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" time=\"{time:.3}\">\n",
        xml_escape(suite),
        outcomes.len()
    ));
    for o in outcomes {
        s.push_str(&format!(
            "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
            xml_escape(suite),
            xml_escape(&o.name),
            o.time_s
        ));
        if o.failures.is_empty() {
            s.push_str("/>\n");
        } else {
            let msg = o.failures.join("; ");
            s.push_str(&format!(
                ">\n      <failure message=\"{}\">{}</failure>\n    </testcase>\n",
                xml_escape(&msg),
                xml_escape(&o.failures.join("\n"))
            ));
        }
    }
    s.push_str("  </testsuite>\n</testsuites>\n");
    s
}

/// A Markdown table of the outcomes (for a CI job's summary page).
pub fn markdown(outcomes: &[Outcome]) -> String {
    let mut s =
        String::from("| case | result | mean W | baseline | notes |\n|---|---|---|---|---|\n");
    for o in outcomes {
        s.push_str(&format!(
            "| {} | {} | {:.4} | {} | {} |\n",
            o.name.replace('|', "\\|"),
            if o.failures.is_empty() { "pass" } else { "**FAIL**" },
            o.w_mean,
            o.base_w_mean.map_or("-".into(), |b| format!("{b:.4}")),
            o.failures.join("; ").replace('|', "\\|")
        ));
    }
    s
}

/// `honker ci`: run a suite; `Ok(true)` when every case passed.
pub fn main(
    suite: &Path,
    baseline: &Path,
    junit_path: Option<&PathBuf>,
    summary: Option<&PathBuf>,
    update: bool,
) -> Result<bool, Error> {
    let cases = load(suite)?;
    let outcomes = run(&cases, baseline, update)?;
    let name = suite
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "suite".into());
    for o in &outcomes {
        if o.failures.is_empty() {
            println!("pass  {}", o.name);
        } else {
            for f in &o.failures {
                println!("FAIL  {}: {f}", o.name);
            }
        }
    }
    let failed = outcomes.iter().filter(|o| !o.failures.is_empty()).count();
    println!(
        "{} passed, {failed} failed{}",
        outcomes.len() - failed,
        if update { " (baseline written)" } else { "" }
    );
    let write = |p: &PathBuf, text: String| -> Result<(), Error> {
        if let Some(d) = p.parent() {
            if !d.as_os_str().is_empty() {
                std::fs::create_dir_all(d)
                    .map_err(|e| Error::Output(format!("{}: {e}", d.display())))?;
            }
        }
        std::fs::write(p, text).map_err(|e| Error::Output(format!("{}: {e}", p.display())))
    };
    if let Some(p) = junit_path {
        write(p, junit(&name, &outcomes))?;
    }
    if let Some(p) = summary {
        write(p, markdown(&outcomes))?;
    }
    Ok(failed == 0)
}
