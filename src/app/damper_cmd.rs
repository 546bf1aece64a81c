//! `honker damper`: bring a real damper. `bench` writes synthetic bench records from a damper
//! file, `fit` identifies a law's parameters from bench records and writes a damper file that
//! `honker run` takes, `plot` draws a damper's force against velocity and displacement over the
//! measured points.
//!
//! Bench records are CSV, `t_s,x_m,current_a,force_n` and optionally `v_mps` (damper stroke m and
//! velocity m/s, extension positive; force N, tension positive), rows in time order, one current
//! per stroke or changing between strokes. Without `v_mps` the velocity is taken from the stroke
//! by central differences and a centred five-sample moving average: both zero-phase, so the
//! velocity is not delayed against the force.

use std::path::{Path, PathBuf};

use mrd::damper::{AnyDamper, DamperFile, DamperLaw};
use rand::SeedableRng;
use rand_distr::Distribution;

use crate::app::plots::{self, Series};
use crate::Error;

/// The most rows a bench file may hold (some 50 MB of CSV).
pub const MAX_BENCH_ROWS: usize = 2_000_000;

/// One sample of a bench record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchRow {
    /// Time, s.
    pub t_s: f64,
    /// Damper stroke, m (extension positive).
    pub x_m: f64,
    /// Coil current, A.
    pub current_a: f64,
    /// Measured force, N (tension positive).
    pub force_n: f64,
    /// Damper velocity, m/s (extension positive).
    pub v_mps: f64,
}

/// Read and check a bench file: every column there, every number finite, time increasing, a
/// stroke that moves.
pub fn read_bench(path: &Path) -> Result<Vec<BenchRow>, Error> {
    let file = path.display().to_string();
    let bad = |m: String| Error::Usage(format!("{file}: {m}"));
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    let header = r.headers().map_err(|e| bad(format!("no header: {e}")))?.clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let mut cols = [0usize; 4];
    for (k, name) in ["t_s", "x_m", "current_a", "force_n"].iter().enumerate() {
        cols[k] = col(name).ok_or_else(|| {
            bad(format!("no column `{name}` (want t_s,x_m,current_a,force_n and optionally v_mps)"))
        })?;
    }
    let v_col = col("v_mps");
    let mut rows = Vec::new();
    for (n, rec) in r.records().enumerate() {
        let line = n + 2;
        let rec = rec.map_err(|e| bad(format!("line {line}: {e}")))?;
        let num = |c: usize| -> Result<f64, Error> {
            let s = rec.get(c).unwrap_or("");
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() && x.abs() < 1e9 => Ok(x),
                _ => {
                    Err(bad(format!("line {line}: `{}` is `{s}`, not a finite number", &header[c])))
                }
            }
        };
        let row = BenchRow {
            t_s: num(cols[0])?,
            x_m: num(cols[1])?,
            current_a: num(cols[2])?,
            force_n: num(cols[3])?,
            v_mps: v_col.map(num).transpose()?.unwrap_or(f64::NAN),
        };
        if rows.last().is_some_and(|p: &BenchRow| row.t_s <= p.t_s) {
            return Err(bad(format!(
                "line {line}: `t_s` {} does not follow the row before",
                row.t_s
            )));
        }
        if rows.len() == MAX_BENCH_ROWS {
            return Err(bad(format!("more than {MAX_BENCH_ROWS} rows: split the bench file")));
        }
        rows.push(row);
    }
    if rows.len() < 10 {
        return Err(bad(format!("{} rows: a bench record needs strokes", rows.len())));
    }
    let (lo, hi) = rows.iter().fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r.x_m), b.max(r.x_m)));
    if hi - lo < 1e-6 {
        return Err(bad("`x_m` is constant: the damper never moves".into()));
    }
    if v_col.is_none() {
        velocity_from_stroke(&mut rows);
    }
    Ok(rows)
}

/// The damper velocity from the stroke: central differences, then a centred five-sample moving
/// average against the differences' noise (both zero-phase).
fn velocity_from_stroke(rows: &mut [BenchRow]) {
    let n = rows.len();
    let d: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (rows[b].x_m - rows[a].x_m) / (rows[b].t_s - rows[a].t_s)
        })
        .collect();
    for k in 0..n {
        let (a, b) = (k.saturating_sub(2), (k + 2).min(n - 1));
        rows[k].v_mps = d[a..=b].iter().sum::<f64>() / (b - a + 1) as f64;
    }
}

/// The law's force along the records, its internal state (hysteresis) carried from row to row.
pub fn forces_along(law: &AnyDamper, rows: &[BenchRow]) -> Vec<f64> {
    let mut law = law.clone();
    let mut out = Vec::with_capacity(rows.len());
    for (k, r) in rows.iter().enumerate() {
        out.push(law.force(r.v_mps, r.current_a));
        let dt = rows.get(k + 1).map_or(0.0, |n| n.t_s - r.t_s);
        law.advance(dt, r.v_mps, r.current_a);
    }
    out
}

