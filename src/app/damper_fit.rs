//! `honker damper fit`: a damper law's parameters identified from bench records, per current and
//! then as the law's file takes them, by linear least squares (nalgebra's SVD): each law offered
//! here is linear in its parameters once the branch each sample lies on is known.
//!
//! - `two-parameter`: per current, `F = T0 + C v` on each branch (rebound, compression) and
//!   `F = C0 v` on the steep branch around rest; the branches are told apart by the fitted law
//!   itself, three passes from a first split at a tenth of the largest velocity.
//! - `bingham`: `F = (fc_a + fc_b I) sgn(v) + (c_a + c_b I) v` over every sample at once.
//! - `bouc-wen`: Spencer et al.'s modified Bouc-Wen, not linear in its parameters: Levenberg-
//!   Marquardt (the `levenberg-marquardt` crate) on the force along the records, simulated with
//!   the law's own integration, from a start read off a Bingham fit of the same records; `A = 1`
//!   and `n = 2` are held (`A` only scales `z`, which `alpha`, `gamma` and `beta` absorb), the
//!   gains are per ampere (`volts_per_amp = 1`).
//! - `map`: per current, the force at 21 velocities evenly spread over the range every current
//!   reaches, each a local linear fit over the samples within one node spacing.
//!
//! Where a fit breaks a rule of the law's file (a negative coefficient, a force falling with
//! current), the value is held at the rule's limit and the report says how many were.

use std::path::Path;

use mrd::damper::{DamperFile, MAP_HEADER};
use nalgebra::{DMatrix, DVector};

use crate::app::damper_cmd::{currents_of, force_error, BenchRow, ForceError};
use crate::Error;

/// The laws `fit` identifies.
pub const FIT_LAWS: [&str; 4] = ["two-parameter", "bingham", "bouc-wen", "map"];

/// A fitted damper: its file's text (and a map's CSV), the values held at a rule's limit.
pub struct Fitted {
    /// The damper file, TOML.
    pub toml: String,
    /// A map's table, CSV (`velocity_mps,current_a,force_n`).
    pub csv: Option<String>,
    /// How many fitted values were held at a rule's limit.
    pub held: usize,
}

/// Least squares `a x = b` for `m` unknowns; zeros where the rows cannot tell them (fewer rows
/// than unknowns, or a number that is not finite).
fn solve(a: &[Vec<f64>], b: &[f64], m: usize) -> Vec<f64> {
    let n = a.len();
    let finite = a.iter().flatten().chain(b).all(|x| x.is_finite());
    if n < m || m == 0 || !finite {
        return vec![0.0; m];
    }
    let am = DMatrix::from_fn(n, m, |r, c| a[r][c]);
    let bv = DVector::from_column_slice(b);
    am.svd(true, true).solve(&bv, 1e-12).map(|x| x.as_slice().to_vec()).unwrap_or(vec![0.0; m])
}

fn at_current(rows: &[BenchRow], i: f64) -> impl Iterator<Item = &BenchRow> {
    rows.iter().filter(move |r| (r.current_a - i).abs() < 1e-6)
}

/// One current's two-parameter values: `(T0+, C+, T0-, C-, C0)`.
fn two_parameter_at(rows: &[BenchRow], i: f64) -> [f64; 5] {
    let vmax = at_current(rows, i).fold(0.0f64, |m, r| m.max(r.v_mps.abs()));
    let mut split = [0.1 * vmax, -0.1 * vmax];
    let mut p = [0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..3 {
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            let (a, b): (Vec<Vec<f64>>, Vec<f64>) = at_current(rows, i)
                .filter(|r| sign * r.v_mps > sign * split[side])
                .map(|r| (vec![1.0, r.v_mps], r.force_n))
                .unzip();
            let x = solve(&a, &b, 2);
            p[2 * side] = x[0];
            p[2 * side + 1] = x[1];
        }
        let (a, b): (Vec<Vec<f64>>, Vec<f64>) = at_current(rows, i)
            .filter(|r| r.v_mps < split[0] && r.v_mps > split[1] && r.v_mps != 0.0)
            .map(|r| (vec![r.v_mps], r.force_n))
            .unzip();
        p[4] = solve(&a, &b, 1)[0];
        // where the branches meet: T0 + C v = C0 v
        for (side, k) in [(0, 0), (1, 2)] {
            let gap = p[4] - p[k + 1];
            if gap > 0.0 {
                split[side] = p[k] / gap;
            }
        }
    }
    p
}

