//! `honker bound`: the best admissible damper command found with the whole road known, an upper
//! bound on the semi-active optimum.
//!
//! The optimal-control problem: the decision variables are each damper's commanded coil current,
//! held over blocks of at most [`BLOCK_S`] for the whole run, inside the damper's current range
//! (so every force lies in the allowed set Omega(v) at every step); the dynamics are the scenario's
//! reference model (its exact step, the tyres' lift-off included), the damper law at the true
//! damper velocity and the coil lag, stepped by the same run loop as `honker run`; the objective
//! is mean W after `settle_s`. Its gradient is exact: the adjoint of the run's steps (the exact
//! step's matrices, the damper law's partial derivatives and the lag), backwards once per
//! evaluation; at a step in which a tyre leaves or meets the road it is the step's starting
//! contact configuration's.
//!
//! Optimiser: PANOC of `optimization_engine` (L-BFGS directions on the forward-backward envelope,
//! projection on the box of currents): a maintained pure-Rust solver for smooth costs on simple
//! sets, built for embedded MPC, so that the same crate serves the receding-horizon controller.
//! Starts: the passive-equivalent command (the current that gives the stock damper's force at
//! each step of the stock run, averaged over each block) and the best shipped controller's own
//! commands (`clipped-lq` or `mpc`, the lower W). Every point the solver evaluates is clamped to
//! the box and the lowest W met is kept.
//!
//! What it is: any admissible command gives an upper bound on the lowest mean W these dampers
//! allow; this is the best one found. No sound lower bound is known (the problem is not convex),
//! so none is reported. The figure is reproduced by replaying `commands.csv` through
//! `honker run --controller replay --commands`. The active LQ figure beside it is what an
//! active suspension of any force does with 0.5 s of preview: a reference, not a bound.

use std::cell::RefCell;
use std::sync::Arc;

use mrd::control::lq::{design::NX, road_increment, ActiveLq};
use mrd::control::CommandSeries;
use mrd::damper::{AnyDamper, DamperLaw, FieldLag};
use mrd::metrics::{RideMetrics, RideSample, RideSummary};

use crate::input::scenario::Scenario;
use crate::model::params::VehicleParams;
use crate::model::plant::{Plant, PlantTruth, Road};
use crate::model::reference::ReferenceModel;
use crate::model::sim::Runner;
use crate::Error;

/// The longest hold of a command, s.
pub const BLOCK_S: f64 = 0.005;

/// The most steps a bound optimises over (the run's trajectory is kept for the adjoint: some
/// 300 bytes a step, 600 MB at this limit).
pub const MAX_STEPS: u64 = 2_000_000;

/// The active LQ law's weight on force: small, an actuator of any force (a thirtieth of
/// `clipped-lq`'s default).
pub const ACTIVE_FORCE_WEIGHT: f64 = 1e-3;

/// How the bound searches.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundOptions {
    /// Longest hold of a command, s (at most [`BLOCK_S`] by default; a whole number of steps).
    pub block_s: f64,
    /// Solver iterations from each start.
    pub iterations: usize,
    /// A command series to start a third search from (`--start FILE`), with its name.
    pub start: Option<(String, Arc<CommandSeries>)>,
}

impl Default for BoundOptions {
    fn default() -> Self {
        Self { block_s: BLOCK_S, iterations: 800, start: None }
    }
}

/// The most solver iterations a start may take (each one some runs of the whole window).
pub const MAX_ITERATIONS: usize = 100_000;

impl BoundOptions {
    /// Refuse a search of no iterations, or of more than [`MAX_ITERATIONS`].
    pub fn check(&self) -> Result<(), Error> {
        if !(1..=MAX_ITERATIONS).contains(&self.iterations) {
            return Err(Error::Usage(format!(
                "--iterations: must be from 1 to {MAX_ITERATIONS}, found {}",
                self.iterations
            )));
        }
        Ok(())
    }
}

/// One start of the search.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Start {
    /// Where it started (`passive-equivalent`, or the controller whose commands it took).
    pub start: String,
    /// Mean W of the starting command, replayed.
    pub w_mean_start: f64,
    /// Mean W of the best command found from it.
    pub w_mean: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Runs evaluated (forward; each gradient adds one backward pass).
    pub evaluations: usize,
}

