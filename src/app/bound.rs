//! `honker bound`: how far the controllers are from what the vehicle's dampers could do.
//!
//! Two figures for a scenario, both with the whole road known in advance and the true state (no
//! estimator, no sensor noise), on the reference model:
//!
//! - **semi-active bound**: the best of receding-horizon control of the MR dampers (the `mpc`
//!   planner, the coil lag in its model, Omega boxes at today's velocities) seeing the true state
//!   and the road under all four wheels over its horizon, the horizon doubled until mean W stops
//!   improving by more than [`CONVERGED`], and, on roads, `clipped-lq` with a perfect look-ahead
//!   sensor (every wheel previewed). It is an achievable figure (a controller that knew
//!   everything would do at least this well), not a proof that none could do better; a
//!   controller's ratio to it says how much a better controller could still win with these
//!   dampers.
//! - **active floor**: the unconstrained LQ law of an active suspension (forces of any sign and
//!   size, no coil lag) with the same knowledge and 0.5 s of preview. The MR dampers cannot reach
//!   it; the gap between it and the semi-active bound is what a better damper could win.

use std::sync::{Arc, Mutex};

use mrd::control::lq::{design::NX, road_increment, ActiveLq, AppliedForces};
use mrd::control::mpc::{omega_box, Planner};
use mrd::control::{apply_demands, healthy_corners, Command, Controller, Demand, Sensors};
use mrd::damper::AnyDamper;
use mrd::metrics::{RideMetrics, RideSample, RideSummary};

use crate::params::VehicleParams;
use crate::plant::{Plant, PlantTruth, Road};
use crate::reference::ReferenceModel;
use crate::scenario::Scenario;
use crate::Error;

/// A horizon doubling that improves mean W by less than this (relative) ends the search.
pub const CONVERGED: f64 = 0.005;

/// Steps per block of the bound's planner (2.5 ms at the usual 0.5 ms step).
const BLOCK_STEPS: usize = 5;

/// The planner's first and longest horizons, blocks (25 ms and 0.8 s at 0.5 ms a step).
const FIRST_HORIZON: usize = 10;
const LAST_HORIZON: usize = 320;

/// The bound's search after its horizons: the force weight a third and three times the
/// scenario's `r0`.
fn force_weights(r0: f64) -> [f64; 2] {
    [r0 / 3.0, r0 * 3.0]
}

/// The active floor's weight on force: small, so that the floor is low (an actuator of any
/// force); a thirtieth of `clipped-lq`'s default.
pub const ACTIVE_FORCE_WEIGHT: f64 = 1e-3;

/// The true design-model state `[q, q', zeta]`, written by the plant, read by the oracle.
type Shared = Arc<Mutex<(f64, [f64; NX])>>;

/// The reference model, telling its true state to whoever shares the cell.
struct TellingPlant {
    inner: ReferenceModel,
    road: Road,
    params: VehicleParams,
    shared: Shared,
}

fn design_state(m: &ReferenceModel, road: &Road, p: &VehicleParams) -> [f64; NX] {
    let (z, _) = road.at(m.time_s(), p);
    let mut x = [0.0; NX];
    x[..7].copy_from_slice(&m.q());
    x[7..14].copy_from_slice(&m.qd());
    x[14..].copy_from_slice(&z);
    x
}

impl Plant for TellingPlant {
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    fn truth(&self) -> PlantTruth {
        let x = design_state(&self.inner, &self.road, &self.params);
        if let Ok(mut s) = self.shared.lock() {
            *s = (self.inner.time_s(), x);
        }
        self.inner.truth()
    }
    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        self.inner.step(damper_n, dt)
    }
    fn prepare(&mut self, dt: f64) {
        self.inner.prepare(dt)
    }
}

/// The semi-active oracle: the `mpc` planner on the true state and the whole road.
struct Clairvoyant {
    shared: Shared,
    planner: Planner,
    applied: AppliedForces,
    road: Road,
    params: VehicleParams,
    horizon: usize,
    /// The road from now to the horizon's end, step by step (made at the first step).
    ahead: Option<RoadAhead>,
    dt_s: f64,
    w: Vec<f64>,
    q_st_n: f64,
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