/// `two-parameter` from the records, per current.
fn fit_two_parameter(name: &str, rows: &[BenchRow], currents: &[f64]) -> Fitted {
    let mut held = 0;
    let mut cols = [(); 4].map(|_| Vec::new());
    let mut c0: f64 = 0.0;
    for &i in currents {
        let p = two_parameter_at(rows, i);
        for (k, col) in cols.iter_mut().enumerate() {
            // friction of rebound >= 0, of compression <= 0; every coefficient >= 0
            let limit = if k == 2 { p[k].min(0.0) } else { p[k].max(0.0) };
            held += (limit != p[k]) as usize;
            col.push(limit);
        }
        c0 = c0.max(p[4]);
    }
    for col in cols.iter_mut() {
        held += hold_non_decreasing_magnitude(col);
    }
    let c_max = cols[1].iter().chain(&cols[3]).fold(0.0f64, |m, c| m.max(*c));
    // the steep branch must be steeper than every C: where the records cannot tell it (no
    // friction, no steep branch) it is put at ten times the largest C, where it changes nothing
    if c0 <= c_max {
        c0 = 10.0 * c_max.max(1.0);
    }
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let toml = format!(
        "name = \"{name}\"\ntype = \"two-parameter\"\n\
         description = \"fitted by honker damper fit\"\nc0_nspm = {c0:?}\n\
         current_a = [{}]\nt0_rebound_n = [{}]\nc_rebound_nspm = [{}]\n\
         t0_compression_n = [{}]\nc_compression_nspm = [{}]\n",
        list(currents),
        list(&cols[0]),
        list(&cols[1]),
        list(&cols[2]),
        list(&cols[3])
    );
    Fitted { toml, csv: None, held }
}

/// Hold each value's magnitude at least the one before it; how many were held.
fn hold_non_decreasing_magnitude(col: &mut [f64]) -> usize {
    let mut held = 0;
    for k in 1..col.len() {
        if col[k].abs() < col[k - 1].abs() {
            col[k] = col[k - 1];
            held += 1;
        }
    }
    held
}

/// Bingham's `(fc_a N, fc_b N/A, c_a N s/m, c_b N s/m/A)` by least squares over every record.
pub(crate) fn bingham_coefficients(rows: &[BenchRow]) -> [f64; 4] {
    let (a, b): (Vec<Vec<f64>>, Vec<f64>) = rows
        .iter()
        .filter(|r| r.v_mps.abs() > 1e-4)
        .map(|r| {
            let s = r.v_mps.signum();
            (vec![s, r.current_a * s, r.v_mps, r.current_a * r.v_mps], r.force_n)
        })
        .collect();
    let x = solve(&a, &b, 4);
    [x[0], x[1], x[2], x[3]]
}

/// `bingham` from every record at once.
fn fit_bingham(name: &str, rows: &[BenchRow], currents: &[f64]) -> Fitted {
    let x = bingham_coefficients(rows);
    let held = x.iter().filter(|v| **v < 0.0).count();
    let x = x.map(|v| v.max(0.0));
    let max_i = currents.last().copied().unwrap_or(2.0).max(1e-3);
    let toml = format!(
        "name = \"{name}\"\ntype = \"bingham\"\ndescription = \"fitted by honker damper fit\"\n\
         fc_a_n = {:?}\nfc_b_n_per_a = {:?}\nc_a_nspm = {:?}\nc_b_nspm_per_a = {:?}\nmax_current_a = {max_i:?}\n",
        x[0], x[1], x[2], x[3]
    );
    Fitted { toml, csv: None, held }
}

