//! `clipped-lq`: clipped-optimal control (after Dyke, Spencer, Sain & Carlson 1996) of the wheel
//! loads, with a Kalman estimator, the coil's lag in the design model and rear-axle preview.
//!
//! The design model ([`design`]) is the linear 7-DOF vehicle with the road under each wheel as
//! first-order filtered white noise. The LQ law minimises the expected
//!
//! ```text
//! sum_k  sum_j (dN_j,k / Q_st)²  +  r sum_i (u_i,k / Q_st)²
//! ```
//!
//! (the squared wheel-load variation W², plus a small weight `r` on the commanded force), for the
//! model with the coil's first-order lag as four more states: the force applied over step k is
//! `T_k = a T_{k-1} + (1 - a) u_k`, `a = exp(-dt / tau)`, so the command anticipates the lag. The
//! wanted force `u` is projected onto Omega(v) through the damper's inverse, as every controller's
//! is ([`super::apply_demands`]). The state comes from the [`estimator`]; the forces applied are
//! known to the controller from the currents it commanded, the same lag and the damper law.
//!
//! Rear-axle preview: the rear wheels meet the front wheels' road a wheelbase later (0.70 s at
//! 15 km/h). With the speed known, the front road estimate is kept in a delay line and its
//! increments over the coming `preview_s` are fed forward to the rear road states (LQ preview:
//! `u_k += - sum_j (R + B'PB)^-1 B' (A - BK)'^j P D d_{k+j}`, Tomizuka 1975).

pub mod design;
pub mod estimator;
pub mod riccati;

use nalgebra::DMatrix;

use self::design::{DesignModel, NX, ZETA};
use self::estimator::{Estimator, EstimatorNoise, NY};
use super::{Command, Controller, Dampers, Demand, Demands, Sensors, CORNERS};
use crate::damper::{AnyDamper, DamperLaw, FieldLag};
use crate::vehicle::VehicleParams;
use fieldcheck::check;

/// Options of `clipped-lq`. Units in each field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqConfig {
    /// The vehicle the design model is built from.
    pub vehicle: VehicleParams,
    /// Controller step, s (the physics step).
    pub dt_s: f64,
    /// The coil's field lag time constant, s; 0 when the dampers have none.
    pub lag_tau_s: f64,
    /// Vehicle speed, m/s (road noise intensity, road filter, preview delay).
    pub speed_mps: f64,
    /// Corner of the road model's high-pass, cycle/m.
    pub road_cutoff_cpm: f64,
    /// Weight `r` of the commanded force, per `(u / Q_st)²`, against `W²`.
    pub force_weight: f64,
    /// Weight of the squared vertical body acceleration at the seat point, per `(a / g)²`,
    /// against `W²`: 0 for road holding alone; larger trades wheel loads for comfort.
    pub comfort_weight: f64,
    /// The seat point for `comfort_weight`: ahead of and left of the centre of mass, m.
    pub seat_m: [f64; 2],
    /// Whether the rear axle gets the front axle's road, a wheelbase later (roads, not rigs).
    pub rear_preview: bool,
    /// How far ahead the rear preview looks, s (at most the wheelbase's delay).
    pub preview_s: f64,
    /// Range of a look-ahead road sensor ahead of the front axle, m (0: none). With one, the
    /// front axle is previewed too, from [`Sensors::road_ahead_m`], over `preview_s` or the
    /// sensor's range, whichever is nearer.
    pub look_ahead_m: f64,
    /// The noise the estimator is designed for.
    pub noise: EstimatorNoise,
}

impl Default for LqConfig {
    fn default() -> Self {
        Self {
            vehicle: VehicleParams::default(),
            dt_s: 0.0005,
            lag_tau_s: 0.0075,
            speed_mps: 15.0 / 3.6,
            road_cutoff_cpm: 0.01,
            // chosen on the training roads of assets/tune/ (a sweep of 1e-6 to 3: best at 0.03)
            force_weight: 0.03,
            comfort_weight: 0.0,
            seat_m: [0.3, 0.35],
            rear_preview: false,
            preview_s: 0.1,
            look_ahead_m: 0.0,
            noise: EstimatorNoise::default(),
        }
    }
}

