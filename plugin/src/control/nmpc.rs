//! `nmpc`: nonlinear model-predictive control of the MR dampers' currents.
//!
//! Every plan step (`step_steps` physics steps, 5 ms by default) the controller takes the state
//! estimate of `clipped-lq`'s Kalman filter and plans the four coil currents over its horizon:
//! the design model discretised at the plan step, the damper law at each predicted damper
//! velocity (so every predicted force lies in the allowed set Omega(v) of that step), the coil
//! lag, and the road under the wheels over the horizon (the front axle's from a look-ahead
//! sensor where the vehicle has one, else held at its estimate; the rear axle's from the front's
//! a wheelbase earlier). The objective is the predicted mean W, as `honker bound`'s. It is
//! solved by PANOC (`optimization_engine`) on the box of currents with the gradient by the
//! adjoint of the prediction, a few iterations a plan, warm started from the last plan shifted
//! by a step; the first step's currents are commanded.

use std::collections::VecDeque;
use std::sync::Mutex;

use optimization_engine::{constraints::Rectangle, panoc, Problem, SolverError};

use super::lq::design::{DesignModel, NX, ZETA};
use super::lq::{LqConfig, ModelFront};
use super::{Command, Controller, Dampers, Demand, Demands, Sensors, CORNERS};
use crate::damper::{AnyDamper, DamperLaw};

/// Options of `nmpc`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmpcConfig {
    /// The vehicle, step, lag, speed and sensors it is designed for (`clipped-lq`'s).
    pub lq: LqConfig,
    /// Physics steps per plan step (the plan's hold and its model's step).
    pub step_steps: usize,
    /// Horizon, s (with a look-ahead sensor, at least the sensor's reach, up to 1.5 s).
    pub horizon_s: f64,
    /// Solver iterations a plan.
    pub iterations: usize,
}

impl Default for NmpcConfig {
    fn default() -> Self {
        Self { lq: LqConfig::default(), step_steps: 20, horizon_s: 0.3, iterations: 2 }
    }
}

/// The longest step of the prediction, s: 66 450 N s/m held over it on half a 100 kg axle
/// gives c h / m = 1.3 (explicit damping is unstable past 2).
const MODEL_STEP_S: f64 = 0.001;

/// The prediction's fixed parts.
struct Prediction {
    /// `x_{k+1} = phi x_k + gamma T_k` rows.
    phi: Vec<[f64; NX]>,
    /// Columns of `gamma` (per N of each corner's force).
    gamma: [[f64; NX]; CORNERS],
    /// `dN = c_dn x` rows.
    c_dn: [[f64; NX]; CORNERS],
    /// Damper velocity rows on `q'`.
    hd: [[f64; 7]; CORNERS],
    /// The lag's factor over a model step.
    alpha: f64,
    /// Model steps in the horizon.
    n: usize,
    /// Model steps a plan step holds.
    per: usize,
    /// Physics steps a model step spans.
    model_steps: usize,
    q_st_n: f64,
}

/// One plan's inputs and scratch.
struct Scratch {
    x0: [f64; NX],
    i0: [f64; CORNERS],
    /// Road heights under the four wheels at each plan step 0..=n, m.
    road: Vec<[f64; CORNERS]>,
    dampers: [AnyDamper; CORNERS],
    xs: Vec<[f64; NX]>,
    v: Vec<[f64; CORNERS]>,
    cur: Vec<[f64; CORNERS]>,
    dn: Vec<[f64; CORNERS]>,
    w: Vec<f64>,
}

/// The scratch, whoever held it last (a plan never panics holding it).
fn lock(m: &Mutex<Scratch>) -> std::sync::MutexGuard<'_, Scratch> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The `nmpc` controller.
pub struct Nmpc {
    cfg: NmpcConfig,
    front: ModelFront,
    pred: Prediction,
    scratch: Mutex<Scratch>,
    plan: Vec<f64>,
    /// The solver's iterate (kept, so that a plan allocates nothing).
    work: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    cache: panoc::PANOCCache<f64>,
    /// Physics steps since the last plan.
    since: usize,
    /// The currents held until the next plan, A.
    held: [f64; CORNERS],
    /// Front road estimates of the last `rear_delay` physics steps, oldest first, m.
    past: VecDeque<[f64; 2]>,
    /// Look-ahead readings still ahead of the front wheels, oldest first, m.
    ahead: VecDeque<[f64; 2]>,
    rear_delay: usize,
    ahead_steps: usize,
    /// Plans whose solver failed (the last plan shifted was held instead).
    failures: u64,
}

