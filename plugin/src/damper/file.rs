//! Damper data files (TOML, units in every key).
//!
//! ```toml
//! name = "paper-sim"
//! type = "two-parameter"        # or "bingham", "bouc-wen", "linear"
//! fail_safe_current_a = 0.0
//! lag_tau_s = 0.0075
//! c0_nspm = 200000.0
//! current_a          = [0.0, 0.5, 1.0, 1.5, 2.0]
//! t0_rebound_n       = [...]    # T0+, N, >= 0
//! c_rebound_nspm     = [...]    # C+, N s/m
//! t0_compression_n   = [...]    # T0-, N, <= 0
//! c_compression_nspm = [...]    # C-, N s/m
//! ```
//!
//! Loading checks the file: tabulated currents strictly increasing inside [0, 2] A, coefficients
//! non-negative and monotone in current (friction magnitudes too), `C0` above every `C`, every
//! value finite, no unknown key. A bad file is one [`DamperFileError`] naming the file and field.

use std::path::{Path, PathBuf};

use super::two_parameter::MAX_TABLE_POINTS;
use super::{
    AnyDamper, Bingham, BoucWen, BoucWenParams, CurrentTable, LinearDamper, TwoParameterLaw,
};

/// A damper data file that could not be read or did not pass its checks.
#[derive(Debug, thiserror::Error)]
#[error("{file}: field `{field}`: {message}")]
pub struct DamperFileError {
    /// The file.
    pub file: PathBuf,
    /// The offending field (or `-` for the file as a whole).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// A loaded and checked damper data file.
#[derive(Clone, Debug)]
pub struct DamperFile {
    /// `name` key.
    pub name: String,
    /// The damper law.
    pub law: AnyDamper,
    /// Coil field lag time constant from the file, s (default 0.0075).
    pub lag_tau_s: f64,
}

/// `max_current_a`: the coil's largest current, A, above 0 and at most 100 A.
fn current_range(r: &Reader, default: f64) -> Result<f64, DamperFileError> {
    let x = r.num_or("max_current_a", default)?;
    if !(x > 0.0 && x <= 100.0) {
        return Err(r.err(
            "max_current_a",
            format!("must be above 0 and at most 100 A, found {x}"),
        ));
    }
    Ok(x)
}

struct Reader<'a> {
    file: &'a Path,
    table: toml::Table,
}

impl Reader<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> DamperFileError {
        DamperFileError {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn num(&self, key: &str) -> Result<f64, DamperFileError> {
        match self.table.get(key) {
            None => Err(self.err(key, "missing")),
            Some(v) => self.as_num(key, v),
        }
    }

    fn num_or(&self, key: &str, default: f64) -> Result<f64, DamperFileError> {
        match self.table.get(key) {
            None => Ok(default),
            Some(v) => self.as_num(key, v),
        }
    }

    fn as_num(&self, key: &str, v: &toml::Value) -> Result<f64, DamperFileError> {
        let x = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(
                    key,
                    format!("expected a number, found {}", other.type_str()),
                ))
            }
        };
        if !x.is_finite() {
            return Err(self.err(key, "not a finite number"));
        }
        // One bound for every number of every law: forces (N), coefficients (N s/m, N/m) and
        // Bouc-Wen's shape constants (1/m²) of real dampers are far below it.
        if x.abs() > MAX_MAGNITUDE {
            return Err(self.err(
                key,
                format!("{x:?} is beyond {MAX_MAGNITUDE:?}, no damper's number is that large"),
            ));
        }
        Ok(x)
    }

    fn non_negative(&self, key: &str) -> Result<f64, DamperFileError> {
        let x = self.num(key)?;
        if x < 0.0 {
            return Err(self.err(key, format!("must be >= 0, found {x}")));
        }
        Ok(x)
    }

    fn list(&self, key: &str) -> Result<Vec<f64>, DamperFileError> {
        let arr = match self.table.get(key) {
            None => return Err(self.err(key, "missing")),
            Some(toml::Value::Array(a)) => a,
            Some(other) => {
                return Err(self.err(
                    key,
                    format!("expected an array, found {}", other.type_str()),
                ))
            }
        };
        arr.iter()
            .enumerate()
            .map(|(i, v)| self.as_num(&format!("{key}[{i}]"), v))
            .collect()
    }

    fn string(&self, key: &str) -> Result<String, DamperFileError> {
        match self.table.get(key) {
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(other) => Err(self.err(
                key,
                format!("expected a string, found {}", other.type_str()),
            )),
            None => Err(self.err(key, "missing")),
        }
    }

    fn only(&self, allowed: &[&str]) -> Result<(), DamperFileError> {
        for k in self.table.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(self.err(k, format!("unknown key (allowed: {})", allowed.join(", "))));
            }
        }
        Ok(())
    }
}

/// A TOML error as one line: `line N: message` (for any TOML file's error messages).
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {msg}")
        }
        None => msg,
    }
}