/// What `honker damper bench` records.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Currents, A: every stroke at each.
    pub currents_a: Vec<f64>,
    /// Stroke amplitudes, m.
    pub amplitudes_m: Vec<f64>,
    /// Stroke frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Whole cycles per stroke.
    pub cycles: usize,
    /// Sample interval, s.
    pub dt_s: f64,
    /// Force noise: its standard deviation over the stroke's RMS force.
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// Synthetic bench records of `law`: a sinusoidal stroke `x = A sin(2 pi f t)` of every amplitude
/// and frequency at every current, one after another, with Gaussian force noise.
pub fn bench(law: &AnyDamper, o: &BenchOptions) -> Result<Vec<BenchRow>, Error> {
    let usage = |m: String| Err(Error::Usage(m));
    let [lo, hi] = law.current_range();
    if o.currents_a.is_empty() || o.currents_a.iter().any(|i| !(lo..=hi).contains(i)) {
        return usage(format!("--currents: each inside the damper's range {lo}..{hi} A"));
    }
    if o.amplitudes_m.is_empty() || o.amplitudes_m.iter().any(|a| !(*a > 0.0 && *a <= 0.5)) {
        return usage("--amplitudes-mm: each above 0 and at most 500 mm".into());
    }
    if o.frequencies_hz.is_empty() || o.frequencies_hz.iter().any(|f| !(*f > 0.0 && *f <= 50.0)) {
        return usage("--frequencies-hz: each above 0 and at most 50 Hz".into());
    }
    if !(o.dt_s >= 1e-5 && o.dt_s <= 0.01) {
        return usage("--dt-ms: from 0.01 to 10 ms".into());
    }
    if !(0.0..=1.0).contains(&o.noise) {
        return usage("--noise: from 0 to 1 (of each stroke's RMS force)".into());
    }
    if !(1..=100).contains(&o.cycles) {
        return usage("--cycles: from 1 to 100".into());
    }
    let per_stroke: f64 = o.frequencies_hz.iter().map(|f| o.cycles as f64 / f / o.dt_s).sum();
    let total = per_stroke * (o.currents_a.len() * o.amplitudes_m.len()) as f64;
    if total > MAX_BENCH_ROWS as f64 {
        return usage(format!(
            "{total:.0} rows: at most {MAX_BENCH_ROWS}; fewer or shorter strokes"
        ));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed);
    let mut law = law.clone();
    let mut rows = Vec::new();
    let mut t0 = 0.0;
    for &i in &o.currents_a {
        for &a in &o.amplitudes_m {
            for &f in &o.frequencies_hz {
                let w = 2.0 * std::f64::consts::PI * f;
                let n = (o.cycles as f64 / f / o.dt_s).round() as usize;
                let from = rows.len();
                for k in 0..n {
                    let t = k as f64 * o.dt_s;
                    let (x, v) = (a * (w * t).sin(), a * w * (w * t).cos());
                    let force_n = law.force(v, i);
                    law.advance(o.dt_s, v, i);
                    rows.push(BenchRow { t_s: t0 + t, x_m: x, current_a: i, force_n, v_mps: v });
                }
                t0 += n as f64 * o.dt_s;
                let rms = (rows[from..].iter().map(|r| r.force_n.powi(2)).sum::<f64>()
                    / n.max(1) as f64)
                    .sqrt();
                if o.noise > 0.0 {
                    let d = rand_distr::Normal::new(0.0, o.noise * rms).expect("a finite spread");
                    rows[from..].iter_mut().for_each(|r| r.force_n += d.sample(&mut rng));
                }
            }
        }
    }
    Ok(rows)
}

/// Bench rows as CSV, numbers in shortest exact decimals.
pub fn bench_csv(rows: &[BenchRow]) -> String {
    let mut s = String::from("t_s,x_m,current_a,force_n,v_mps\n");
    for r in rows {
        s.push_str(&format!("{},{},{},{},{}\n", r.t_s, r.x_m, r.current_a, r.force_n, r.v_mps));
    }
    s
}

/// The currents of the records (each to 1e-6 A), increasing.
pub fn currents_of(rows: &[BenchRow]) -> Vec<f64> {
    let mut c: Vec<f64> = rows.iter().map(|r| (r.current_a * 1e6).round() / 1e6).collect();
    c.sort_by(f64::total_cmp);
    c.dedup();
    c
}