impl LqConfig {
    /// Check every option is in its range; the error names the option.
    pub fn check(&self) -> Result<(), crate::Error> {
        self.check_fields().map_err(crate::Error::Invalid)
    }

    fn check_fields(&self) -> Result<(), String> {
        let pos = [
            ("dt_s", self.dt_s),
            ("speed_mps", self.speed_mps),
            ("road_cutoff_cpm", self.road_cutoff_cpm),
            ("force_weight", self.force_weight),
            ("noise.deflection_m", self.noise.deflection_m),
            ("noise.velocity_mps", self.noise.velocity_mps),
            ("noise.accel_mps2", self.noise.accel_mps2),
            ("noise.force_n", self.noise.force_n),
            ("noise.road_gd_n0_m3", self.noise.road_gd_n0_m3),
        ];
        let named = |k: &str, r: Result<f64, String>| r.map_err(|m| format!("`{k}` {m}"));
        for (k, v) in pos {
            named(k, check::positive(v))?;
        }
        for (k, v) in [
            ("lag_tau_s", self.lag_tau_s),
            ("preview_s", self.preview_s),
            ("comfort_weight", self.comfort_weight),
            ("look_ahead_m", self.look_ahead_m),
        ] {
            named(k, check::non_negative(v))?;
        }
        if self.dt_s > 0.01 {
            return Err(format!("`dt_s` must be at most 0.01 s, found {}", check::num(self.dt_s)));
        }
        self.vehicle.check().map_err(|e| e.to_string())
    }
}

/// The front wheels' road estimates of the last `delay + 1` steps: what the rear wheels will
/// meet. Written twice (at `head` and `head + len`) so that any run of them is one slice.
#[derive(Clone, Debug)]
pub(crate) struct FrontRoadLine {
    /// Front-left and front-right road heights, m.
    line: Vec<[f64; 2]>,
    /// With [`Self::with_increments`]: at `k`, the increment `z_{k+1} - a z_k` from the height at
    /// `k` to the next one (m), each formed once, as the next height comes in; written twice as
    /// the heights are.
    increments: Vec<[f64; 2]>,
    /// The road filter's factor `a` over one step, for the increments.
    a_road: f64,
    head: usize,
    filled: usize,
    /// Steps from the front wheels to the rear wheels.
    pub delay: usize,
}

impl FrontRoadLine {
    pub fn new(delay: usize) -> Self {
        Self {
            line: vec![[0.0; 2]; 2 * (delay + 1)],
            increments: Vec::new(),
            a_road: 0.0,
            head: 0,
            filled: 0,
            delay,
        }
    }

    /// A line that keeps the increments `z_{k+1} - a z_k` of its heights too
    /// ([`Self::rear_increments`]), `a` the road filter's factor over one step.
    pub fn with_increments(delay: usize, a_road: f64) -> Self {
        Self { increments: vec![[0.0; 2]; 2 * (delay + 1)], a_road, ..Self::new(delay) }
    }

    pub fn push(&mut self, z: [f64; 2]) {
        let len = self.delay + 1;
        let last = self.head;
        self.head = (self.head + 1) % len;
        self.line[self.head] = z;
        self.line[self.head + len] = z;
        if !self.increments.is_empty() {
            let d = road_increment(&z, &self.line[last], self.a_road);
            self.increments[last] = d;
            self.increments[last + len] = d;
        }
        self.filled += 1;
    }

    /// The increments of [`Self::rear_ahead`]`(n)`'s heights, `d_j = z_{j+1} - a z_j` for `j`
    /// from 0 to `n - 1` (m), once the line is full; a line made by [`Self::new`] has none.
    #[inline]
    pub fn rear_increments(&self, n: usize) -> Option<&[[f64; 2]]> {
        if self.filled <= self.delay || self.increments.is_empty() {
            return None;
        }
        let start = self.head + 1;
        Some(&self.increments[start..start + n])
    }