/// `map` from the records: per current, the force at evenly spread velocities.
fn fit_map(name: &str, csv_name: &str, rows: &[BenchRow], currents: &[f64]) -> Fitted {
    // the velocities every current reaches both ways
    let reach = currents
        .iter()
        .map(|&i| {
            let (lo, hi) = at_current(rows, i)
                .fold((0.0f64, 0.0f64), |(a, b), r| (a.min(r.v_mps), b.max(r.v_mps)));
            hi.min(-lo)
        })
        .fold(f64::MAX, f64::min);
    let nodes: Vec<f64> = (-10..=10).map(|k| reach * 0.95 * k as f64 / 10.0).collect();
    let h = nodes[1] - nodes[0];
    let mut held = 0;
    let mut table: Vec<Vec<f64>> = Vec::new();
    for &i in currents {
        let row: Vec<f64> = nodes
            .iter()
            .map(|&v| {
                if v == 0.0 {
                    return 0.0;
                }
                let (a, b): (Vec<Vec<f64>>, Vec<f64>) = at_current(rows, i)
                    .filter(|r| (r.v_mps - v).abs() <= h && r.v_mps * v > 0.0)
                    .map(|r| (vec![1.0, r.v_mps - v], r.force_n))
                    .unzip();
                let f = solve(&a, &b, 2)[0];
                // a damper cannot push: a force against its velocity is held at none
                if f * v < 0.0 {
                    held += 1;
                    0.0
                } else {
                    f
                }
            })
            .collect();
        table.push(row);
    }
    for j in 0..nodes.len() {
        let mut col: Vec<f64> = table.iter().map(|r| r[j]).collect();
        held += hold_non_decreasing_magnitude(&mut col);
        table.iter_mut().zip(col).for_each(|(r, x)| r[j] = x);
    }
    let mut csv = format!("{MAP_HEADER}\n");
    for (k, &i) in currents.iter().enumerate() {
        for (j, &v) in nodes.iter().enumerate() {
            csv.push_str(&format!("{v:?},{i:?},{:?}\n", table[k][j]));
        }
    }
    let toml = format!(
        "name = \"{name}\"\ntype = \"map\"\ndescription = \"fitted by honker damper fit\"\n\
         table_csv = \"{csv_name}\"\n"
    );
    Fitted { toml, csv: Some(csv), held }
}

/// What `fit` reports, as `fit.json` holds it.
#[derive(serde::Serialize)]
pub struct FitReport {
    /// The law fitted.
    pub law: String,
    /// The damper file written.
    pub file: String,
    /// RMS force error over RMS measured force on the fitted records, all currents.
    pub fit_rms_rel: f64,
    /// The same on the held-out records, when given.
    pub holdout_rms_rel: Option<f64>,
    /// The fitted records' errors, per current.
    pub fit: ForceError,
    /// The held-out records' errors, per current.
    pub holdout: Option<ForceError>,
    /// Fitted values held at a rule of the law's file.
    pub held_at_a_limit: usize,
    /// A plain word on how well the law describes the records.
    pub verdict: String,
}

/// The RMS error (of the RMS measured force) above which a law is said not to describe the data.
pub const POOR_FIT: f64 = 0.05;