/// The bound of a scenario.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Bound {
    /// Scenario name.
    pub scenario: String,
    /// What the figure is.
    pub what: &'static str,
    /// Mean W of the best admissible command found, replayed through the run loop: an upper
    /// bound on the lowest mean W the dampers allow.
    pub optimum_upper_w_mean: f64,
    /// A lower bound on it, where one is known (none is).
    pub optimum_lower_w_mean: Option<f64>,
    /// Hold of each command, s.
    pub block_s: f64,
    /// Decision variables (blocks times four corners).
    pub variables: usize,
    /// Each start's search.
    pub starts: Vec<Start>,
    /// The ride metrics of the best command, replayed.
    pub ride: RideSummary,
    /// Mean W of the active LQ law (any force, no coil lag, 0.5 s preview): a reference, not
    /// a bound.
    pub active_lq_w_mean: f64,
    /// The best command (written to `commands.csv`).
    #[serde(skip)]
    pub commands: CommandSeries,
}

/// What [`Bound::what`] says.
pub const WHAT: &str = "the best admissible command found with the whole road known: an upper \
                        bound on the optimum (no lower bound is known)";

/// The reference model, keeping the state and contact at the start of every step.
struct Recording {
    inner: ReferenceModel,
    x: Vec<[f64; 14]>,
    off: Vec<[bool; 4]>,
}

impl Plant for Recording {
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn truth(&self) -> PlantTruth {
        self.inner.truth()
    }
    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        let mut x = [0.0; 14];
        x[..7].copy_from_slice(&self.inner.q());
        x[7..].copy_from_slice(&self.inner.qd());
        self.x.push(x);
        self.off.push(self.inner.tyres_off());
        self.inner.step(damper_n, dt)
    }
    fn prepare(&mut self, dt: f64) {
        self.inner.prepare(dt)
    }
}

/// A run under a command, kept for its adjoint.
struct Trajectory {
    x: Vec<[f64; 14]>,
    off: Vec<[bool; 4]>,
    v_mps: Vec<[f64; 4]>,
    current_a: Vec<[f64; 4]>,
    dn_n: Vec<[f64; 4]>,
    w: Vec<f64>,
    /// Whether each step's W is in the mean (after `settle_s`).
    counted: Vec<bool>,
    w_mean: f64,
}

/// One exact step's matrices as the adjoint reads them: the columns of `Phi` and of `G_T`.
struct StepColumns {
    phi: [[f64; 14]; 14],
    damper: [[f64; 14]; 4],
}

/// The optimal-control problem of one scenario.
pub struct Problem {
    /// The scenario whose run is optimised.
    s: Scenario,
    /// The vehicle simulated (the scenario's `[plant]` departures applied).
    p: VehicleParams,
    /// The road under the wheels.
    road: Road,
    /// Each corner's damper law (FL FR RL RR).
    laws: [AnyDamper; 4],
    /// The lag's factor `1 - exp(-dt / tau)` per corner (1 without a lag).
    alpha: [f64; 4],
    /// Each corner's coil current range, A (lowest, highest).
    range: [[f64; 2]; 4],
    /// The dampers' forces against their laws (`plant.damper_force_scale`).
    force_scale: f64,
    block_steps: usize,
    blocks: usize,
    steps: usize,
    /// The exact step of each contact configuration (bit `j` for tyre `j` off).
    columns: Vec<StepColumns>,
    springs: [[f64; 7]; 4],
    tyres: [[f64; 7]; 4],
    /// The exact steps the forward runs share.
    exact_steps: std::sync::Arc<crate::model::reference::ExactSteps>,
}

fn contact(off: &[bool; 4]) -> usize {
    off.iter().enumerate().map(|(j, &o)| (o as usize) << j).sum()
}