    /// The rear road heights now and over the next `n` steps (`n <= delay`), once the line is
    /// full: element `j` is the rear wheels' road `j` steps ahead.
    #[inline]
    pub fn rear_ahead(&self, n: usize) -> Option<&[[f64; 2]]> {
        if self.filled <= self.delay {
            return None;
        }
        // the oldest entry (`delay` steps old: the rear road now) sits just after `head`
        let start = self.head + 1;
        Some(&self.line[start..start + n + 1])
    }

    pub fn reset(&mut self) {
        self.line.iter_mut().for_each(|z| *z = [0.0; 2]);
        self.filled = 0;
    }
}

/// Steps from the front to the rear wheels at the configured speed.
pub(crate) fn rear_delay_steps(cfg: &LqConfig) -> usize {
    (cfg.vehicle.wheelbase_m() / (cfg.speed_mps * cfg.dt_s)).round() as usize
}

/// LQ preview gains on the rear road increments, and the line they read.
#[derive(Clone, Debug)]
struct Preview {
    line: FrontRoadLine,
    /// Gains per preview step on the rear road increments, `[j] = [output][rear wheel]`
    /// flattened, nearest step first.
    gains: Vec<[f64; 8]>,
}

impl Preview {
    /// The feed-forward (per Q_st) from the coming rear road increments
    /// `d_j = z_{j+1} - a z_j`.
    #[inline]
    fn feed_forward(&self, out: &mut [f64; 4]) {
        // (the increments formed once, as each height came into the line, not at every step it
        // is previewed: the same numbers)
        let Some(inc) = self.line.rear_increments(self.gains.len()) else {
            return;
        };
        let acc = preview_sums(&self.gains, inc);
        for o in 0..4 {
            out[o] -= acc[2 * o] + acc[2 * o + 1];
        }
    }
}

/// The road increment `z1 - a z0` (m) of the road filter over one step (`a` its factor), wheel
/// by wheel: what the LQ preview's gains act on.
#[inline(always)]
pub fn road_increment<const W: usize>(z1: &[f64; W], z0: &[f64; W], a: f64) -> [f64; W] {
    std::array::from_fn(|i| z1[i] - a * z0[i])
}

/// A preview's sums `acc[W o + w] = sum_j g_j[W o + w] d_j[w]` (output `o`, wheel `w` of `W`)
/// over the preview steps `j`, each output's and wheel's terms summed apart. Compiled for the
/// vector units found at run time (the same additions in the same order in each: the same bits).
#[multiversion::multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn preview_sums<const K: usize, const W: usize>(gains: &[[f64; K]], inc: &[[f64; W]]) -> [f64; K] {
    let mut acc = [0.0; K];
    for (g, d) in gains.iter().zip(inc) {
        for k in 0..K {
            acc[k] += g[k] * d[k % W];
        }
    }
    acc
}

/// The regulator's problem over a step `h`: state `s = [x, T_prev / Q_st]` (the design model and
/// the forces applied over the last step), input `u / Q_st` (the commanded forces), the coil lag
/// `T = a T_prev + (1 - a) u`, cost `s'Qs + u'Ru` with `s'Qs = W²`.
#[derive(Clone, Debug)]
pub(crate) struct Regulator {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub q: DMatrix<f64>,
    pub r: DMatrix<f64>,
    /// The design model at `h`.
    pub model: DesignModel,
}