impl std::fmt::Debug for Nmpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Nmpc").field("cfg", &self.cfg).finish()
    }
}

impl Nmpc {
    /// Design for `cfg`: the estimator and the prediction model at the plan step.
    pub fn new(cfg: NmpcConfig) -> Result<Self, crate::Error> {
        cfg.lq.check()?;
        if cfg.step_steps == 0 || cfg.iterations == 0 {
            return Err("nmpc: `nmpc_step_steps` and `nmpc_iterations` must be at least 1".into());
        }
        let lq = &cfg.lq;
        // The prediction's step: short enough that the largest damping is stable over it held
        // explicitly (c h / m below 2 on an axle's side), and a whole part of the plan step.
        let model_steps = (1..=cfg.step_steps)
            .rev()
            .find(|m| cfg.step_steps.is_multiple_of(*m) && *m as f64 * lq.dt_s <= MODEL_STEP_S)
            .unwrap_or(1);
        let per = cfg.step_steps / model_steps;
        let h = lq.dt_s * model_steps as f64;
        let look_s = if lq.look_ahead_m > 0.0 { lq.look_ahead_m / lq.speed_mps } else { 0.0 };
        let horizon_s = cfg.horizon_s.max(look_s.min(1.5));
        let blocks = ((horizon_s / (h * per as f64)).round() as usize).max(1);
        let n = blocks * per;
        let design = DesignModel::new(&lq.vehicle, lq.dt_s, lq.speed_mps, lq.road_cutoff_cpm);
        let front = ModelFront::new(lq, &design)?;
        let model = DesignModel::new(&lq.vehicle, h, lq.speed_mps, lq.road_cutoff_cpm);
        let mut phi = vec![[0.0; NX]; NX];
        let mut gamma = [[0.0; NX]; CORNERS];
        let mut c_dn = [[0.0; NX]; CORNERS];
        for r in 0..NX {
            for k in 0..NX {
                phi[r][k] = model.phi[(r, k)];
            }
            for i in 0..CORNERS {
                gamma[i][r] = model.gamma[(r, i)];
            }
        }
        for (j, row) in c_dn.iter_mut().enumerate() {
            for k in 0..NX {
                row[k] = model.c_dn[(j, k)];
            }
        }
        let hd = lq.vehicle.linear().spring_rows;
        let alpha = if lq.lag_tau_s > 0.0 { 1.0 - (-h / lq.lag_tau_s).exp() } else { 1.0 };
        let rear_delay = super::lq::rear_delay_steps(lq);
        let ahead_steps = if lq.look_ahead_m > 0.0 {
            (lq.look_ahead_m / (lq.speed_mps * lq.dt_s)).round() as usize
        } else {
            0
        };
        let stock = AnyDamper::stock();
        let scratch = Scratch {
            x0: [0.0; NX],
            i0: [0.0; CORNERS],
            road: vec![[0.0; CORNERS]; n + 1],
            dampers: [0; CORNERS].map(|_| stock.clone()),
            xs: vec![[0.0; NX]; n + 1],
            v: vec![[0.0; CORNERS]; n],
            cur: vec![[0.0; CORNERS]; n],
            dn: vec![[0.0; CORNERS]; n + 1],
            w: vec![0.0; n + 1],
        };
        Ok(Self {
            cfg,
            front,
            pred: Prediction {
                phi,
                gamma,
                c_dn,
                hd,
                alpha,
                n,
                per,
                model_steps,
                q_st_n: lq.vehicle.q_st_n(),
            },
            scratch: Mutex::new(scratch),
            plan: vec![0.0; 4 * blocks],
            work: vec![0.0; 4 * blocks],
            lo: vec![0.0; 4 * blocks],
            hi: vec![2.0; 4 * blocks],
            cache: panoc::PANOCCache::new(4 * blocks, 1e-6, 10),
            since: usize::MAX,
            held: [0.0; CORNERS],
            past: VecDeque::with_capacity(rear_delay + 1),
            ahead: VecDeque::with_capacity(ahead_steps + 1),
            rear_delay,
            ahead_steps,
            failures: 0,
        })
    }