const COMMON: [&str; 5] = [
    "name",
    "type",
    "description",
    "fail_safe_current_a",
    "lag_tau_s",
];

impl DamperFile {
    /// Read and check a damper file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, DamperFileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| DamperFileError {
            file: path.to_path_buf(),
            field: "-".into(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(path, &text)
    }

    /// Check a damper file's text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, DamperFileError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| DamperFileError {
            file: path.to_path_buf(),
            field: "-".into(),
            message: format!("not valid TOML: {}", toml_message(text, &e)),
        })?;
        let r = Reader { file: path, table };
        let name = r.string("name")?;
        let kind = r.string("type")?;
        let lag_tau_s = r.num_or("lag_tau_s", 0.0075)?;
        if !(0.0..=1.0).contains(&lag_tau_s) {
            return Err(r.err(
                "lag_tau_s",
                format!(
                    "must be from 0 to 1 s (a coil's field time constant), found {lag_tau_s:?}"
                ),
            ));
        }
        let fail_safe = r.num_or("fail_safe_current_a", 0.0)?;
        if !(0.0..=2.0).contains(&fail_safe) {
            return Err(r.err(
                "fail_safe_current_a",
                format!("must be inside [0, 2] A, found {fail_safe}"),
            ));
        }
        fn with<'a>(extra: &[&'a str]) -> Vec<&'a str> {
            let mut v: Vec<&'a str> = COMMON.to_vec();
            v.extend_from_slice(extra);
            v
        }
        let law = match kind.as_str() {
            "two-parameter" => {
                let cols = [
                    "current_a",
                    "t0_rebound_n",
                    "c_rebound_nspm",
                    "t0_compression_n",
                    "c_compression_nspm",
                ];
                let mut keys = vec!["c0_nspm"];
                keys.extend_from_slice(&cols);
                r.only(&with(&keys))?;
                let c0 = r.non_negative("c0_nspm")?;
                let current = r.list("current_a")?;
                if current.len() < 2 || current.len() > MAX_TABLE_POINTS {
                    return Err(r.err(
                        "current_a",
                        format!("needs 2 to {MAX_TABLE_POINTS} currents, found {}", current.len()),
                    ));
                }
                for (i, w) in current.windows(2).enumerate() {
                    if w[1] <= w[0] {
                        return Err(r.err(
                            &format!("current_a[{}]", i + 1),
                            format!("currents must be strictly increasing ({} after {})", w[1], w[0]),
                        ));
                    }
                }
                for (i, &c) in current.iter().enumerate() {
                    if !(0.0..=2.0).contains(&c) {
                        return Err(r.err(&format!("current_a[{i}]"), format!("must be inside [0, 2] A, found {c}")));
                    }
                }
                let mut columns: Vec<Vec<f64>> = Vec::new();
                for key in &cols[1..] {
                    let col = r.list(key)?;
                    if col.len() != current.len() {
                        return Err(r.err(
                            key,
                            format!("has {} values, current_a has {}", col.len(), current.len()),
                        ));
                    }
                    // Magnitudes must be non-negative and non-decreasing in current.
                    let compression_friction = *key == "t0_compression_n";
                    for (i, &x) in col.iter().enumerate() {
                        let bad_sign = if compression_friction { x > 0.0 } else { x < 0.0 };
                        if bad_sign {
                            let want = if compression_friction { "<= 0" } else { ">= 0" };
                            return Err(r.err(&format!("{key}[{i}]"), format!("must be {want}, found {x}")));
                        }
                        if i > 0 && x.abs() < col[i - 1].abs() {
                            return Err(r.err(
                                &format!("{key}[{i}]"),
                                format!("must not decrease in magnitude with current ({} after {})", x, col[i - 1]),
                            ));
                        }
                    }
                    columns.push(col);
                }
                for key in ["c_rebound_nspm", "c_compression_nspm"] {
                    let col = &columns[if key == "c_rebound_nspm" { 1 } else { 3 }];
                    if let Some((i, &c)) = col.iter().enumerate().find(|(_, &c)| c >= c0) {
                        return Err(r.err(
                            "c0_nspm",
                            format!("must exceed every C; {key}[{i}] = {c} >= c0_nspm = {c0}"),
                        ));
                    }
                }
                let table = CurrentTable::from_columns(
                    &current, &columns[0], &columns[1], &columns[2], &columns[3],
                );
                if fail_safe < current[0] || fail_safe > current[current.len() - 1] {
                    return Err(r.err("fail_safe_current_a", "outside the tabulated currents"));
                }
                AnyDamper::TwoParameter(TwoParameterLaw {
                    table,
                    c0_nspm: c0,
                    fail_safe_current_a: fail_safe,
                })
            }
            "bingham" => {
                r.only(&with(&["fc_a_n", "fc_b_n_per_a", "c_a_nspm", "c_b_nspm_per_a", "max_current_a"]))?;
                AnyDamper::Bingham(Bingham {
                    fc_a_n: r.non_negative("fc_a_n")?,
                    fc_b_n_per_a: r.non_negative("fc_b_n_per_a")?,
                    c_a_nspm: r.non_negative("c_a_nspm")?,
                    c_b_nspm_per_a: r.non_negative("c_b_nspm_per_a")?,
                    max_current_a: current_range(&r, 2.0)?,
                })
            }
            "bouc-wen" => {
                let d = BoucWenParams::default();
                let keys = [
                    "c0a_nspm", "c0b_nspm_per_v", "k0_npm", "c1a_nspm", "c1b_nspm_per_v", "k1_npm",
                    "x0_m", "alpha_a_npm", "alpha_b_npm_per_v", "gamma_per_m2", "beta_per_m2", "a",
                    "n", "eta_per_s", "volts_per_amp", "max_current_a", "max_substep_s",
                ];
                r.only(&with(&keys))?;
                let nn = |k: &str, dflt: f64| -> Result<f64, DamperFileError> {
                    let x = r.num_or(k, dflt)?;
                    if x < 0.0 {
                        return Err(r.err(k, format!("must be >= 0, found {x}")));
                    }
                    Ok(x)
                };
                let p = BoucWenParams {
                    c0a_nspm: nn("c0a_nspm", d.c0a_nspm)?,
                    c0b_nspm_per_v: nn("c0b_nspm_per_v", d.c0b_nspm_per_v)?,
                    k0_npm: nn("k0_npm", d.k0_npm)?,
                    c1a_nspm: nn("c1a_nspm", d.c1a_nspm)?,
                    c1b_nspm_per_v: nn("c1b_nspm_per_v", d.c1b_nspm_per_v)?,
                    k1_npm: nn("k1_npm", d.k1_npm)?,
                    x0_m: r.num_or("x0_m", d.x0_m)?,
                    alpha_a_npm: nn("alpha_a_npm", d.alpha_a_npm)?,
                    alpha_b_npm_per_v: nn("alpha_b_npm_per_v", d.alpha_b_npm_per_v)?,
                    gamma_per_m2: nn("gamma_per_m2", d.gamma_per_m2)?,
                    beta_per_m2: r.num_or("beta_per_m2", d.beta_per_m2)?,
                    a: nn("a", d.a)?,
                    n: nn("n", d.n)?,
                    eta_per_s: nn("eta_per_s", d.eta_per_s)?,
                    volts_per_amp: nn("volts_per_amp", d.volts_per_amp)?,
                    max_current_a: current_range(&r, d.max_current_a)?,
                    max_substep_s: nn("max_substep_s", d.max_substep_s)?,
                };
                if p.c0a_nspm + p.c1a_nspm <= 0.0 {
                    return Err(r.err("c0a_nspm", "c0a_nspm + c1a_nspm must be > 0"));
                }
                if p.n < 1.0 {
                    return Err(r.err("n", format!("must be >= 1, found {}", p.n)));
                }
                // below a microsecond a run of any length would take hours of substeps
                if !(1e-6..=1e-2).contains(&p.max_substep_s) {
                    return Err(r.err(
                        "max_substep_s",
                        format!("must be between 1e-6 and 0.01 s, found {}", p.max_substep_s),
                    ));
                }
                AnyDamper::BoucWen(BoucWen::new(p))
            }
            "linear" => {
                r.only(&with(&["c_nspm"]))?;
                AnyDamper::Linear(LinearDamper::new(r.non_negative("c_nspm")?))
            }
            other => {
                return Err(r.err(
                    "type",
                    format!("unknown damper type `{other}` (known: two-parameter, bingham, bouc-wen, linear)"),
                ))
            }
        };
        Ok(DamperFile {
            name,
            law,
            lag_tau_s,
        })
    }
}

/// The largest magnitude of any number in a damper file.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Damper files shipped with the project (`assets/dampers/`), by name.
pub const SHIPPED: [(&str, &str); 5] = [
    (
        "paper-sim",
        include_str!("../../../assets/dampers/paper-sim.toml"),
    ),
    (
        "hardware-like",
        include_str!("../../../assets/dampers/hardware-like.toml"),
    ),
    ("stock", include_str!("../../../assets/dampers/stock.toml")),
    (
        "bingham",
        include_str!("../../../assets/dampers/bingham.toml"),
    ),
    (
        "spencer-bouc-wen",
        include_str!("../../../assets/dampers/spencer-bouc-wen.toml"),
    ),
];

impl DamperFile {
    /// A shipped damper by name (`paper-sim`, `hardware-like`, `stock`, `bingham`,
    /// `spencer-bouc-wen`), or a file at that path.
    pub fn named_or_file(spec: &str) -> Result<Self, DamperFileError> {
        match SHIPPED.iter().find(|(n, _)| *n == spec) {
            Some((n, text)) => Self::parse(Path::new(&format!("assets/dampers/{n}.toml")), text),
            None => Self::load(spec),
        }
    }
}