impl Regulator {
    pub fn new(cfg: &LqConfig, h: f64) -> Self {
        let model = DesignModel::new(&cfg.vehicle, h, cfg.speed_mps, cfg.road_cutoff_cpm);
        let q_st = cfg.vehicle.q_st_n();
        let a_lag = if cfg.lag_tau_s > 0.0 { (-h / cfg.lag_tau_s).exp() } else { 0.0 };
        let gs = &model.gamma * q_st;
        let mut a = DMatrix::zeros(NS, NS);
        let mut b = DMatrix::zeros(NS, CORNERS);
        a.view_mut((0, 0), (NX, NX)).copy_from(&model.phi);
        a.view_mut((0, NX), (NX, CORNERS)).copy_from(&(&gs * a_lag));
        b.view_mut((0, 0), (NX, CORNERS)).copy_from(&(&gs * (1.0 - a_lag)));
        for i in 0..CORNERS {
            a[(NX + i, NX + i)] = a_lag;
            b[(NX + i, i)] = 1.0 - a_lag;
        }
        let c = &model.c_dn / q_st;
        let mut q = DMatrix::zeros(NS, NS);
        q.view_mut((0, 0), (NX, NX)).copy_from(&(c.transpose() * &c));
        if cfg.comfort_weight > 0.0 {
            // (a_seat / g)², the body's vertical acceleration at the seat point from the state and
            // the forces applied last step (this step's change of force left out)
            let [xs, ys] = cfg.seat_m;
            let row = [1.0, ys, -xs];
            let g = crate::metrics::G_MPS2;
            let mut acc = DMatrix::zeros(1, NS);
            for col in 0..NX {
                acc[(0, col)] = (0..3).map(|k| row[k] * model.acc_x[(k, col)]).sum::<f64>() / g;
            }
            for j in 0..CORNERS {
                acc[(0, NX + j)] =
                    (0..3).map(|k| row[k] * model.acc_t[(k, j)]).sum::<f64>() * q_st / g;
            }
            q += acc.transpose() * acc * cfg.comfort_weight;
        }
        let r = DMatrix::<f64>::identity(CORNERS, CORNERS) * cfg.force_weight;
        Self { a, b, q, r, model }
    }
}

/// The damper forces applied over the last step, as a controller knows them: its commanded
/// currents through the coil's lag (the same [`FieldLag`] as the vehicle's), at the measured
/// damper velocity, through the damper law.
#[derive(Clone, Debug)]
pub struct AppliedForces {
    lag: [FieldLag; CORNERS],
    /// Damper forces applied over the last step, N.
    pub force_n: [f64; CORNERS],
}

impl AppliedForces {
    /// With the coil lag of time constant `lag_tau_s` (s; 0 for none), at 0 A.
    pub fn new(lag_tau_s: f64) -> Self {
        Self { lag: [FieldLag::new(lag_tau_s, lag_tau_s > 0.0); CORNERS], force_n: [0.0; CORNERS] }
    }

    /// After the currents of this step are chosen (`out`): the force each damper gives over it.
    #[inline]
    pub fn update(&mut self, s: &Sensors, dampers: &[AnyDamper; CORNERS], out: &Command) {
        for i in 0..CORNERS {
            let current = self.lag[i].step(out.corners[i].current_a, s.dt_s);
            let v = s.corners[i].damper_velocity_mps;
            self.force_n[i] = if v.is_finite() { dampers[i].force(v, current) } else { 0.0 };
        }
    }

    /// The effective coil currents now, A (the lag's, from the commands).
    pub fn current_a(&self) -> [f64; CORNERS] {
        [0, 1, 2, 3].map(|i| self.lag[i].current_a)
    }

    /// Back to 0 A and no force.
    pub fn reset(&mut self) {
        self.force_n = [0.0; CORNERS];
        for l in self.lag.iter_mut() {
            l.reset(0.0);
        }
    }

    /// The regulator's state `[x, T_prev / Q_st]` for a design-model state `x`.
    #[inline]
    pub fn regulator_state(&self, x: &[f64; NX], q_st_n: f64) -> [f64; NS] {
        let mut st = [0.0; NS];
        st[..NX].copy_from_slice(x);
        for i in 0..CORNERS {
            st[NX + i] = self.force_n[i] / q_st_n;
        }
        st
    }
}

/// What the model-based controllers share: the state estimate and the damper forces applied.
#[derive(Clone, Debug)]
pub(crate) struct ModelFront {
    pub estimator: Estimator,
    applied: AppliedForces,
    /// The static wheel load Q_st that normalises W and the force weight, N.
    pub q_st_n: f64,
}

