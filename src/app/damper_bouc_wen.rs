//! `honker damper fit --law bouc-wen`: the modified Bouc-Wen law of Spencer et al. (1997) fitted
//! to bench records by Levenberg-Marquardt on the force simulated along them.

use std::sync::atomic::{AtomicUsize, Ordering};

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use mrd::damper::{AnyDamper, BoucWen, BoucWenParams};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};
use rayon::prelude::*;

use crate::app::damper_cmd::{forces_along, BenchRow};
use crate::app::damper_fit::{bingham_coefficients, Fitted};
use crate::app::progress::Progress;
use crate::Error;

/// Names of the fitted parameters, in the order of the search's vector (each but `x0_m` searched
/// as its logarithm, so that it stays positive).
const NAMES: [&str; 11] = [
    "c0a_nspm",
    "c0b_nspm_per_v",
    "k0_npm",
    "c1a_nspm",
    "c1b_nspm_per_v",
    "k1_npm",
    "alpha_a_npm",
    "alpha_b_npm_per_v",
    "gamma_per_m2",
    "beta_per_m2",
    "x0_m",
];

/// Each searched logarithm's range (of N s/m, N/m, 1/m^2 as its parameter's).
const LOG_RANGE: [(f64, f64); 10] = [
    (0.0, 13.8),  // c0a: 1 .. 1e6 N s/m
    (-7.0, 13.8), // c0b
    (-7.0, 13.8), // k0: up to 1e6 N/m
    (0.0, 16.1),  // c1a: up to 1e7 N s/m
    (-7.0, 16.1), // c1b
    (-7.0, 11.5), // k1: up to 1e5 N/m
    (0.0, 18.4),  // alpha_a: up to 1e8 N/m
    (-7.0, 18.4), // alpha_b
    (0.0, 20.7),  // gamma: up to 1e9 1/m^2
    (-7.0, 20.7), // beta
];

/// The most evaluations of the whole records' force the search makes.
const MOST_EVALUATIONS: usize = 60 * (NAMES.len() + 1);

struct Problem<'a> {
    rows: &'a [BenchRow],
    /// The records' RMS force, N: residuals are relative to it.
    rms_n: f64,
    max_current_a: f64,
    theta: DVector<f64>,
    evaluations: &'a AtomicUsize,
    progress: &'a Progress,
}

impl Problem<'_> {
    fn params(&self, theta: &DVector<f64>) -> BoucWenParams {
        // (each inside what a damper can have: a search step far outside it cannot run away)
        let e = |k: usize| theta[k].clamp(LOG_RANGE[k].0, LOG_RANGE[k].1).exp();
        BoucWenParams {
            c0a_nspm: e(0),
            c0b_nspm_per_v: e(1),
            k0_npm: e(2),
            c1a_nspm: e(3),
            c1b_nspm_per_v: e(4),
            k1_npm: e(5),
            alpha_a_npm: e(6),
            alpha_b_npm_per_v: e(7),
            gamma_per_m2: e(8),
            beta_per_m2: e(9),
            x0_m: theta[10],
            a: 1.0,
            n: 2.0,
            volts_per_amp: 1.0,
            max_current_a: self.max_current_a,
            ..BoucWenParams::default()
        }
    }

    fn residuals_at(&self, theta: &DVector<f64>) -> DVector<f64> {
        let law = AnyDamper::BoucWen(BoucWen::new(self.params(theta)));
        let f = forces_along(&law, self.rows);
        let n = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        self.progress.set_position(n.min(MOST_EVALUATIONS) as u64);
        DVector::from_iterator(
            f.len(),
            f.iter().zip(self.rows).map(|(m, r)| (m - r.force_n) / self.rms_n),
        )
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.theta.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(&self.theta);
        r.iter().all(|x| x.is_finite()).then_some(r)
    }

    /// Forward differences, the columns side by side.
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let base = self.residuals_at(&self.theta);
        let cols: Vec<DVector<f64>> = (0..NAMES.len())
            .into_par_iter()
            .map(|k| {
                let h = 1e-6 * self.theta[k].abs().max(if k == 10 { 1e-2 } else { 1.0 });
                let mut t = self.theta.clone();
                t[k] += h;
                let law = AnyDamper::BoucWen(BoucWen::new(self.params(&t)));
                let f = forces_along(&law, self.rows);
                DVector::from_iterator(
                    f.len(),
                    f.iter()
                        .zip(self.rows)
                        .zip(base.iter())
                        .map(|((m, r), b)| ((m - r.force_n) / self.rms_n - b) / h),
                )
            })
            .collect();
        self.evaluations.fetch_add(NAMES.len(), Ordering::Relaxed);
        let j = DMatrix::from_columns(&cols);
        j.iter().all(|x| x.is_finite()).then_some(j)
    }
}