    /// Plan steps in the horizon.
    pub fn horizon_steps(&self) -> usize {
        self.pred.n / self.pred.per
    }

    /// The front road (m) `j` physics steps from now (`j >= 1`): the look-ahead reading for
    /// that step where there is one, else the estimate now.
    fn front_at(&self, j: usize, now: [f64; 2]) -> [f64; 2] {
        if self.ahead_steps > 0 && j <= self.ahead_steps {
            // `ahead`'s last reading is for `ahead_steps` steps from now
            let back = self.ahead_steps - j;
            if back < self.ahead.len() {
                return self.ahead[self.ahead.len() - 1 - back];
            }
        }
        now
    }

    /// The road under the four wheels at each plan step from now.
    fn predict_road(&self, now: [f64; 2], road: &mut [[f64; CORNERS]]) {
        let m = self.pred.model_steps;
        for (i, z) in road.iter_mut().enumerate() {
            let j = i * m;
            let f = if j == 0 { now } else { self.front_at(j, now) };
            // the rear wheels: the front's road `rear_delay` steps before
            let r = if j >= self.rear_delay {
                if j == self.rear_delay {
                    now
                } else {
                    self.front_at(j - self.rear_delay, now)
                }
            } else {
                let back = self.rear_delay - j;
                if back <= self.past.len() && back > 0 {
                    self.past[self.past.len() - back]
                } else {
                    now
                }
            };
            *z = [f[0], f[1], r[0], r[1]];
        }
    }

    /// Mean predicted W of the currents `u` (four a plan step) and, with `grad`, its gradient.
    fn evaluate(pred: &Prediction, sc: &mut Scratch, u: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let n = pred.n;
        let mut x = sc.x0;
        x[ZETA..].copy_from_slice(&sc.road[0]);
        let mut cur = sc.i0;
        let mut total = 0.0;
        for i in 0..n {
            sc.xs[i] = x;
            let mut t = [0.0; CORNERS];
            for c in 0..CORNERS {
                cur[c] += pred.alpha * (u[4 * (i / pred.per) + c] - cur[c]);
                let v: f64 = (0..7).map(|q| pred.hd[c][q] * x[7 + q]).sum();
                sc.v[i][c] = v;
                sc.cur[i][c] = cur[c];
                t[c] = sc.dampers[c].force(v, cur[c]);
            }
            let mut next = [0.0; NX];
            for (r, row) in pred.phi.iter().enumerate() {
                let mut s = 0.0;
                for k in 0..NX {
                    s += row[k] * x[k];
                }
                for c in 0..CORNERS {
                    s += pred.gamma[c][r] * t[c];
                }
                next[r] = s;
            }
            next[ZETA..].copy_from_slice(&sc.road[i + 1]);
            x = next;
            let mut sq = 0.0;
            for j in 0..CORNERS {
                let d: f64 = (0..NX).map(|k| pred.c_dn[j][k] * x[k]).sum();
                sc.dn[i + 1][j] = d;
                sq += d * d;
            }
            sc.w[i + 1] = sq.sqrt() / pred.q_st_n;
            total += sc.w[i + 1];
        }
        sc.xs[n] = x;
        let mean = total / n as f64;
        let Some(g) = grad else { return mean };
        g.fill(0.0);
        let mut lam = [0.0; NX];
        let mut nu = [0.0; CORNERS];
        for i in (0..n).rev() {
            // d(mean W)/d x_{i+1}: its W, then the road entries cut (the road is given)
            let w = sc.w[i + 1];
            if w > 0.0 {
                for j in 0..CORNERS {
                    let coef = sc.dn[i + 1][j] / (pred.q_st_n * pred.q_st_n * w * n as f64);
                    for k in 0..NX {
                        lam[k] += coef * pred.c_dn[j][k];
                    }
                }
            }
            for l in lam[ZETA..].iter_mut() {
                *l = 0.0;
            }
            let mut prev = [0.0; NX];
            for (r, row) in pred.phi.iter().enumerate() {
                for k in 0..NX {
                    prev[k] += row[k] * lam[r];
                }
            }
            for c in 0..CORNERS {
                let mu: f64 = (0..NX).map(|r| pred.gamma[c][r] * lam[r]).sum();
                let (fv, fi) = sc.dampers[c].force_partials(sc.v[i][c], sc.cur[i][c]);
                for q in 0..7 {
                    prev[7 + q] += mu * fv * pred.hd[c][q];
                }
                nu[c] = mu * fi + (1.0 - pred.alpha) * nu[c];
                g[4 * (i / pred.per) + c] += pred.alpha * nu[c];
            }
            lam = prev;
        }
        mean
    }

