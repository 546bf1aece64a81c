//! Damper data files (TOML, units in every key).
//!
//! ```toml
//! name = "paper-sim"
//! type = "two-parameter"        # or "bingham", "bouc-wen", "linear", "map"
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
//!
//! A `type = "map"` file names a CSV beside it, `table_csv = "my-damper.csv"` (a path relative to
//! the damper file's folder), with the header `velocity_mps,current_a,force_n` and one row per
//! point of a regular grid: every tabulated velocity at every tabulated current, rows in any
//! order (a scattered set is refused: resample it onto a grid first). See [`ForceMap`] for how it
//! is interpolated and checked; a bad row is named by its line. A map has no hysteresis.

use std::path::Path;

use fieldcheck::{FieldError, Fields};
use serde::Deserialize;

use super::two_parameter::MAX_TABLE_POINTS;
use super::{
    AnyDamper, Bingham, BoucWen, BoucWenParams, CurrentTable, ForceMap, LinearDamper,
    TwoParameterLaw,
};
use fieldcheck::check::num;

/// A damper data file that could not be read or did not pass its checks: one line naming the
/// file and the field.
pub type DamperFileError = FieldError;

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

/// The damper types a file may name in `type`.
pub const DAMPER_TYPES: [&str; 5] = ["two-parameter", "bingham", "bouc-wen", "linear", "map"];

/// The first pass: which law the file describes.
#[derive(Deserialize)]
struct RawType {
    #[serde(rename = "type")]
    kind: Option<String>,
}