impl Problem {
    /// The problem of scenario `s` on vehicle `p`, commands held `block_s` (s) at most.
    pub fn new(s: &Scenario, p: &VehicleParams, block_s: f64) -> Result<Self, Error> {
        let steps = s.steps();
        if steps > MAX_STEPS {
            return Err(Error::Usage(format!(
                "{}: `duration_s`: the bound keeps every step of the run ({steps} steps; at \
                 most {MAX_STEPS}): give a shorter window with --set duration_s=...",
                s.source
            )));
        }
        if !(block_s.is_finite() && block_s > 0.0) {
            return Err(Error::Usage(format!(
                "--block-ms: a hold must be a positive time, found {} ms",
                block_s * 1e3
            )));
        }
        if s.plant.command_delay_s > 0.0 {
            return Err(Error::Usage(format!(
                "{}: `plant.command_delay_s`: the bound plans the currents the coils get, which \
                 a delay only shifts: set it to 0",
                s.source
            )));
        }
        // the vehicle simulated (the scenario's `[plant]`), as `honker run` simulates it
        let p = &s.plant.vehicle(p);
        let block_steps = ((block_s / s.dt_s) * (1.0 + 1e-9)).floor().max(1.0) as usize;
        let replay = mrd::control::Replay::new(CommandSeries::uniform(0.0, vec![[0.0; 4]]));
        let laws = mrd::suspension::corner_laws(&s.dampers[0], &s.dampers[1], &replay);
        if let Some(i) = laws.iter().position(AnyDamper::has_memory) {
            return Err(Error::Usage(format!(
                "{}: `dampers`: the bound needs a damper law without internal state; the {} \
                 corner's ({}) has hysteresis",
                s.source,
                mrd::control::CORNER_NAMES[i],
                s.damper_names[i / 2]
            )));
        }
        let alpha = [0, 1, 2, 3].map(|i| {
            let mut lag = FieldLag::new(s.lag_tau_s, s.lag && !laws[i].is_passive());
            lag.reset(0.0);
            // the factor the lag applies to a unit command from zero
            lag.step(1.0, s.dt_s)
        });
        let range = [0, 1, 2, 3].map(|i| laws[i].current_range());
        let road = crate::model::road_for(s, p)?;
        let model = ReferenceModel::new(*p, road.clone(), [s.seat_x_m, s.seat_y_m]);
        let (springs, tyres) = model.corner_rows();
        let steps = steps as usize;
        let columns = (0..16)
            .map(|c| step_columns(&model, s.dt_s, &[0, 1, 2, 3].map(|j| c >> j & 1 == 1)))
            .collect();
        Ok(Self {
            s: s.clone(),
            p: *p,
            road,
            laws,
            alpha,
            range,
            force_scale: s.plant.damper_force_scale,
            block_steps,
            blocks: steps.div_ceil(block_steps),
            steps,
            columns,
            springs,
            tyres,
            exact_steps: crate::model::reference::ExactSteps::shared(),
        })
    }

    /// Decision variables: four a block, block after block.
    pub fn variables(&self) -> usize {
        4 * self.blocks
    }

    /// Hold of each command, s.
    pub fn block_s(&self) -> f64 {
        self.block_steps as f64 * self.s.dt_s
    }

    /// The commands `u` (A, four a block) as a command series.
    pub fn series(&self, u: &[f64]) -> CommandSeries {
        let c = u.chunks_exact(4).map(|b| [b[0], b[1], b[2], b[3]]).collect();
        CommandSeries {
            t_s: (0..self.blocks).map(|j| (j * self.block_steps) as f64 * self.s.dt_s).collect(),
            current_a: c,
        }
    }

    /// The scenario with `u` to replay.
    pub fn replay_scenario(&self, u: &[f64]) -> Scenario {
        let mut s = self.s.clone();
        s.commands = Some(Arc::new(self.series(u)));
        s
    }

    /// `u` inside the current ranges.
    fn clamp(&self, u: &mut [f64]) {
        for (k, x) in u.iter_mut().enumerate() {
            let [lo, hi] = self.range[k % 4];
            *x = if x.is_finite() { x.clamp(lo, hi) } else { lo };
        }
    }

    /// The run under commands `u` (inside the ranges), as `honker run --controller replay` makes
    /// it, kept step by step.
    fn forward(&self, u: &[f64]) -> Result<Trajectory, Error> {
        let s = self.replay_scenario(u);
        let ctrl = crate::app::jobs::make_controller("replay", &s, &self.p)?;
        let plant = Recording {
            inner: ReferenceModel::new(self.p, self.road.clone(), [s.seat_x_m, s.seat_y_m])
                .with_integrator(s.reference_integrator)
                .with_exact_steps(self.exact_steps.clone()),
            x: Vec::with_capacity(self.steps),
            off: Vec::with_capacity(self.steps),
        };
        let mut r = Runner::new(plant, &self.p, &s, ctrl, "reference");
        let n = self.steps;
        let mut t = Trajectory {
            x: Vec::new(),
            off: Vec::new(),
            v_mps: Vec::with_capacity(n),
            current_a: Vec::with_capacity(n),
            dn_n: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
            counted: Vec::with_capacity(n),
            w_mean: 0.0,
        };
        for _ in 0..n {
            let row = r.step();
            t.v_mps.push(row.v_mps);
            t.current_a.push(row.current_a);
            t.dn_n.push(row.dn_n);
            t.w.push(row.w);
            t.counted.push(row.t_s + 1e-12 >= s.settle_s);
        }
        t.w_mean = r.ride().w_mean;
        t.x = std::mem::take(&mut r.plant.x);
        t.off = std::mem::take(&mut r.plant.off);
        Ok(t)
    }