    /// A new plan from the estimate `x` (design-model state) and the effective currents `i0` (A).
    fn replan(&mut self, x: &[f64; NX], i0: [f64; CORNERS], dampers: &[AnyDamper; CORNERS]) {
        let now = [x[ZETA], x[ZETA + 1]];
        {
            let mut sc = lock(&self.scratch);
            sc.x0 = *x;
            sc.i0 = i0;
            sc.dampers = dampers.clone();
            let mut road = std::mem::take(&mut sc.road);
            self.predict_road(now, &mut road);
            sc.road = road;
        }
        for (k, (lo, hi)) in self.lo.iter_mut().zip(self.hi.iter_mut()).enumerate() {
            [*lo, *hi] = dampers[k % 4].current_range();
        }
        // warm start: the last plan a step on, its last step repeated
        let n = self.plan.len();
        if self.since != usize::MAX && n >= 8 {
            self.plan.rotate_left(4);
            let last = [self.plan[n - 8], self.plan[n - 7], self.plan[n - 6], self.plan[n - 5]];
            self.plan[n - 4..].copy_from_slice(&last);
        } else if self.since == usize::MAX {
            for (k, u) in self.plan.iter_mut().enumerate() {
                *u = i0[k % 4];
            }
        }
        let pred = &self.pred;
        let scratch = &self.scratch;
        let cost = |u: &[f64], c: &mut f64| -> Result<(), SolverError> {
            *c = Self::evaluate(pred, &mut lock(scratch), u, None);
            if c.is_finite() {
                Ok(())
            } else {
                Err(SolverError::NotFiniteComputation("predicted W"))
            }
        };
        let gradient = |u: &[f64], g: &mut [f64]| -> Result<(), SolverError> {
            Self::evaluate(pred, &mut lock(scratch), u, Some(g));
            Ok(())
        };
        let bounds = Rectangle::new(Some(&self.lo), Some(&self.hi));
        let problem = Problem::new(&bounds, gradient, cost);
        let u = &mut self.work;
        u.copy_from_slice(&self.plan);
        let solved = panoc::PANOCOptimizer::new(problem, &mut self.cache)
            .with_max_iter(self.cfg.iterations)
            .solve(u);
        match solved {
            Ok(_) if u.iter().all(|x| x.is_finite()) => {
                for (k, x) in u.iter_mut().enumerate() {
                    *x = x.clamp(self.lo[k], self.hi[k]);
                }
                std::mem::swap(&mut self.plan, &mut self.work);
            }
            _ => {
                if self.failures == 0 {
                    log::warn!(
                        "nmpc: a plan's solver failed (a prediction that is not finite): the last \
                         plan is held, a step on"
                    );
                }
                self.failures += 1;
            }
        }
        self.held = [self.plan[0], self.plan[1], self.plan[2], self.plan[3]];
    }
}

impl Controller for Nmpc {
    fn name(&self) -> &str {
        "nmpc"
    }

    fn demand(&mut self, s: &Sensors, dampers: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        let _ = self.front.sense(s);
        let x = *self.front.estimator.state();
        if let Some(z) = s.road_ahead_m.filter(|z| z.iter().all(|v| v.is_finite())) {
            if self.ahead.len() == self.ahead_steps {
                self.ahead.pop_front();
            }
            if self.ahead_steps > 0 {
                self.ahead.push_back(z);
            }
        }
        if self.since >= self.cfg.step_steps {
            let i0 = self.front.applied_current_a();
            self.replan(&x, i0, dampers);
            self.since = 0;
        }
        self.since += 1;
        if self.past.len() == self.rear_delay.max(1) {
            self.past.pop_front();
        }
        self.past.push_back([x[ZETA], x[ZETA + 1]]);
        *out = self.held.map(Demand::Current);
    }