/// The start: Bingham's friction as the hysteretic force `alpha z` at its largest (`z` reaches
/// `1 / sqrt(gamma + beta)` with `A = 1`, `n = 2`: 5 mm here), Bingham's viscous coefficient as
/// `c0`, a roll-off `c1` ten times it, soft springs.
fn start(rows: &[BenchRow]) -> DVector<f64> {
    let [fc_a, fc_b, c_a, c_b] = bingham_coefficients(rows).map(|x| x.max(1.0));
    let z_max = 0.005;
    let shape = 0.5 / (z_max * z_max);
    let v =
        [c_a, c_b, 1000.0, 10.0 * c_a, 10.0 * c_b, 100.0, fc_a / z_max, fc_b / z_max, shape, shape];
    let mut theta: Vec<f64> = v.iter().map(|x| x.ln()).collect();
    theta.push(0.0);
    DVector::from_vec(theta)
}

/// The most bench rows the Bouc-Wen fit takes: it simulates the records some 600 times, about a
/// minute for this many on two cores.
pub const MAX_ROWS: usize = 200_000;

/// Fit the modified Bouc-Wen law to `rows`; its file's text.
pub fn fit(name: &str, rows: &[BenchRow], currents: &[f64]) -> Result<Fitted, Error> {
    if rows.len() > MAX_ROWS {
        return Err(Error::Usage(format!(
            "--law bouc-wen: {} bench rows, at most {MAX_ROWS} (the fit simulates them some 600 \
             times): fewer strokes, or every other sample",
            rows.len()
        )));
    }
    let rms_n = (rows.iter().map(|r| r.force_n.powi(2)).sum::<f64>() / rows.len() as f64).sqrt();
    if rms_n.is_nan() || rms_n <= 0.0 {
        return Err(Error::Usage("the bench records carry no force: nothing to fit".into()));
    }
    let evaluations = AtomicUsize::new(0);
    let progress = Progress::new(MOST_EVALUATIONS as u64, "evaluations", "fit bouc-wen");
    let problem = Problem {
        rows,
        rms_n,
        max_current_a: currents.last().copied().unwrap_or(2.0).max(1e-3),
        theta: start(rows),
        evaluations: &evaluations,
        progress: &progress,
    };
    let lm = LevenbergMarquardt::new().with_patience(MOST_EVALUATIONS / (NAMES.len() + 1));
    let (done, report) = lm.minimize(problem);
    progress.finish();
    if !report.objective_function.is_finite() {
        return Err(Error::Failed(format!(
            "the bouc-wen fit did not converge ({:?})",
            report.termination
        )));
    }
    let p = done.params(&done.theta);
    let values = [
        p.c0a_nspm,
        p.c0b_nspm_per_v,
        p.k0_npm,
        p.c1a_nspm,
        p.c1b_nspm_per_v,
        p.k1_npm,
        p.alpha_a_npm,
        p.alpha_b_npm_per_v,
        p.gamma_per_m2,
        p.beta_per_m2,
        p.x0_m,
    ];
    let mut toml = format!(
        "name = \"{name}\"\ntype = \"bouc-wen\"\ndescription = \"fitted by honker damper fit\"\n\
         a = 1.0\nn = 2.0\nvolts_per_amp = 1.0\nmax_current_a = {:?}\n",
        p.max_current_a
    );
    for (k, v) in NAMES.iter().zip(values) {
        toml.push_str(&format!("{k} = {v:?}\n"));
    }
    Ok(Fitted { toml, csv: None, held: 0 })
}