    /// The time of the window's first sample, s.
    fn t0_s(&self) -> f64 {
        self.start_s + self.advanced as f64 * self.dt_s
    }
}

impl Controller for Clairvoyant {
    fn name(&self) -> &str {
        "clairvoyant"
    }

    fn demand(&mut self, _s: &Sensors, _h: &[bool; 4], _out: &mut [Demand; 4]) {}

    fn step(&mut self, sensors: &Sensors, dampers: &[AnyDamper; 4], out: &mut Command) {
        let (t, x) = *self
            .shared
            .lock()
            .expect("the plant does not panic holding it");
        let s0 = self.applied.regulator_state(&x, self.q_st_n);
        let a = self.planner.a_road();
        let n = self.horizon * BLOCK_STEPS;
        // the road from now on, step by step: made at the first step, then one sample a step on
        // (made afresh should the plant's clock and the window's part by more than a rounding)
        let ahead = match self.ahead.as_mut() {
            Some(r) if (r.t0_s() + r.dt_s - t).abs() <= 1e-9 * r.dt_s.max(t.abs()) => {
                r.advance(&self.road, &self.params);
                r
            }
            _ => self
                .ahead
                .insert(RoadAhead::new(&self.road, &self.params, t, self.dt_s, n)),
        };
        let window = ahead.window();
        for b in 0..self.horizon {
            let d = road_increment(&window[(b + 1) * BLOCK_STEPS], &window[b * BLOCK_STEPS], a);
            self.w[4 * b..4 * b + 4].copy_from_slice(&d);
        }
        let boxes = [0, 1, 2, 3].map(|i| {
            omega_box(
                &dampers[i],
                sensors.corners[i].damper_velocity_mps,
                self.q_st_n,
            )
        });
        let u = self.planner.plan(&s0, &self.w, &boxes);
        let healthy = healthy_corners(sensors);
        let demands = u.map(|f| Demand::Force(f * self.q_st_n));
        apply_demands(sensors, dampers, &healthy, &demands, out);
        self.applied.update(sensors, dampers, out);
    }
}

/// One figure of the bound.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BoundRun {
    /// What it is (`semi-active`, `active`).
    pub kind: String,
    /// Planner horizon, s (the active floor's preview).
    pub horizon_s: f64,
    /// The weight `r` of the commanded force in the cost, per `(u / Q_st)²` against `W²`
    /// (dimensionless; `clipped-lq`'s `force_weight`).
    pub force_weight: f64,
    /// The ride metrics.
    #[serde(flatten)]
    pub ride: RideSummary,
}

/// The bound of a scenario: the semi-active horizons tried (the last the bound), the active floor.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Bound {
    /// Scenario name.
    pub scenario: String,
    /// Mean W of the semi-active bound.
    pub semi_active_w_mean: f64,
    /// Mean W of the active floor.
    pub active_w_mean: f64,
    /// Every run, semi-active horizons first.
    pub runs: Vec<BoundRun>,
}

fn oracle_scenario(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    // The oracle sees the truth; sensor noise and injected faults are not its business.
    s.noise = Default::default();
    s
}

/// The semi-active oracle with a horizon of `horizon` blocks.
pub fn semi_active(
    s: &Scenario,
    p: &VehicleParams,
    horizon: usize,
    force_weight: f64,
    progress: &mut dyn FnMut(u64),
) -> Result<BoundRun, Error> {
    let mut s = oracle_scenario(s);
    s.controller.lq.force_weight = force_weight;
    let road = crate::road_for(&s, p)?;
    let shared: Shared = Arc::new(Mutex::new((0.0, [0.0; NX])));
    let plant = TellingPlant {
        inner: ReferenceModel::new(*p, road.clone(), [s.seat_x_m, s.seat_y_m])
            .with_integrator(s.reference_integrator),
        road: road.clone(),
        params: *p,
        shared: shared.clone(),
    };
    let mut lq = s.controller.lq;
    lq.vehicle = *p;
    let planner = Planner::new(&lq, BLOCK_STEPS, horizon, 4, 1).map_err(Error::Failed)?;
    let mut oracle = Clairvoyant {
        shared,
        planner,
        applied: AppliedForces::new(lq.lag_tau_s),
        road,
        params: *p,
        horizon,
        ahead: None,
        dt_s: s.dt_s,
        w: vec![0.0; 4 * horizon],
        q_st_n: p.q_st_n(),
    };
    let (summary, _) =
        crate::sim::run_with_progress(plant, p, &s, &mut oracle, "reference", None, progress)?;
    Ok(BoundRun {
        kind: "semi-active".into(),
        horizon_s: horizon as f64 * BLOCK_STEPS as f64 * s.dt_s,
        force_weight,
        ride: summary.ride,
    })
}