    fn applied(&mut self, s: &Sensors, dampers: &Dampers, out: &Command) {
        self.front.applied(s, dampers, out);
    }

    fn tyre_load_estimate_n(&self) -> Option<[f64; CORNERS]> {
        self.front.tyre_load_estimate_n()
    }

    fn reset(&mut self) {
        self.front.reset();
        self.since = usize::MAX;
        self.past.clear();
        self.ahead.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damper::DamperFile;

    /// An `nmpc` of `horizon_s` with paper-sim dampers, its prediction set up from a state
    /// heaving and pitching at 0.2 m/s and 0.1 rad/s over a road 1 cm up at the front wheels.
    fn case(horizon_s: f64, iterations: usize) -> (Nmpc, [AnyDamper; CORNERS]) {
        let cfg = NmpcConfig { horizon_s, iterations, ..NmpcConfig::default() };
        let mut c = Nmpc::new(cfg).unwrap();
        let law = DamperFile::named_or_file("paper-sim").unwrap().law;
        let dampers = [0; CORNERS].map(|_| law.clone());
        let mut x = [0.0; NX];
        x[7] = 0.2;
        x[9] = 0.1;
        x[ZETA] = 0.01;
        x[ZETA + 1] = 0.01;
        {
            let mut sc = lock(&c.scratch);
            sc.x0 = x;
            sc.i0 = [0.5; CORNERS];
            sc.dampers = dampers.clone();
            let road = [[0.01, 0.01, 0.0, 0.0]; 1];
            for z in sc.road.iter_mut() {
                *z = road[0];
            }
        }
        c.since = 0;
        (c, dampers)
    }

    /// The prediction's gradient (the adjoint) against central differences of the predicted
    /// mean W, every variable of a 0.1 s plan: within 1e-5 of the largest component (the
    /// differences' own error at a step of 1e-6 A is some 1e-8 of it away from the law's kink).
    #[test]
    fn the_plans_gradient_is_its_cost_derivative() {
        let (c, _) = case(0.1, 2);
        let n = c.plan.len();
        let u: Vec<f64> = (0..n).map(|k| 0.2 + 1.6 * ((k * 37) % 11) as f64 / 11.0).collect();
        let mut g = vec![0.0; n];
        let mut sc = lock(&c.scratch);
        Nmpc::evaluate(&c.pred, &mut sc, &u, Some(&mut g));
        let big = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(big > 0.0);
        for k in 0..n {
            let (mut a, mut b) = (u.clone(), u.clone());
            a[k] += 1e-6;
            b[k] -= 1e-6;
            let fd = (Nmpc::evaluate(&c.pred, &mut sc, &a, None)
                - Nmpc::evaluate(&c.pred, &mut sc, &b, None))
                / 2e-6;
            assert!(
                (fd - g[k]).abs() <= 1e-5 * big,
                "variable {k}: adjoint {:e}, differences {fd:e} (largest {big:e})",
                g[k]
            );
        }
    }

    /// A plan of one step (four currents) against brute force: the solver's first move costs no
    /// more than the best of a 0.1 A grid over every corner's range (21^4 plans) plus 0.2 % of
    /// it, the grid's own coarseness near a smooth minimum.
    #[test]
    fn a_one_step_plan_matches_brute_force() {
        let (mut c, dampers) = case(0.01, 200);
        assert_eq!(c.plan.len(), 4, "one plan step");
        let x = lock(&c.scratch).x0;
        let i0 = lock(&c.scratch).i0;
        // the road the plan sees: what `replan` predicts from the estimate (held)
        c.replan(&x, i0, &dampers);
        let mut sc = lock(&c.scratch);
        let found = Nmpc::evaluate(&c.pred, &mut sc, &c.plan, None);
        let (mut best, mut worst) = (f64::INFINITY, 0.0f64);
        let grid: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
        for &a in &grid {
            for &b in &grid {
                for &d in &grid {
                    for &e in &grid {
                        let w = Nmpc::evaluate(&c.pred, &mut sc, &[a, b, d, e], None);
                        best = best.min(w);
                        worst = worst.max(w);
                    }
                }
            }
        }
        assert!(worst > 1.01 * best, "a flat case: {best} to {worst}");
        assert!(
            found <= best * 1.002,
            "solver's plan {:?}: W {found}, the grid's best {best}",
            c.plan
        );
    }
}