/// How far a law's force is from the measured: RMS error over RMS measured force, overall and
/// per current, and the largest error, N.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ForceError {
    /// RMS force error over RMS measured force, all rows.
    pub rms_rel: f64,
    /// Largest force error, N.
    pub peak_n: f64,
    /// Per current: `(current A, RMS error over RMS measured, largest error N)`.
    pub per_current: Vec<(f64, f64, f64)>,
}

/// The law's error against the records `rows`.
pub fn force_error(law: &AnyDamper, rows: &[BenchRow]) -> ForceError {
    let model = forces_along(law, rows);
    let stats = |keep: &dyn Fn(&BenchRow) -> bool| {
        let (mut e2, mut f2, mut peak) = (0.0, 0.0, 0.0f64);
        for (r, m) in rows.iter().zip(&model).filter(|(r, _)| keep(r)) {
            e2 += (m - r.force_n).powi(2);
            f2 += r.force_n.powi(2);
            peak = peak.max((m - r.force_n).abs());
        }
        ((e2 / f2.max(1e-300)).sqrt(), peak)
    };
    let (rms_rel, peak_n) = stats(&|_| true);
    let per_current = currents_of(rows)
        .into_iter()
        .map(|i| {
            let (rel, peak) = stats(&|r| (r.current_a - i).abs() < 1e-6);
            (i, rel, peak)
        })
        .collect();
    ForceError { rms_rel, peak_n, per_current }
}

type Lines = Vec<Vec<(String, Vec<(f64, f64)>)>>;

/// Named point lists, a panel each, as plotters series.
fn series(groups: &Lines) -> Vec<Vec<Series<'_>>> {
    groups
        .iter()
        .map(|g| g.iter().map(|(l, p)| Series { label: l.clone(), points: p }).collect())
        .collect()
}

/// Draw `law`'s force against velocity and against displacement per current, over the records
/// `bench` when given (else over a 25 mm, 1.5 Hz stroke at the damper's tabulated range), to
/// `out/force_velocity` and `out/force_displacement` (PNG and SVG).
pub fn plot(
    law: &AnyDamper,
    name: &str,
    bench: Option<&[BenchRow]>,
    out: &Path,
) -> Result<Vec<PathBuf>, Error> {
    let own;
    let rows = match bench {
        Some(b) => b,
        None => {
            let [lo, hi] = law.current_range();
            let o = BenchOptions {
                currents_a: (0..5).map(|k| lo + (hi - lo) * k as f64 / 4.0).collect(),
                amplitudes_m: vec![0.025],
                frequencies_hz: vec![1.5],
                cycles: 2,
                dt_s: 0.001,
                noise: 0.0,
                seed: 0,
            };
            own = self::bench(law, &o)?;
            &own
        }
    };
    let currents = currents_of(rows);
    if currents.len() > mrd::damper::MAX_TABLE_POINTS {
        return Err(Error::Usage(format!(
            "--bench: the records hold {} currents; a plot draws at most {} (a panel each)",
            currents.len(),
            mrd::damper::MAX_TABLE_POINTS
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::Output(format!("{}: {e}", out.display())))?;
    let model = forces_along(law, rows);
    // one panel per current: the measured records (when given) and the law along them
    let (mut titles, mut by_v, mut by_x): (Vec<String>, Lines, Lines) = Default::default();
    for i in currents {
        let at: Vec<usize> =
            (0..rows.len()).filter(|&k| (rows[k].current_a - i).abs() < 1e-6).collect();
        let pick = |x: &dyn Fn(&BenchRow) -> f64, y: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            at.iter().map(|&k| (x(&rows[k]), y(k))).collect()
        };
        let (mut v, mut x) = (Vec::new(), Vec::new());
        if bench.is_some() {
            v.push(("measured".to_string(), pick(&|r| r.v_mps, &|k| rows[k].force_n)));
            x.push(("measured".to_string(), pick(&|r| r.x_m * 1e3, &|k| rows[k].force_n)));
        }
        v.push((name.to_string(), pick(&|r| r.v_mps, &|k| model[k])));
        x.push((name.to_string(), pick(&|r| r.x_m * 1e3, &|k| model[k])));
        titles.push(format!("{name} at {i} A"));
        by_v.push(v);
        by_x.push(x);
    }
    let fv = out.join("force_velocity");
    let fx = out.join("force_displacement");
    plots::panels(&fv, &titles, "damper velocity, m/s", "force, N", &series(&by_v))
        .map_err(Error::Output)?;
    plots::panels(&fx, &titles, "damper stroke, mm", "force, N", &series(&by_x))
        .map_err(Error::Output)?;
    Ok(vec![fv.with_extension("png"), fx.with_extension("png")])
}

/// A damper file's name and law (a shipped name or a path).
pub fn load_law(spec: &str) -> Result<(String, AnyDamper), Error> {
    let f = DamperFile::named_or_file(spec)?;
    Ok((f.name, f.law))
}