impl ModelFront {
    pub fn new(cfg: &LqConfig, model: &DesignModel) -> Result<Self, crate::Error> {
        Ok(Self {
            estimator: Estimator::new(model, &cfg.vehicle, &cfg.noise, cfg.speed_mps, cfg.dt_s)?,
            applied: AppliedForces::new(cfg.lag_tau_s),
            q_st_n: cfg.vehicle.q_st_n(),
        })
    }

    /// Take this step's sensors: the regulator's state `[x, T_prev / Q_st]`.
    #[inline]
    pub fn sense(&mut self, s: &Sensors) -> [f64; NS] {
        let mut y = [0.0; NY];
        for i in 0..CORNERS {
            let c = &s.corners[i];
            y[i] = c.spring_deflection_m;
            y[4 + i] = c.damper_velocity_mps;
            y[8 + i] = c.body_velocity_mps;
            y[12 + i] = c.seat_accel_mps2;
        }
        let x = *self.estimator.update(&y, &self.applied.force_n);
        self.applied.regulator_state(&x, self.q_st_n)
    }

    #[inline]
    pub fn applied(&mut self, s: &Sensors, dampers: &Dampers, out: &Command) {
        self.applied.update(s, dampers, out);
    }

    /// The effective coil currents now, A.
    pub fn applied_current_a(&self) -> [f64; CORNERS] {
        self.applied.current_a()
    }

    /// The estimated change of each tyre load, N.
    pub fn tyre_load_estimate_n(&self) -> Option<[f64; CORNERS]> {
        Some(self.estimator.tyre_load_change_n())
    }

    pub fn reset(&mut self) {
        self.estimator.reset();
        self.applied.reset();
    }
}

/// LQ preview gains: `(R + B'PB)^-1 B' (A - BK)'^j P D` for `j < steps`, `D` the given road
/// channels' columns (increments of the roads under those wheels); `[j][output * n + channel]`.
pub(crate) fn preview_gains(
    reg: &Regulator,
    p: &DMatrix<f64>,
    k: &DMatrix<f64>,
    first_wheel: usize,
    wheels: usize,
    steps: usize,
) -> Result<Vec<Vec<f64>>, String> {
    let (a, b, r) = (&reg.a, &reg.b, &reg.r);
    let s_inv = (r + b.transpose() * p * b).try_inverse().ok_or("R + B'PB is singular")?;
    let acl_t = (a - b * k).transpose();
    let mut m = p.columns(ZETA + first_wheel, wheels).into_owned(); // P D
    let lead = s_inv * b.transpose();
    let mut gains = Vec::with_capacity(steps);
    for _ in 0..steps {
        let g = &lead * &m;
        let mut row = vec![0.0; CORNERS * wheels];
        for o in 0..CORNERS {
            for w in 0..wheels {
                row[o * wheels + w] = g[(o, w)];
            }
        }
        gains.push(row);
        m = &acl_t * m;
    }
    Ok(gains)
}

/// An active suspension's LQ law with perfect state and perfect preview of the road under all four
/// wheels: the force of each actuator unconstrained (no allowed set, no coil lag). Not a
/// controller for the MR dampers: the floor that `honker bound` compares them with.
#[derive(Clone, Debug)]
pub struct ActiveLq {
    gain: Vec<f64>,
    /// `[j][output * 4 + wheel]` on the road increments `j` steps ahead.
    preview: Vec<[f64; 16]>,
    a_road: f64,
    q_st_n: f64,
}