/// One raw struct per damper type, each with the keys every file has (`name`, `type`,
/// `description`, `fail_safe_current_a` A, `lag_tau_s` s) and its own; a key of another type is
/// an unknown key.
macro_rules! raw_damper {
    ($(#[$m:meta])* $name:ident { $($(#[$fm:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$m])*
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct $name {
            name: String,
            #[serde(rename = "type")]
            #[allow(dead_code)]
            kind: String,
            #[allow(dead_code)]
            description: Option<String>,
            fail_safe_current_a: Option<f64>,
            lag_tau_s: Option<f64>,
            $($(#[$fm])* $field: $ty),*
        }

        impl $name {
            fn common(&self) -> (&str, Option<f64>, Option<f64>) {
                (&self.name, self.fail_safe_current_a, self.lag_tau_s)
            }
        }
    };
}

raw_damper!(
    /// `type = "two-parameter"`: the paper's law, tabulated against current.
    RawTwoParameter {
        c0_nspm: f64,
        current_a: Vec<f64>,
        t0_rebound_n: Vec<f64>,
        c_rebound_nspm: Vec<f64>,
        t0_compression_n: Vec<f64>,
        c_compression_nspm: Vec<f64>,
    }
);

raw_damper!(
    /// `type = "bingham"`.
    RawBingham {
        fc_a_n: f64,
        fc_b_n_per_a: f64,
        c_a_nspm: f64,
        c_b_nspm_per_a: f64,
        max_current_a: Option<f64>,
    }
);

raw_damper!(
    /// `type = "bouc-wen"`: every key optional, the defaults Spencer et al.'s.
    RawBoucWen {
        c0a_nspm: Option<f64>,
        c0b_nspm_per_v: Option<f64>,
        k0_npm: Option<f64>,
        c1a_nspm: Option<f64>,
        c1b_nspm_per_v: Option<f64>,
        k1_npm: Option<f64>,
        x0_m: Option<f64>,
        alpha_a_npm: Option<f64>,
        alpha_b_npm_per_v: Option<f64>,
        gamma_per_m2: Option<f64>,
        beta_per_m2: Option<f64>,
        a: Option<f64>,
        n: Option<f64>,
        eta_per_s: Option<f64>,
        volts_per_amp: Option<f64>,
        max_current_a: Option<f64>,
        max_substep_s: Option<f64>,
    }
);

raw_damper!(
    /// `type = "linear"`: a passive damper.
    RawLinear { c_nspm: f64 }
);

raw_damper!(
    /// `type = "map"`: a force map in a CSV beside the file.
    RawMap { table_csv: String }
);

/// The header of a force map's CSV.
pub const MAP_HEADER: &str = "velocity_mps,current_a,force_n";

/// The force map in the CSV `csv` (named by `file` in errors) on its regular grid; every bad row
/// named by its line.
pub fn map_from_csv(file: &str, csv: &str, fail_safe_a: f64) -> Result<ForceMap, FieldError> {
    let line_err = |n: usize, m: String| FieldError::whole(file, format!("line {n}: {m}"));
    let mut lines = csv.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    match lines.next() {
        Some((_, h)) if h.trim() == MAP_HEADER => {}
        Some((n, h)) => {
            return Err(line_err(
                n + 1,
                format!("the header must be `{MAP_HEADER}`, found `{}`", h.trim()),
            ))
        }
        None => return Err(FieldError::whole(file, format!("empty: no header `{MAP_HEADER}`"))),
    }
    let mut rows = Vec::new();
    for (n, line) in lines {
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if cols.len() != 3 {
            return Err(line_err(n + 1, format!("{} fields, want 3 ({MAP_HEADER})", cols.len())));
        }
        let mut x = [0.0; 3];
        for (k, c) in cols.iter().enumerate() {
            x[k] = match c.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => v,
                _ => {
                    let name = MAP_HEADER.split(',').nth(k).unwrap_or_default();
                    return Err(line_err(
                        n + 1,
                        format!("`{name}` is `{c}`, not a finite number of reason"),
                    ));
                }
            };
        }
        rows.push((n + 1, x));
        if rows.len() > super::MAX_MAP_CURRENTS * super::MAX_MAP_VELOCITIES {
            return Err(line_err(n + 1, "more points than a map holds".into()));
        }
    }
    let axis = |c: usize| {
        let mut a: Vec<f64> = rows.iter().map(|(_, x)| x[c]).collect();
        a.sort_by(f64::total_cmp);
        a.dedup();
        a
    };
    let (v, i) = (axis(0), axis(1));
    let mut line_of = vec![vec![0usize; v.len()]; i.len()];
    let mut force = vec![vec![0.0; v.len()]; i.len()];
    for (n, x) in &rows {
        let j = v.partition_point(|&a| a < x[0]);
        let k = i.partition_point(|&a| a < x[1]);
        if line_of[k][j] != 0 {
            return Err(line_err(
                *n,
                format!(
                    "velocity_mps {} at current_a {} again (first on line {})",
                    x[0], x[1], line_of[k][j]
                ),
            ));
        }
        line_of[k][j] = *n;
        force[k][j] = x[2];
    }
    for (k, row) in line_of.iter().enumerate() {
        if let Some(j) = row.iter().position(|&n| n == 0) {
            return Err(FieldError::whole(
                file,
                format!("no row for velocity_mps {} at current_a {}: a map is a full grid, every velocity at every current", v[j], i[k]),
            ));
        }
    }
    ForceMap::new(v, i, force, fail_safe_a).map_err(|e| match e.at {
        Some((k, j)) => line_err(line_of[k][j], e.message),
        None => FieldError::whole(file, e.message),
    })
}

/// Every number in the file finite and at most [`MAX_MAGNITUDE`]: one check for every law, since
/// forces (N), coefficients (N s/m, N/m) and Bouc-Wen's shape constants (1/m²) of real dampers
/// are far below it.
fn numbers_in_range(f: &Fields, table: &toml::Table) -> Result<(), FieldError> {
    fn value(f: &Fields, key: &str, v: &toml::Value) -> Result<(), FieldError> {
        match v {
            toml::Value::Float(x) => {
                f.finite(key, *x)?;
                f.at_most(key, x.abs(), MAX_MAGNITUDE, "no damper's number is that large")?;
            }
            toml::Value::Integer(i) => {
                f.at_most(
                    key,
                    (*i as f64).abs(),
                    MAX_MAGNITUDE,
                    "no damper's number is that large",
                )?;
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    value(f, &format!("{key}[{i}]"), x)?;
                }
            }
            _ => {}
        }
        Ok(())
    }
    table.iter().try_for_each(|(k, v)| value(f, k, v))
}

/// `max_current_a`: the coil's largest current, A, above 0 and at most 100 A.
fn current_range(f: &Fields, v: Option<f64>, default: f64) -> Result<f64, FieldError> {
    let x = v.unwrap_or(default);
    if !(x > 0.0 && x <= 100.0) {
        return Err(
            f.err("max_current_a", format!("must be above 0 and at most 100 A, found {}", num(x)))
        );
    }
    Ok(x)
}

impl RawTwoParameter {
    /// Currents strictly increasing inside [0, 2] A, one value per current in each column,
    /// friction and viscous magnitudes non-negative and non-decreasing in current, `C0` above
    /// every `C`.
    fn validate(self, f: &Fields, fail_safe_a: f64) -> Result<AnyDamper, FieldError> {
        let c0 = f.non_negative("c0_nspm", self.c0_nspm)?;
        let current = &self.current_a;
        if current.len() < 2 || current.len() > MAX_TABLE_POINTS {
            return Err(f.err(
                "current_a",
                format!("needs 2 to {MAX_TABLE_POINTS} currents, found {}", current.len()),
            ));
        }
        f.increasing("current_a", current)?;
        for (i, &c) in current.iter().enumerate() {
            f.within(&format!("current_a[{i}]"), c, 0.0, 2.0, "A")?;
        }
        let columns = [
            ("t0_rebound_n", &self.t0_rebound_n),
            ("c_rebound_nspm", &self.c_rebound_nspm),
            ("t0_compression_n", &self.t0_compression_n),
            ("c_compression_nspm", &self.c_compression_nspm),
        ];
        for (key, col) in columns {
            if col.len() != current.len() {
                return Err(f.err(
                    key,
                    format!("has {} values, current_a has {}", col.len(), current.len()),
                ));
            }
            // Compression friction is a negative force; every magnitude grows with current.
            let compression_friction = key == "t0_compression_n";
            for (i, &x) in col.iter().enumerate() {
                let bad_sign = if compression_friction { x > 0.0 } else { x < 0.0 };
                if bad_sign {
                    let want = if compression_friction { "<= 0" } else { ">= 0" };
                    return Err(
                        f.err(&format!("{key}[{i}]"), format!("must be {want}, found {}", num(x)))
                    );
                }
                if i > 0 && x.abs() < col[i - 1].abs() {
                    return Err(f.err(
                        &format!("{key}[{i}]"),
                        format!(
                            "must not decrease in magnitude with current ({} after {})",
                            num(x),
                            num(col[i - 1])
                        ),
                    ));
                }
            }
        }
        for (key, col) in [columns[1], columns[3]] {
            if let Some((i, &c)) = col.iter().enumerate().find(|(_, &c)| c >= c0) {
                return Err(f.err(
                    "c0_nspm",
                    format!(
                        "must exceed every C; {key}[{i}] = {} >= c0_nspm = {}",
                        num(c),
                        num(c0)
                    ),
                ));
            }
        }
        if fail_safe_a < current[0] || fail_safe_a > current[current.len() - 1] {
            return Err(f.err("fail_safe_current_a", "outside the tabulated currents"));
        }
        Ok(AnyDamper::TwoParameter(TwoParameterLaw {
            table: CurrentTable::from_columns(
                current,
                &self.t0_rebound_n,
                &self.c_rebound_nspm,
                &self.t0_compression_n,
                &self.c_compression_nspm,
            ),
            c0_nspm: c0,
            fail_safe_current_a: fail_safe_a,
        }))
    }
}

impl RawBingham {
    fn validate(self, f: &Fields) -> Result<AnyDamper, FieldError> {
        Ok(AnyDamper::Bingham(Bingham {
            fc_a_n: f.non_negative("fc_a_n", self.fc_a_n)?,
            fc_b_n_per_a: f.non_negative("fc_b_n_per_a", self.fc_b_n_per_a)?,
            c_a_nspm: f.non_negative("c_a_nspm", self.c_a_nspm)?,
            c_b_nspm_per_a: f.non_negative("c_b_nspm_per_a", self.c_b_nspm_per_a)?,
            max_current_a: current_range(f, self.max_current_a, 2.0)?,
        }))
    }
}

impl RawBoucWen {
    /// Every coefficient non-negative but `x0_m` and `beta_per_m2`, some viscous damping,
    /// `n >= 1`, a substep between 1 us and 10 ms.
    fn validate(self, f: &Fields) -> Result<AnyDamper, FieldError> {
        let d = BoucWenParams::default();
        let nn = |k: &str, v: Option<f64>, dflt: f64| f.non_negative(k, v.unwrap_or(dflt));
        let p = BoucWenParams {
            c0a_nspm: nn("c0a_nspm", self.c0a_nspm, d.c0a_nspm)?,
            c0b_nspm_per_v: nn("c0b_nspm_per_v", self.c0b_nspm_per_v, d.c0b_nspm_per_v)?,
            k0_npm: nn("k0_npm", self.k0_npm, d.k0_npm)?,
            c1a_nspm: nn("c1a_nspm", self.c1a_nspm, d.c1a_nspm)?,
            c1b_nspm_per_v: nn("c1b_nspm_per_v", self.c1b_nspm_per_v, d.c1b_nspm_per_v)?,
            k1_npm: nn("k1_npm", self.k1_npm, d.k1_npm)?,
            x0_m: self.x0_m.unwrap_or(d.x0_m),
            alpha_a_npm: nn("alpha_a_npm", self.alpha_a_npm, d.alpha_a_npm)?,
            alpha_b_npm_per_v: nn(
                "alpha_b_npm_per_v",
                self.alpha_b_npm_per_v,
                d.alpha_b_npm_per_v,
            )?,
            gamma_per_m2: nn("gamma_per_m2", self.gamma_per_m2, d.gamma_per_m2)?,
            beta_per_m2: self.beta_per_m2.unwrap_or(d.beta_per_m2),
            a: nn("a", self.a, d.a)?,
            n: nn("n", self.n, d.n)?,
            eta_per_s: nn("eta_per_s", self.eta_per_s, d.eta_per_s)?,
            volts_per_amp: nn("volts_per_amp", self.volts_per_amp, d.volts_per_amp)?,
            max_current_a: current_range(f, self.max_current_a, d.max_current_a)?,
            max_substep_s: nn("max_substep_s", self.max_substep_s, d.max_substep_s)?,
        };
        if p.c0a_nspm + p.c1a_nspm <= 0.0 {
            return Err(f.err("c0a_nspm", "c0a_nspm + c1a_nspm must be > 0"));
        }
        if p.n < 1.0 {
            return Err(f.err("n", format!("must be >= 1, found {}", num(p.n))));
        }
        // below a microsecond a run of any length would take hours of substeps
        if !(1e-6..=1e-2).contains(&p.max_substep_s) {
            return Err(f.err(
                "max_substep_s",
                format!("must be between 1e-6 and 0.01 s, found {}", num(p.max_substep_s)),
            ));
        }
        Ok(AnyDamper::BoucWen(BoucWen::new(p)))
    }
}

impl DamperFile {
    /// Read and check a damper file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, DamperFileError> {
        let path = path.as_ref();
        let text = fieldcheck::read_text(path)?;
        Self::parse(path, &text)
    }

    /// Check a damper file's text; `path` names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, DamperFileError> {
        let file = path.display().to_string();
        let f = Fields::new(&file);
        let table: toml::Table = fieldcheck::from_toml(&file, text)?;
        numbers_in_range(&f, &table)?;
        let kind = f.required("type", fieldcheck::from_toml::<RawType>(&file, text)?.kind)?;
        let common = |(name, fail_safe, lag): (&str, Option<f64>, Option<f64>)| {
            let lag_tau_s = lag.unwrap_or(0.0075);
            if !(0.0..=1.0).contains(&lag_tau_s) {
                return Err(f.err(
                    "lag_tau_s",
                    format!(
                        "must be from 0 to 1 s (a coil's field time constant), found {lag_tau_s:?}"
                    ),
                ));
            }
            let fail_safe =
                f.within("fail_safe_current_a", fail_safe.unwrap_or(0.0), 0.0, 2.0, "A")?;
            Ok((name.to_string(), fail_safe, lag_tau_s))
        };
        let ((name, _, lag_tau_s), law) =
            match f.one_of("type", "damper type", &kind, &DAMPER_TYPES)? {
                0 => {
                    let raw: RawTwoParameter = fieldcheck::from_toml(&file, text)?;
                    let c = common(raw.common())?;
                    let law = raw.validate(&f, c.1)?;
                    (c, law)
                }
                1 => {
                    let raw: RawBingham = fieldcheck::from_toml(&file, text)?;
                    (common(raw.common())?, raw.validate(&f)?)
                }
                2 => {
                    let raw: RawBoucWen = fieldcheck::from_toml(&file, text)?;
                    (common(raw.common())?, raw.validate(&f)?)
                }
                4 => {
                    let raw: RawMap = fieldcheck::from_toml(&file, text)?;
                    let c = common(raw.common())?;
                    let csv_path = path.parent().unwrap_or(Path::new(".")).join(&raw.table_csv);
                    let csv = fieldcheck::read_text(&csv_path)?;
                    let map = map_from_csv(&csv_path.display().to_string(), &csv, c.1)?;
                    (c, AnyDamper::Map(map))
                }
                _ => {
                    let raw: RawLinear = fieldcheck::from_toml(&file, text)?;
                    let c = common(raw.common())?;
                    (c, AnyDamper::Linear(LinearDamper::new(f.non_negative("c_nspm", raw.c_nspm)?)))
                }
            };
        Ok(DamperFile { name, law, lag_tau_s })
    }
}