/// The active floor: the reference model driven by the active LQ law's forces.
pub fn active(
    s: &Scenario,
    p: &VehicleParams,
    preview_s: f64,
    progress: &mut dyn FnMut(u64),
) -> Result<BoundRun, Error> {
    let mut s = oracle_scenario(s);
    s.controller.lq.force_weight = ACTIVE_FORCE_WEIGHT;
    let road = crate::road_for(&s, p)?;
    let mut plant = ReferenceModel::new(*p, road.clone(), [s.seat_x_m, s.seat_y_m])
        .with_integrator(s.reference_integrator);
    let mut lq = s.controller.lq;
    lq.vehicle = *p;
    let n = (preview_s / s.dt_s).round() as usize;
    let law = ActiveLq::new(&lq, n).map_err(Error::Failed)?;
    let mut metrics = RideMetrics::new(p.q_st_n(), p.static_tyre_load_n(), s.settle_s, s.dt_s);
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
        if (k + 1) % crate::sim::BATCH as u64 == 0 || k + 1 == steps {
            progress(k + 1);
        }
    }
    Ok(BoundRun {
        kind: "active".into(),
        horizon_s: preview_s,
        force_weight: ACTIVE_FORCE_WEIGHT,
        ride: metrics.summary(),
    })
}

/// The most runs [`bound`] makes for `s` (it makes fewer when its horizons converge early):
/// every horizon, the two force weights, on roads the look-ahead `clipped-lq`, the active floor.
pub fn most_runs(s: &Scenario) -> u64 {
    let horizons = (LAST_HORIZON / FIRST_HORIZON).ilog2() as u64 + 1;
    let road = matches!(s.excitation, crate::scenario::Excitation::Road { .. });
    horizons + force_weights(1.0).len() as u64 + road as u64 + 1
}

/// The bound: semi-active horizons from 25 ms, doubled until mean W improves by less than
/// [`CONVERGED`] (at most 0.8 s); at the last horizon, the force weight a third and three times
/// the scenario's; the lowest mean W of these. Then the active floor with 0.5 s of preview.
pub fn bound(s: &Scenario, p: &VehicleParams) -> Result<Bound, Error> {
    bound_reporting(s, p, &crate::progress::Progress::quiet())
}

/// The bound's runs after its horizon search, which need nothing of each other.
enum Tail {
    /// The semi-active oracle at the best horizon (blocks) with another force weight.
    ForceWeight(usize, f64),
    /// `clipped-lq` with a perfect look-ahead sensor, on a road driven at this speed (m/s).
    LookAhead(f64),
    /// The active floor.
    Active,
}