impl ActiveLq {
    /// Design for `cfg`'s vehicle and step (its lag ignored), `preview_steps` steps of preview.
    pub fn new(cfg: &LqConfig, preview_steps: usize) -> Result<Self, crate::Error> {
        let mut cfg = *cfg;
        cfg.lag_tau_s = 0.0;
        cfg.check()?;
        let reg = Regulator::new(&cfg, cfg.dt_s);
        let p = riccati::dare(&reg.a, &reg.b, &reg.q, &reg.r)?;
        let k = riccati::lq_gain(&reg.a, &reg.b, &p, &reg.r)?;
        let gain = (0..CORNERS)
            .flat_map(|i| (0..NS).map(move |j| (i, j)))
            .map(|(i, j)| k[(i, j)])
            .collect();
        Ok(Self {
            gain,
            preview: preview_gains(&reg, &p, &k, 0, 4, preview_steps)?
                .into_iter()
                .map(|row| row.try_into().expect("4 outputs x 4 wheels"))
                .collect(),
            a_road: (-reg.model.omega_c_rps * cfg.dt_s).exp(),
            q_st_n: cfg.vehicle.q_st_n(),
        })
    }

    /// Steps of preview it wants after the present one.
    pub fn preview_steps(&self) -> usize {
        self.preview.len()
    }

    /// The road filter's factor `a` over one step, for the road increments `force_n` reads.
    pub fn a_road(&self) -> f64 {
        self.a_road
    }

    /// The actuator forces, N (tension positive), for the true state `x` (`[q, q', zeta]`) and the
    /// road increments under the four wheels over the next `preview_steps()` steps,
    /// `d_j = z_{j+1} - a z_j` (m, `a` = [`Self::a_road`], `z_0` the road now).
    pub fn force_n(&self, x: &[f64; NX], road_increments: &[[f64; 4]]) -> [f64; CORNERS] {
        let mut st = [0.0; NS];
        st[..NX].copy_from_slice(x);
        let mut u = [0.0; CORNERS];
        for (o, uo) in u.iter_mut().enumerate() {
            let row = &self.gain[o * NS..(o + 1) * NS];
            *uo = -row.iter().zip(st.iter()).map(|(g, v)| g * v).sum::<f64>();
        }
        let acc = preview_sums(&self.preview, road_increments);
        for (o, uo) in u.iter_mut().enumerate() {
            *uo -= (acc[4 * o] + acc[4 * o + 1]) + (acc[4 * o + 2] + acc[4 * o + 3]);
        }
        u.map(|f| f * self.q_st_n)
    }
}

/// The clipped-optimal LQ controller (see the module).
#[derive(Clone, Debug)]
pub struct ClippedLq {
    cfg: LqConfig,
    front: ModelFront,
    /// State feedback, 4 x (NX + 4), row-major, on `[x, T_prev / Q_st]`, giving `u / Q_st`.
    gain: Vec<f64>,
    preview: Option<Preview>,
    /// Front-axle preview from a look-ahead road sensor.
    front_preview: Option<Preview>,
}

/// Number of regulator states: the design model's and the four forces applied last step.
pub const NS: usize = NX + CORNERS;

impl ClippedLq {
    /// Design the controller: the estimator's and the regulator's Riccati equations, once.
    pub fn new(cfg: LqConfig) -> Result<Self, crate::Error> {
        cfg.check()?;
        let dt = cfg.dt_s;
        let reg = Regulator::new(&cfg, dt);
        let front = ModelFront::new(&cfg, &reg.model)?;
        let (a, b, q, r) = (&reg.a, &reg.b, &reg.q, &reg.r);
        let p = riccati::dare(a, b, q, r).map_err(|e| format!("clipped-lq: {e}"))?;
        let k = riccati::lq_gain(a, b, &p, r)?;
        let mut gain = Vec::with_capacity(CORNERS * NS);
        for i in 0..CORNERS {
            for j in 0..NS {
                gain.push(k[(i, j)]);
            }
        }
        // a preview of two wheels' road `delay` steps ahead, over `preview_s` at most
        let preview_of = |first_wheel: usize, delay: usize| -> Result<Option<Preview>, String> {
            if cfg.preview_s <= 0.0 || delay < 2 {
                return Ok(None);
            }
            let steps = ((cfg.preview_s / dt).round() as usize).clamp(1, delay);
            let gains = preview_gains(&reg, &p, &k, first_wheel, 2, steps)
                .map_err(|e| format!("clipped-lq: {e}"))?
                .into_iter()
                .map(|g| {
                    let mut row = [0.0; 8];
                    row.copy_from_slice(&g);
                    row
                })
                .collect();
            Ok(Some(Preview {
                line: FrontRoadLine::with_increments(delay, (-reg.model.omega_c_rps * dt).exp()),
                gains,
            }))
        };
        let preview = if cfg.rear_preview { preview_of(2, rear_delay_steps(&cfg))? } else { None };
        let front_preview = if cfg.look_ahead_m > 0.0 {
            preview_of(0, (cfg.look_ahead_m / (cfg.speed_mps * dt)).round() as usize)?
        } else {
            None
        };
        Ok(Self { cfg, front, gain, preview, front_preview })
    }