/// The largest magnitude of any number in a damper file.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Damper files shipped with the project (`assets/dampers/`), by name.
pub const SHIPPED: [(&str, &str); 5] = [
    ("paper-sim", include_str!("../../../assets/dampers/paper-sim.toml")),
    ("hardware-like", include_str!("../../../assets/dampers/hardware-like.toml")),
    ("stock", include_str!("../../../assets/dampers/stock.toml")),
    ("bingham", include_str!("../../../assets/dampers/bingham.toml")),
    ("spencer-bouc-wen", include_str!("../../../assets/dampers/spencer-bouc-wen.toml")),
];

impl DamperFile {
    /// A shipped damper by name (`paper-sim`, `hardware-like`, `stock`, `bingham`,
    /// `spencer-bouc-wen`), or a file at that path.
    pub fn named_or_file(spec: &str) -> Result<Self, DamperFileError> {
        // The shipped files are read once per process: a sweep asks for them once per run.
        static READ: std::sync::OnceLock<Vec<Result<DamperFile, DamperFileError>>> =
            std::sync::OnceLock::new();
        let read = READ.get_or_init(|| {
            SHIPPED
                .iter()
                .map(|(n, text)| Self::parse(Path::new(&format!("assets/dampers/{n}.toml")), text))
                .collect()
        });
        match SHIPPED.iter().position(|(n, _)| *n == spec) {
            Some(i) => read[i].clone(),
            None => Self::load(spec),
        }
    }
}