    /// d(mean W)/du by the adjoint of the run `t` (the gradient, four a block).
    fn gradient(&self, t: &Trajectory, grad: &mut [f64]) {
        let cols = &self.columns;
        let n = t.counted.iter().filter(|&&c| c).count().max(1) as f64;
        let q_st = self.p.q_st_n();
        let (kt, ct) = (self.p.tyre_rate_npm, self.p.tyre_damping_nspm);
        grad.fill(0.0);
        let mut lam = [0.0; 14];
        let mut nu = [0.0; 4];
        for k in (0..self.steps).rev() {
            let m = &cols[contact(&t.off[k])];
            let mut next = [0.0; 14];
            for (c, col) in m.phi.iter().enumerate() {
                next[c] = dot(col, &lam);
            }
            let b = k / self.block_steps;
            for i in 0..4 {
                let mu = dot(&m.damper[i], &lam);
                let (fv, fi) = self.laws[i].force_partials(t.v_mps[k][i], t.current_a[k][i]);
                let (fv, fi) = (fv * self.force_scale, fi * self.force_scale);
                let a = mu * fv;
                for q in 0..7 {
                    next[7 + q] += a * self.springs[i][q];
                }
                nu[i] = mu * fi + (1.0 - self.alpha[i]) * nu[i];
                grad[4 * b + i] += self.alpha[i] * nu[i];
            }
            if t.counted[k] && t.w[k] > 0.0 {
                for j in (0..4).filter(|&j| !t.off[k][j]) {
                    // dN_j = -(k_t H_j q + c_t H_j q' - road)
                    let coef = t.dn_n[k][j] / (q_st * q_st * t.w[k] * n);
                    for q in 0..7 {
                        next[q] -= coef * kt[j] * self.tyres[j][q];
                        next[7 + q] -= coef * ct[j] * self.tyres[j][q];
                    }
                }
            }
            lam = next;
        }
    }

    /// Mean W under `u` (clamped to the ranges first) and, with `grad`, its gradient there.
    pub fn evaluate(&self, u: &[f64], grad: Option<&mut [f64]>) -> Result<f64, Error> {
        let mut uc = u.to_vec();
        self.clamp(&mut uc);
        let t = self.forward(&uc)?;
        if let Some(g) = grad {
            self.gradient(&t, g);
        }
        Ok(t.w_mean)
    }

    /// The cost the solver sees: mean W inside the ranges, continued outside them to first
    /// order from the nearest point inside (so that it is smooth across the ranges' ends), with
    /// its gradient when asked; and mean W at that nearest point with the point.
    fn extended(&self, u: &[f64], grad: Option<&mut [f64]>) -> Result<(f64, f64, Vec<f64>), Error> {
        let mut uc = u.to_vec();
        self.clamp(&mut uc);
        let outside = uc != u;
        let mut own = if grad.is_none() && outside { vec![0.0; u.len()] } else { Vec::new() };
        let g: Option<&mut [f64]> = match grad {
            Some(g) => Some(g),
            None if outside => Some(&mut own),
            None => None,
        };
        let t = self.forward(&uc)?;
        let mut cost = t.w_mean;
        if let Some(g) = g {
            self.gradient(&t, g);
            if outside {
                cost += g.iter().zip(u.iter().zip(&uc)).map(|(g, (a, b))| g * (a - b)).sum::<f64>();
            }
        }
        Ok((cost, t.w_mean, uc))
    }

    /// The command that gives, block by block, the mean of the currents `current_a` (A, one a
    /// step, FL FR RL RR), inside the ranges.
    fn blocks_of(&self, current_a: &[[f64; 4]]) -> Vec<f64> {
        let mut u = vec![0.0; self.variables()];
        for b in 0..self.blocks {
            let from = b * self.block_steps;
            let to = ((b + 1) * self.block_steps).min(current_a.len());
            for i in 0..4 {
                let seg = &current_a[from.min(to)..to];
                u[4 * b + i] = if seg.is_empty() {
                    self.range[i][0]
                } else {
                    seg.iter().map(|c| c[i]).sum::<f64>() / seg.len() as f64
                };
            }
        }
        self.clamp(&mut u);
        u
    }

    /// A command series (a file's) on this problem's holds: each step's current as `replay`
    /// plays it, averaged over each hold.
    pub fn commands_of_series(&self, series: &CommandSeries) -> Vec<f64> {
        let mut row = 0;
        let per_step: Vec<[f64; 4]> = (0..self.steps)
            .map(|k| {
                let t = k as f64 * self.s.dt_s;
                while row + 1 < series.t_s.len() && series.t_s[row + 1] <= t + 0.5 * self.s.dt_s {
                    row += 1;
                }
                series.current_a[row]
            })
            .collect();
        self.blocks_of(&per_step)
    }