    /// Its options.
    pub fn config(&self) -> &LqConfig {
        &self.cfg
    }

    /// The state estimator.
    pub fn estimator(&self) -> &Estimator {
        &self.front.estimator
    }

    /// Steps of rear preview in use (0 without).
    pub fn preview_steps(&self) -> usize {
        self.preview.as_ref().map_or(0, |p| p.gains.len())
    }
}

impl Controller for ClippedLq {
    fn name(&self) -> &str {
        "clipped-lq"
    }

    fn demand(&mut self, s: &Sensors, _d: &Dampers, _h: &[bool; CORNERS], out: &mut Demands) {
        let st = self.front.sense(s);
        let mut u = [0.0; CORNERS];
        for (i, ui) in u.iter_mut().enumerate() {
            let row = &self.gain[i * NS..(i + 1) * NS];
            *ui = -row.iter().zip(st.iter()).map(|(g, v)| g * v).sum::<f64>();
        }
        if let Some(p) = self.preview.as_mut() {
            p.line.push([st[ZETA], st[ZETA + 1]]);
            p.feed_forward(&mut u);
        }
        if let Some(p) = self.front_preview.as_mut() {
            // a look-ahead reading that is missing or not finite stands in by today's estimate
            let z = match s.road_ahead_m {
                Some(z) if z.iter().all(|v| v.is_finite()) => z,
                _ => [st[ZETA], st[ZETA + 1]],
            };
            p.line.push(z);
            p.feed_forward(&mut u);
        }
        for i in 0..CORNERS {
            out[i] = Demand::Force(u[i] * self.front.q_st_n);
        }
    }

    fn applied(&mut self, s: &Sensors, dampers: &Dampers, out: &Command) {
        self.front.applied(s, dampers, out);
    }

    fn tyre_load_estimate_n(&self) -> Option<[f64; CORNERS]> {
        self.front.tyre_load_estimate_n()
    }

    fn reset(&mut self) {
        self.front.reset();
        for p in [self.preview.as_mut(), self.front_preview.as_mut()].into_iter().flatten() {
            p.line.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::FrontRoadLine;

    /// The increments a line forms as each height comes in are those of its window's heights,
    /// `d_j = z_{j+1} - a z_j`, formed from the window at the step they are read: to the bit, at
    /// every step once the line is full, through several turns of the ring, and again after a
    /// reset.
    #[test]
    fn the_line_keeps_the_increments_of_its_window() {
        let (delay, n, a) = (11, 7, 0.987_654_321);
        let mut line = FrontRoadLine::with_increments(delay, a);
        let mut z = [0.01, -0.02];
        for round in 0..2 {
            for k in 0..60 {
                z = [z[0] * 0.9 + 0.003 * (k as f64).sin(), z[1] * 0.8 - 0.001 * k as f64];
                line.push(z);
                let (Some(h), Some(d)) = (line.rear_ahead(n), line.rear_increments(n)) else {
                    assert!(k < delay, "round {round}, step {k}: the line is full");
                    continue;
                };
                assert_eq!(d.len(), n);
                for j in 0..n {
                    let want = [h[j + 1][0] - a * h[j][0], h[j + 1][1] - a * h[j][1]];
                    assert_eq!(d[j], want, "round {round}, step {k}, increment {j}");
                }
            }
            line.reset();
        }
        assert!(FrontRoadLine::new(delay).rear_increments(n).is_none());
    }
}