/// Fit `law` to `rows`, write the damper file `out` (and a map's CSV beside it) and `fit.json`
/// beside it, reloading what was written to measure the errors (so the report is the file's).
pub fn fit(
    rows: &[BenchRow],
    law: &str,
    holdout: Option<&[BenchRow]>,
    out: &Path,
) -> Result<FitReport, Error> {
    let currents = currents_of(rows);
    if currents.len() < 2 {
        return Err(Error::Usage(format!(
            "the bench records hold {} current(s): a law of current needs two or more",
            currents.len()
        )));
    }
    if currents.len() > mrd::damper::MAX_TABLE_POINTS
        || currents.iter().any(|i| !(0.0..=2.0).contains(i))
    {
        return Err(Error::Usage(format!(
            "the bench records' currents {currents:?}: at most {} of them, each inside 0..2 A",
            mrd::damper::MAX_TABLE_POINTS
        )));
    }
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("fitted").to_string();
    let csv_name = format!("{stem}.csv");
    let fitted = match law {
        "two-parameter" => fit_two_parameter(&stem, rows, &currents),
        "bingham" => fit_bingham(&stem, rows, &currents),
        "bouc-wen" => crate::app::damper_bouc_wen::fit(&stem, rows, &currents)?,
        "map" => fit_map(&stem, &csv_name, rows, &currents),
        other => {
            return Err(Error::Usage(format!(
                "--law: `{other}` is not one of {}",
                FIT_LAWS.join(", ")
            )))
        }
    };
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    // a fit that breaks its file's rules fails here, before anything is written (a map's file
    // reads its table from disk: the table is checked on its own)
    let failed = |e: fieldcheck::FieldError| Error::Failed(format!("the fitted {law} law: {e}"));
    match &fitted.csv {
        Some(csv) => drop(mrd::damper::map_from_csv(&csv_name, csv, 0.0).map_err(failed)?),
        None => drop(DamperFile::parse(out, &fitted.toml).map_err(failed)?),
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::Output(format!("{}: {e}", dir.display())))?;
    let write = |p: &Path, text: &str| {
        std::fs::write(p, text).map_err(|e| Error::Output(format!("{}: {e}", p.display())))
    };
    if let Some(csv) = &fitted.csv {
        write(&dir.join(&csv_name), csv)?;
    }
    write(out, &fitted.toml)?;
    let written = DamperFile::load(out)?;
    let fit_err = force_error(&written.law, rows);
    let hold_err = holdout.map(|h| force_error(&written.law, h));
    let worst = hold_err.as_ref().map_or(fit_err.rms_rel, |h| h.rms_rel.max(fit_err.rms_rel));
    let verdict = if worst <= POOR_FIT {
        format!("the {law} law describes these records: {:.1} % RMS force error", 100.0 * worst)
    } else {
        format!(
            "the {law} law does not describe these records well: it leaves {:.1} % RMS force error \
             (above {:.0} %)",
            100.0 * worst,
            100.0 * POOR_FIT
        )
    };
    let report = FitReport {
        law: law.to_string(),
        file: out.display().to_string(),
        fit_rms_rel: fit_err.rms_rel,
        holdout_rms_rel: hold_err.as_ref().map(|h| h.rms_rel),
        fit: fit_err,
        holdout: hold_err,
        held_at_a_limit: fitted.held,
        verdict,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| Error::Output(e.to_string()))?;
    write(&dir.join("fit.json"), &json)?;
    Ok(report)
}

/// The report as a table: per current the RMS error (of the RMS measured force) and the largest
/// error, fitted and held out.
pub fn print_report(r: &FitReport) {
    println!("current A   fit RMS %  fit peak N   hold-out RMS %  hold-out peak N");
    for (i, rel, peak) in &r.fit.per_current {
        // (a current the held-out records lack shows none)
        let hold =
            r.holdout.as_ref().and_then(|h| h.per_current.iter().find(|p| (p.0 - i).abs() < 1e-6));
        let (hr, hp) = hold.map_or(("-".into(), "-".into()), |h| {
            (format!("{:.2}", 100.0 * h.1), format!("{:.1}", h.2))
        });
        println!("{i:>9.3}  {:>9.2}  {peak:>10.1}  {hr:>15}  {hp:>15}", 100.0 * rel);
    }
    let hold = r.holdout_rms_rel.map_or("-".into(), |h| format!("{:.2} %", 100.0 * h));
    println!("all        {:>7.2} %  hold-out {hold}", 100.0 * r.fit_rms_rel);
    if r.held_at_a_limit > 0 {
        println!(
            "{} fitted value(s) held at a rule of the law's file (a sign, or rising with current)",
            r.held_at_a_limit
        );
    }
    println!("{}", r.verdict);
}