    /// The passive-equivalent command: at each step of the stock damper's run, the current of
    /// this corner's damper that gives the stock force at that velocity (its nearest in
    /// Omega), averaged over each block.
    pub fn passive_equivalent(&self) -> Result<Vec<f64>, Error> {
        let (rows, _) = self.rows_of("passive")?;
        let c = self.s.controller.passive_c_nspm;
        let mut hold = [0.0; 4];
        let per_step: Vec<[f64; 4]> = rows
            .iter()
            .map(|r| {
                for i in 0..4 {
                    let v = r.v_mps[i];
                    hold[i] = self.laws[i].current_for(v, c * v, hold[i]);
                }
                hold
            })
            .collect();
        Ok(self.blocks_of(&per_step))
    }

    /// A controller's own commands (its commanded currents, undone from the lag's effective
    /// ones), averaged over each block, and its mean W.
    pub fn commands_of(&self, controller: &str) -> Result<(Vec<f64>, f64), Error> {
        let (rows, w_mean) = self.rows_of(controller)?;
        let mut last = [0, 1, 2, 3].map(|i| self.laws[i].fail_safe_current());
        let commanded: Vec<[f64; 4]> = rows
            .iter()
            .map(|r| {
                let mut c = [0.0; 4];
                for i in 0..4 {
                    let a = self.alpha[i];
                    c[i] = (r.current_a[i] - (1.0 - a) * last[i]) / a;
                    last[i] = r.current_a[i];
                }
                c
            })
            .collect();
        Ok((self.blocks_of(&commanded), w_mean))
    }

    /// `controller`'s run of the scenario as `honker run` makes it: every step's row, mean W.
    fn rows_of(&self, controller: &str) -> Result<(Vec<crate::model::sim::Row>, f64), Error> {
        let mut mem = crate::model::sim::MemoryRecorder::new(1);
        let sum = crate::app::jobs::run(
            &self.s,
            controller,
            "reference",
            crate::app::jobs::RunOptions::default().memory(&mut mem),
        )?;
        Ok((mem.rows, sum.ride.w_mean))
    }

    /// PANOC from `u0` for `iterations` iterations; `progress` is told the iterations done. The
    /// best command met (inside the ranges) and its search.
    pub fn search(
        &self,
        name: &str,
        u0: &[f64],
        iterations: usize,
        progress: &mut dyn FnMut(u64),
    ) -> Result<(Vec<f64>, Start), Error> {
        use optimization_engine::{
            constraints::Rectangle, panoc, Problem as OpProblem, SolverError,
        };
        let n = self.variables();
        let lo: Vec<f64> = (0..n).map(|k| self.range[k % 4][0]).collect();
        let hi: Vec<f64> = (0..n).map(|k| self.range[k % 4][1]).collect();
        let w0 = self.evaluate(u0, None)?;
        // (the cost scaled to 1 at the start: the solver's tolerances are then relative)
        let scale = 1.0 / w0.max(1e-12);
        struct Best {
            w: f64,
            u: Vec<f64>,
            evaluations: usize,
            gradients: usize,
            error: Option<Error>,
        }
        let best =
            RefCell::new(Best { w: w0, u: u0.to_vec(), evaluations: 1, gradients: 0, error: None });
        let progress = RefCell::new(progress);
        let eval = |u: &[f64], g: Option<&mut [f64]>| -> Result<f64, SolverError> {
            let with_gradient = g.is_some();
            let r = self.extended(u, g);
            let mut b = best.borrow_mut();
            b.evaluations += 1;
            // (the solver takes one gradient an iteration: the iterations done so far)
            b.gradients += with_gradient as usize;
            (progress.borrow_mut())(b.gradients.min(iterations) as u64);
            match r {
                Ok((cost, w, uc)) if cost.is_finite() && w.is_finite() => {
                    if w < b.w {
                        b.w = w;
                        b.u = uc;
                    }
                    Ok(cost * scale)
                }
                Ok(_) => Err(SolverError::NotFiniteComputation("mean W")),
                Err(e) => {
                    b.error = Some(e);
                    Err(SolverError::Cost("run"))
                }
            }
        };
        let cost = |u: &[f64], c: &mut f64| -> Result<(), SolverError> {
            *c = eval(u, None)?;
            Ok(())
        };
        let grad = |u: &[f64], g: &mut [f64]| -> Result<(), SolverError> {
            eval(u, Some(g))?;
            for x in g.iter_mut() {
                *x *= scale;
            }
            Ok(())
        };
        let bounds = Rectangle::new(Some(&lo), Some(&hi));
        let problem = OpProblem::new(&bounds, grad, cost);
        let mut cache = panoc::PANOCCache::new(n, 1e-9, LBFGS_MEMORY);
        let mut solver = panoc::PANOCOptimizer::new(problem, &mut cache).with_max_iter(iterations);
        let mut u = u0.to_vec();
        let status = solver.solve(&mut u);
        let b = best.into_inner();
        if let Some(e) = b.error {
            return Err(e);
        }
        let iterations = status.map_or(b.gradients.min(iterations), |s| s.iterations());
        Ok((
            b.u,
            Start {
                start: name.to_string(),
                w_mean_start: w0,
                w_mean: b.w,
                iterations,
                evaluations: b.evaluations,
            },
        ))
    }
}