/// [`bound`], each run's steps added to `bar` (made to allow for [`most_runs`] runs; it is
/// shortened by the horizons the search did not need). Each horizon decides whether the next is
/// run: with more than one thread the next goes beside it and is dropped if the search ends
/// first; the runs after the search go side by side on the thread pool. [`Bound::runs`] lists
/// the same runs in the same order whatever the threads.
pub fn bound_reporting(
    s: &Scenario,
    p: &VehicleParams,
    bar: &crate::progress::Progress,
) -> Result<Bound, Error> {
    use rayon::prelude::*;
    let steps = s.steps();
    let mut runs: Vec<BoundRun> = Vec::new();
    let mut horizon = FIRST_HORIZON;
    let r0 = s.controller.lq.force_weight;
    // With a second thread, each horizon's run goes beside the next one's, which the search is
    // likely to want (an oracle run costs about the same at every horizon: 0.16 and 0.18 s at
    // 25 and 50 ms on offroad-1); the next run is thrown away, unlooked at, where the search
    // ends before it. The runs the search keeps are the ones it makes one after another.
    let speculate = rayon::current_num_threads() > 1;
    // (the search ends with the runs it made but did not look at: 0 or 1)
    let unused = 'search: loop {
        let next = (speculate && horizon < LAST_HORIZON).then_some(2 * horizon);
        let (r, r_next) = rayon::join(
            || semi_active(s, p, horizon, r0, &mut bar.share()),
            || next.map(|h| semi_active(s, p, h, r0, &mut bar.share())),
        );
        let mut pending = r_next;
        let mut r = r?;
        loop {
            let better = runs
                .last()
                .map(|last| (last.ride.w_mean - r.ride.w_mean) / last.ride.w_mean);
            runs.push(r);
            match better {
                Some(b) if b < CONVERGED => break,
                _ if horizon >= LAST_HORIZON => break,
                _ => horizon *= 2,
            }
            match pending.take() {
                Some(next) => r = next?,
                None => continue 'search,
            }
        }
        break pending.is_some() as u64;
    };
    let skipped = (LAST_HORIZON / horizon).ilog2() as u64;
    bar.shorten((skipped - unused) * steps);
    let best = runs
        .iter()
        .min_by(|a, b| a.ride.w_mean.total_cmp(&b.ride.w_mean))
        .map_or(horizon, |r| {
            (r.horizon_s / (BLOCK_STEPS as f64 * s.dt_s)).round() as usize
        });
    let mut tail: Vec<Tail> = force_weights(r0)
        .into_iter()
        .map(|r| Tail::ForceWeight(best, r))
        .collect();
    if let crate::scenario::Excitation::Road { speed_mps, .. } = &s.excitation {
        tail.push(Tail::LookAhead(*speed_mps));
    }
    tail.push(Tail::Active);
    let tail = tail
        .par_iter()
        .map(|t| tail_run(s, p, t, &mut bar.share()))
        .collect::<Result<Vec<_>, _>>()?;
    runs.extend(tail);
    let semi = runs
        .iter()
        .filter(|r| r.kind != "active")
        .map(|r| r.ride.w_mean)
        .fold(f64::INFINITY, f64::min);
    // (the active floor is the last run)
    let active_w_mean = runs.last().map_or(f64::NAN, |r| r.ride.w_mean);
    Ok(Bound {
        scenario: s.name.clone(),
        semi_active_w_mean: semi,
        active_w_mean,
        runs,
    })
}

/// One of the bound's runs after its horizon search.
fn tail_run(
    s: &Scenario,
    p: &VehicleParams,
    t: &Tail,
    progress: &mut dyn FnMut(u64),
) -> Result<BoundRun, Error> {
    match *t {
        Tail::ForceWeight(horizon, r) => semi_active(s, p, horizon, r, progress),
        Tail::LookAhead(speed_mps) => {
            // clipped-lq with a perfect look-ahead sensor: every wheel's road ahead over its preview
            let mut o = oracle_scenario(s);
            o.noise.look_ahead_m = (o.controller.lq.preview_s * speed_mps).max(0.5);
            o.controller.lq.look_ahead_m = o.noise.look_ahead_m;
            let ts = crate::jobs::TimeSeriesOptions::default();
            let r = crate::jobs::run_reporting(
                &o,
                "clipped-lq",
                "reference",
                None,
                &ts,
                None,
                progress,
            )?;
            Ok(BoundRun {
                kind: "clipped-lq, perfect look-ahead".into(),
                horizon_s: o.controller.lq.preview_s,
                force_weight: o.controller.lq.force_weight,
                ride: r.ride,
            })
        }
        Tail::Active => active(s, p, 0.5, progress),
    }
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
            let z: Vec<[f64; 4]> = (0..=n as u64)
                .map(|j| road.at(t0 + (k + j) as f64 * dt, &p).0)
                .collect();
            assert_eq!(ahead.window(), &z[..], "after {k} steps");
            let d: Vec<[f64; 4]> = z
                .windows(2)
                .map(|w| [0, 1, 2, 3].map(|i| w[1][i] - a * w[0][i]))
                .collect();
            assert_eq!(ahead.increments(), &d[..], "increments after {k} steps");
            ahead.advance(&road, &p);
        }
    }
}