/// The exact step's columns of `model` for step `dt` (s) with the tyres `off` the road.
fn step_columns(model: &ReferenceModel, dt: f64, off: &[bool; 4]) -> StepColumns {
    let m = model.linear_step(dt, off);
    let mut sc = StepColumns { phi: [[0.0; 14]; 14], damper: [[0.0; 14]; 4] };
    for r in 0..14 {
        for k in 0..14 {
            sc.phi[k][r] = m[(r, k)];
        }
        for i in 0..4 {
            sc.damper[i][r] = m[(r, 14 + i)];
        }
    }
    sc
}

fn dot(a: &[f64; 14], b: &[f64; 14]) -> f64 {
    let mut s = 0.0;
    for k in 0..14 {
        s += a[k] * b[k];
    }
    s
}

/// The pairs of L-BFGS memory the solver keeps.
const LBFGS_MEMORY: usize = 20;

/// The work [`bound_reporting`] does for `s` as its progress counts it, in steps: a run's steps
/// for each run besides the searches (the starts' own runs of passive, clipped-lq and mpc, the
/// replay, the active law), and for each iteration of the two searches (an iteration is a
/// forward and a backward pass, and one or two more runs in its line search).
pub fn most_steps(s: &Scenario, opts: &BoundOptions) -> u64 {
    let starts = 2 + opts.start.is_some() as u64;
    (5 + starts * opts.iterations as u64) * s.steps()
}

/// The bound of `s`: the searches from both starts side by side, the best replayed.
pub fn bound(s: &Scenario, p: &VehicleParams, opts: &BoundOptions) -> Result<Bound, Error> {
    bound_reporting(s, p, opts, &crate::app::progress::Progress::quiet())
}

/// [`bound`], its steps added to `bar` (made for [`most_steps`]; shortened to what was done).
pub fn bound_reporting(
    s: &Scenario,
    p: &VehicleParams,
    opts: &BoundOptions,
    bar: &crate::app::progress::Progress,
) -> Result<Bound, Error> {
    opts.check()?;
    let problem = Problem::new(s, p, opts.block_s)?;
    let steps = s.steps();
    let passive_eq = problem.passive_equivalent()?;
    let (lq, lq_w) = problem.commands_of("clipped-lq")?;
    let (mpc, mpc_w) = problem.commands_of("mpc")?;
    bar.inc(3 * steps);
    let (best_name, best_ctrl) = if mpc_w < lq_w { ("mpc", mpc) } else { ("clipped-lq", lq) };
    let mut starts =
        vec![("passive-equivalent".to_string(), passive_eq), (best_name.to_string(), best_ctrl)];
    if let Some((name, series)) = &opts.start {
        starts.push((name.clone(), problem.commands_of_series(series)));
    }
    use rayon::prelude::*;
    let found = starts
        .par_iter()
        .map(|(name, u0)| {
            let mut told = bar.share();
            problem.search(name, u0, opts.iterations, &mut |e| told(e * steps))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    // (a search that converged before its last iteration did less than the bar allowed for)
    let undone: u64 =
        found.iter().map(|r| opts.iterations.saturating_sub(r.1.iterations) as u64).sum();
    bar.shorten(undone * steps);
    // the lowest W, the first start on a tie
    let (u, _) = found
        .iter()
        .reduce(|a, b| if b.1.w_mean < a.1.w_mean { b } else { a })
        .expect("two starts at least");
    let replay_s = problem.replay_scenario(u);
    let replayed = crate::app::jobs::summary(&replay_s, "replay", "reference")?;
    bar.inc(steps);
    let active = active(s, p, 0.5, &mut bar.share())?;
    Ok(Bound {
        scenario: s.name.clone(),
        what: WHAT,
        optimum_upper_w_mean: replayed.ride.w_mean,
        optimum_lower_w_mean: None,
        block_s: problem.block_s(),
        variables: problem.variables(),
        commands: problem.series(u),
        starts: found.iter().map(|f| f.1.clone()).collect(),
        ride: replayed.ride,
        active_lq_w_mean: active.w_mean,
    })
}

fn design_state(m: &ReferenceModel, road: &Road, p: &VehicleParams) -> [f64; NX] {
    let (z, _) = road.at(m.time_s(), p);
    let mut x = [0.0; NX];
    x[..7].copy_from_slice(&m.q());
    x[7..14].copy_from_slice(&m.qd());
    x[14..].copy_from_slice(&z);
    x
}

/// The road under the four wheels at the next `n + 1` steps from a time on (m), one new sample
/// a step: a ring kept twice over, so that the samples in order are always one slice. Made
/// [`RoadAhead::with_increments`], it keeps the road increments `z_{k+1} - a z_k` the same way,
/// each formed once.
struct RoadAhead {
    ring: Vec<[f64; 4]>,
    /// At `k`, the increment from the height at `k` to the next (empty without increments).
    increments: Vec<[f64; 4]>,
    a_road: f64,
    /// Where the window starts.
    head: usize,
    dt_s: f64,
    /// Steps the window spans after its first sample (its length less one).
    n: usize,
    /// Steps advanced since the window started at `start_s` (the next sample's time is
    /// `start_s + (advanced + n + 1) dt`, not a sum of steps).
    advanced: u64,
    start_s: f64,
}

impl RoadAhead {
    fn new(road: &Road, p: &VehicleParams, t0_s: f64, dt_s: f64, n: usize) -> Self {
        let len = n + 1;
        let mut ring = vec![[0.0; 4]; 2 * len];
        for j in 0..len {
            let z = road.at(t0_s + j as f64 * dt_s, p).0;
            ring[j] = z;
            ring[j + len] = z;
        }
        Self {
            ring,
            increments: Vec::new(),
            a_road: 0.0,
            head: 0,
            dt_s,
            n,
            advanced: 0,
            start_s: t0_s,
        }
    }

    /// [`RoadAhead::new`], keeping the increments `z_{k+1} - a z_k` too.
    fn with_increments(
        road: &Road,
        p: &VehicleParams,
        t0_s: f64,
        dt_s: f64,
        n: usize,
        a_road: f64,
    ) -> Self {
        let mut r = Self::new(road, p, t0_s, dt_s, n);
        let len = n + 1;
        r.a_road = a_road;
        r.increments = vec![[0.0; 4]; 2 * len];
        for k in 0..n {
            r.set_increment(k);
        }
        r
    }

    /// The increment from the height at `k` (of the ring's first copy) to the next one.
    fn set_increment(&mut self, k: usize) {
        let len = self.n + 1;
        let d = road_increment(&self.ring[k + 1], &self.ring[k], self.a_road);
        self.increments[k % len] = d;
        self.increments[k % len + len] = d;
    }

    /// The road now and at each of the next `n` steps.
    #[cfg(test)]
    fn window(&self) -> &[[f64; 4]] {
        &self.ring[self.head..self.head + self.n + 1]
    }

    /// The increments of [`Self::window`]'s heights, `n` of them.
    fn increments(&self) -> &[[f64; 4]] {
        &self.increments[self.head..self.head + self.n]
    }

    /// One step on: the oldest sample dropped, the next one past the end added.
    fn advance(&mut self, road: &Road, p: &VehicleParams) {
        let len = self.n + 1;
        self.advanced += 1;
        let t = self.start_s + (self.advanced + self.n as u64) as f64 * self.dt_s;
        let z = road.at(t, p).0;
        self.ring[self.head] = z;
        self.ring[self.head + len] = z;
        if !self.increments.is_empty() {
            // from the window's last height (just before the new one) to the new one
            self.set_increment((self.head + len - 1) % len);
        }
        self.head = (self.head + 1) % len;
    }
}

/// The active LQ law's run: the reference model driven by the law's forces (any size and sign, no
/// coil lag) with `preview_s` (s) of the road ahead, and its ride metrics.
pub fn active(
    s: &Scenario,
    p: &VehicleParams,
    preview_s: f64,
    progress: &mut dyn FnMut(u64),
) -> Result<RideSummary, Error> {
    let mut s = s.clone();
    // the law sees the truth: sensor noise and injected faults are not its business
    s.noise = Default::default();
    s.controller.lq.force_weight = ACTIVE_FORCE_WEIGHT;
    let road = crate::model::road_for(&s, p)?;
    // the law designed on the nominal vehicle, the plant the scenario's `[plant]`
    let plant_p = s.plant.vehicle(p);
    let mut plant = ReferenceModel::new(plant_p, road.clone(), [s.seat_x_m, s.seat_y_m])
        .with_integrator(s.reference_integrator);
    let mut lq = s.controller.lq;
    lq.vehicle = *p;
    let n = (preview_s / s.dt_s).round() as usize;
    let law = ActiveLq::new(&lq, n).map_err(|e| Error::Failed(e.to_string()))?;
    let mut metrics =
        RideMetrics::new(plant_p.q_st_n(), plant_p.static_tyre_load_n(), s.settle_s, s.dt_s);
    // the road under the wheels now and over the next n steps
    let mut ahead = RoadAhead::with_increments(&road, p, 0.0, s.dt_s, n, law.a_road());
    let steps = s.steps();
    for k in 0..steps {
        let t = plant.time_s();
        let truth = plant.truth();
        let x = design_state(&plant, &road, p);
        let force = law.force_n(&x, ahead.increments());
        metrics.push(&RideSample {
            t_s: t,
            dn_n: truth.dn_n,
            dn_hat_n: truth.dn_n,
            seat_accel_mps2: truth.seat_point_accel_mps2,
            travel_m: truth.spring_deflection_m(),
            airborne: truth.airborne,
        });
        plant.step(&force, s.dt_s);
        ahead.advance(&road, p);
        if (k + 1) % crate::model::sim::BATCH as u64 == 0 || k + 1 == steps {
            progress(k + 1);
        }
    }
    Ok(metrics.summary())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The road ahead, one sample added a step, is the road at each of the window's times as
    /// `Road::at` gives it, read afresh (the times `t0 + k dt` formed, not summed), and its
    /// increments are `z_{j+1} - a z_j` of those heights: to the bit on the rig's sine, from its
    /// first window through several turns of the ring. (A sine of its own: 3.1 Hz, phases a
    /// radian apart.)
    #[test]
    fn the_road_ahead_is_the_road_at_its_times() {
        let p = VehicleParams::default();
        let omega = 2.0 * std::f64::consts::PI * 3.1;
        let road = Road::sine(0.04, omega, [0.0, 1.0, 2.0, 3.0], 0.25);
        let (t0, dt, n, a) = (0.25, 0.0005, 7, 0.987_654_321);
        let mut ahead = RoadAhead::with_increments(&road, &p, t0, dt, n, a);
        for k in 0..30u64 {
            let z: Vec<[f64; 4]> =
                (0..=n as u64).map(|j| road.at(t0 + (k + j) as f64 * dt, &p).0).collect();
            assert_eq!(ahead.window(), &z[..], "after {k} steps");
            let d: Vec<[f64; 4]> =
                z.windows(2).map(|w| [0, 1, 2, 3].map(|i| w[1][i] - a * w[0][i])).collect();
            assert_eq!(ahead.increments(), &d[..], "increments after {k} steps");
            ahead.advance(&road, &p);
        }
    }
}

#[cfg(test)]
mod gradient_tests {
    use super::*;

    /// offroad-1 with paper-sim dampers, its keys set as `--set` would.
    fn scenario(sets: &[(&str, toml::Value)]) -> Scenario {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let sets: Vec<(String, toml::Value)> =
            sets.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
        Scenario::load_with(root.join("assets/scenarios/offroad-1-paper-sim.toml"), &sets).unwrap()
    }

    /// The adjoint's gradient of mean W against central differences of whole runs, on offroad-1
    /// with paper-sim dampers and the coil lag (7 s: the road starts after its 20 m run-in at
    /// 4.8 s, W counted from 5.5 s), at a command inside the ranges: one decision variable in
    /// 7 within 1e-5 of the largest component. The largest gap measured is 9e-7 of it: the
    /// differences' own error, largest where a damper's velocity changes sign inside the
    /// difference's step (the law's kink between rebound and compression).
    #[test]
    fn the_gradient_is_the_runs_derivative() {
        let s = scenario(&[
            ("duration_s", toml::Value::Float(7.0)),
            ("settle_s", toml::Value::Float(5.5)),
        ]);
        let p = crate::app::jobs::vehicle_params(&s).unwrap();
        let problem = Problem::new(&s, &p, BLOCK_S).unwrap();
        let n = problem.variables();
        let u: Vec<f64> = (0..n).map(|k| 0.3 + 1.4 * ((k * 7919) % 97) as f64 / 97.0).collect();
        let mut g = vec![0.0; n];
        problem.evaluate(&u, Some(&mut g)).unwrap();
        let big = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(big > 0.0, "a zero gradient");
        let h = 1e-6;
        let mut worst = 0.0f64;
        for k in (0..n).step_by(7) {
            let (mut a, mut b) = (u.clone(), u.clone());
            a[k] += h;
            b[k] -= h;
            let fd = (problem.evaluate(&a, None).unwrap() - problem.evaluate(&b, None).unwrap())
                / (2.0 * h);
            worst = worst.max((fd - g[k]).abs() / big);
            assert!(
                (fd - g[k]).abs() <= 1e-5 * big,
                "variable {k}: adjoint {:e}, differences {fd:e} (largest component {big:e})",
                g[k]
            );
        }
        eprintln!("largest gap to the differences: {worst:e} of the largest component {big:e}");
    }
}
